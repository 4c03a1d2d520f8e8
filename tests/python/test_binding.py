"""The Python binding: numpy in and out, ValueError with the message for bad input.
Run with Blender's Python: /usr/bin/python3 tests/python/test_binding.py (PYTHONPATH=addon)."""

import json
import math
import struct
import tempfile
import os
import unittest

import numpy as np

from nurbs_atlas import _native as nat


def square(weights=None):
    pts = np.array([[[0, 0, 0], [1, 0, 0]], [[0, 1, 0], [1, 1, 0]]], dtype=float)
    return nat.Surface(2, 2, [0, 0, 1, 1], [0, 0, 1, 1], pts, weights)


class Binding(unittest.TestCase):
    def test_knot_vector(self):
        np.testing.assert_array_equal(nat.knot_vector(5, 3, endpoint=True, bezier=True), [0, 0, 0, 1, 1, 2, 2, 2])

    def test_evaluate_batch(self):
        s = square()
        uv = np.random.default_rng(1).random((1000, 2))
        out = s.evaluate(uv, derivatives=2)
        np.testing.assert_allclose(out["points"][:, :2], uv, atol=1e-15)
        np.testing.assert_allclose(out["du"], np.tile([1, 0, 0], (1000, 1)), atol=1e-14)
        np.testing.assert_allclose(out["normals"], np.tile([0, 0, 1], (1000, 1)), atol=1e-14)
        self.assertEqual(out["duu"].shape, (1000, 3))

    def test_rational_sphere_from_blender_layout(self):
        # Quarter circle in u (rational), straight in v: a cylinder piece of radius 2.
        w = math.sqrt(0.5)
        pts = []
        for z in (0.0, 1.0):
            for (x, y, wt) in ((2, 0, 1), (2, 2, w), (0, 2, 1)):
                pts.append((x, y, z, wt))
        s = nat.Surface.from_blender(np.array(pts), 3, 2, 3, 2, endpoint_u=True, endpoint_v=True)
        uv = np.stack(np.meshgrid(np.linspace(0, 1, 9), np.linspace(0, 1, 5)), -1).reshape(-1, 2)
        p = s.evaluate(uv)["points"]
        np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 1]), 2.0, atol=1e-12)

    def test_value_errors(self):
        with self.assertRaises(ValueError) as e:
            square(np.array([[1.0, 0.0], [1.0, 1.0]]))
        self.assertIn("surface.weights[1]", str(e.exception))
        self.assertIn("weight > 0", str(e.exception))
        with self.assertRaises(ValueError) as e:
            nat.Surface(2, 2, [0, 0, 1], [0, 0, 1, 1], np.zeros((2, 2, 3)))
        self.assertIn("surface.knotsU", str(e.exception))
        with self.assertRaises(ValueError) as e:
            square().evaluate(np.zeros((4, 3)))
        self.assertIn("shape (n, 2)", str(e.exception))
        with self.assertRaises(ValueError) as e:
            nat.Surface.from_blender(np.zeros((16, 4)), 4, 4, 4, 4, name="Obj spline 3")
        self.assertIn("Obj spline 3", str(e.exception))

    def test_model_validate(self):
        m = nat.Model()
        m.add_patch(square(), name="ok")
        bad = nat.Surface(2, 2, [0, 0, 1, 1], [0, 0, 1, 1], np.zeros((2, 2, 3)))  # zero area, structurally fine
        m.add_patch(bad, name="flat")
        problems = m.validate()
        self.assertEqual(len(problems), 1)
        self.assertEqual(problems[0]["patch"], 1)
        self.assertEqual(problems[0]["patch_name"], "flat")
        self.assertIn("non-zero area", problems[0]["expected"])
        with self.assertRaises(ValueError):
            m.validate_or_raise()
        hole = nat.Curve2(2, [0, 0, 1, 2, 2], np.array([[0.2, 0.2], [0.8, 0.2], [0.2, 0.2]]))
        m2 = nat.Model()
        m2.add_patch(square(), name="trimmed", trims=[(True, [hole])])
        self.assertEqual(m2.validate(), [])

    def test_tessellate(self):
        t = nat.tessellate(nat.demo_model(), 4)
        self.assertEqual(t["triangles"].dtype, np.int32)
        self.assertEqual(t["positions"].shape[0], t["parameters"].shape[0])
        self.assertTrue(t["triangles"].max() < t["positions"].shape[0])


    def test_flatten_developable(self):
        m = nat.Model()
        pts = np.array([[[0, 0, 0], [1, 0, 0]], [[0, 2, 0], [1, 2, 0]]], dtype=float)
        m.add_patch(nat.Surface(2, 2, [0, 0, 1, 1], [0, 0, 1, 1], pts), name="rect")
        (r,) = nat.flatten(m, grid_cells=8)
        self.assertLess(r["energy"], 1e-20)
        self.assertEqual(r["grid_flat"].shape, (9, 9, 2))
        self.assertAlmostEqual(r["metrics"]["l2_stretch"], 1.0, places=9)
        self.assertEqual(r["metrics"]["foldovers"], 0)
        with self.assertRaises(ValueError):
            nat.flatten(m, solver="fast")

    def test_mesh_distortion(self):
        pos = np.array([[0, 0, 0], [2, 0, 0], [0, 0.5, 0]], dtype=float)
        uv = np.array([[0, 0], [1, 0], [0, 1]], dtype=float)
        d = nat.mesh_distortion(pos, uv, np.array([[0, 1, 2]], dtype=np.int32))
        self.assertAlmostEqual(d["linf_stretch"], 2.0, places=12)
        self.assertAlmostEqual(d["angle_max"], 4.0, places=12)
        with self.assertRaises(ValueError) as e:
            nat.mesh_distortion(pos, uv, np.array([[0, 1, 5]], dtype=np.int32))
        self.assertIn("triangles[0]", str(e.exception))

    def test_build_atlas(self):
        model = nat.demo_model()
        atlas = nat.build_atlas(model, threads=1)
        summary = atlas.summary
        self.assertEqual(summary["patches"], 20)
        self.assertLess(summary["charts"], 20)
        self.assertLess(summary["metrics"]["l2_stretch"], 1.01)
        self.assertEqual(sorted(p for c in atlas.charts for p in c), list(range(20)))
        mesh = atlas.mesh(model, 4)
        uv = mesh["uvs"]
        self.assertEqual(uv.shape, (mesh["positions"].shape[0], 2))
        self.assertTrue(((uv >= 0) & (uv <= 1)).all())
        check = atlas.check(model, 4)
        self.assertEqual(check["overlaps_within_charts"], 0)
        self.assertEqual(check["overlaps_between_charts"], 0)
        self.assertEqual(check["flipped"], 0)
        # The texture set round-trips through plain data and gives the same UVs.
        textures = nat.TextureSet(atlas.texture_set().to_list())
        again = textures.evaluate(mesh["vertex_patch"], mesh["parameters"])
        self.assertTrue(np.array_equal(again, uv))
        with self.assertRaises(ValueError) as e:
            textures.evaluate(np.array([99], dtype=np.int32), np.zeros((1, 2)))
        self.assertIn("patch[0]", str(e.exception))
        # The stored-atlas drawings check their per-patch inputs.
        png = nat.layout_png(model, textures, atlas.patch_chart, 64)
        self.assertEqual(png[:4], b"\x89PNG")
        with self.assertRaises(ValueError) as e:
            nat.layout_png(model, textures, np.zeros(3, dtype=np.int32), 64)
        self.assertIn("patch_chart", str(e.exception))
        # The sewing pattern of a stored atlas: nested on a roll, SVG, DXF and PNG.
        pattern = nat.sewing_pattern(model, textures, atlas.patch_chart, atlas.seam_states, atlas.atlas_scale,
                                     strictness="STRONG", roll_width=1e4, gap=5, seam_allowance=10)
        self.assertEqual(pattern.pieces, len(atlas.charts))
        self.assertTrue(pattern.nested)
        self.assertEqual(pattern.width, 1e4)
        self.assertTrue(0.0 < pattern.yield_ <= 1.0)
        self.assertIn("seam allowance 10.000 mm", pattern.svg())
        self.assertEqual(pattern.png(128)[:4], b"\x89PNG")
        with tempfile.TemporaryDirectory() as d:
            pattern.write_dxf(os.path.join(d, "p.dxf"))
            self.assertIn("LWPOLYLINE", open(os.path.join(d, "p.dxf"), encoding="ascii").read())
            with self.assertRaises(RuntimeError):
                pattern.write_dxf(os.path.join(d, "missing", "p.dxf"))
        # One representation of a seam's state: the names of atlas.seams; the numbers a stored
        # atlas may hold (SeamState's values: 0 sewn, 1 to 5 the cuts) give the same pattern.
        self.assertEqual(atlas.seam_states, [s["state"] for s in atlas.seams])
        self.assertIn("sewn", atlas.seam_states)
        names = ["sewn", "cut (deformation)", "cut (overlap)", "cut (orientation)", "cut (self)", "cut (adjustment)"]
        numbers = [names.index(s) for s in atlas.seam_states]
        by_number = nat.sewing_pattern(model, textures, atlas.patch_chart, numbers, atlas.atlas_scale,
                                       strictness="STRONG", roll_width=1e4, gap=5, seam_allowance=10)
        self.assertEqual(by_number.svg(), pattern.svg())
        for wrong in ("stitched", 7, 1.5):
            with self.assertRaises(ValueError) as e:
                nat.sewing_pattern(model, textures, atlas.patch_chart, [wrong] + atlas.seam_states[1:],
                                   atlas.atlas_scale)
            self.assertIn("seam_states[0]", str(e.exception))
        for bad in ({"roll_width": -1.0}, {"gap": float("nan")}, {"seam_allowance": float("inf")}):
            with self.assertRaises(ValueError) as e:
                nat.sewing_pattern(model, textures, atlas.patch_chart, atlas.seam_states, atlas.atlas_scale, **bad)
            self.assertIn(next(iter(bad)), str(e.exception))
        with self.assertRaises(ValueError) as e:
            nat.sewing_pattern(model, textures, atlas.patch_chart, atlas.seam_states, atlas.atlas_scale, roll_width=1.0)
        self.assertIn("roll width: expected a roll at least", str(e.exception))

    def test_build_atlas_uses_the_threshold(self):
        # Regression: the binding checked the threshold and dropped it, so the add-on's
        # threshold preference built every atlas at the default 0.1.
        model = nat.demo_model()
        small = nat.build_atlas(model, strictness="none", threshold=0.02, threads=1)
        large = nat.build_atlas(model, strictness="none", threshold=0.5, threads=1)
        self.assertLess(len(large.charts), len(small.charts))
        # The share within the tolerance, and around it: cumulative, the threshold in the middle.
        for atlas, t in ((small, 0.02), (large, 0.5)):
            within = atlas.summary["within_tolerance"]
            levels = within["levels"]
            self.assertEqual([round(l["tolerance"] / t, 6) for l in levels], [0.25, 0.5, 1.0, 2.0, 4.0])
            for key in ("area", "angle"):
                shares = [l[key] for l in levels]
                self.assertEqual(shares, sorted(shares))
                self.assertTrue(0.0 <= shares[0] and shares[-1] <= 1.0)
                self.assertAlmostEqual(shares[2], within[key], places=12)

    def test_build_atlas_udim_tiles(self):
        model = nat.demo_model()
        atlas = nat.build_atlas(model, tiles=2, texture_size=256)
        summary = atlas.summary
        self.assertEqual(atlas.tiles, 2)
        self.assertEqual(sorted(set(summary["chart_udim"])), [1001, 1002])
        mesh = atlas.mesh(model, 4)
        uv = mesh["uvs"]
        self.assertTrue(uv[:, 0].min() >= 0.0 and uv[:, 0].max() <= 2.0 and uv[:, 1].max() <= 1.0)
        for udim in (1001, 1002):
            self.assertEqual(atlas.layout_png(64, udim)[:8], b"\x89PNG\r\n\x1a\n")
        with self.assertRaises(ValueError) as e:
            atlas.layout_png(64, 1003)
        self.assertIn("udim", str(e.exception))

    def test_build_atlas_non_square_texture(self):
        # A 1024 x 256 image: (u,v) takes its aspect, the figures are the square atlas's, and
        # the stored atlas's sewing pattern (given the image's size) is the same at true size.
        model = nat.demo_model()
        square = nat.build_atlas(model, texture_size=512, threads=1)
        wide = nat.build_atlas(model, texture_width=1024, texture_height=256, threads=1)
        self.assertEqual(wide.texture_size, (1024, 256))
        self.assertEqual(wide.summary["texture_size"], (1024, 256))
        self.assertEqual(wide.charts, square.charts)
        self.assertAlmostEqual(wide.summary["metrics"]["l2_stretch"], square.summary["metrics"]["l2_stretch"], places=9)
        uv = wide.mesh(model, 4)["uvs"]
        self.assertTrue(uv.min() >= 0.0 and uv.max() <= 1.0)
        png = nat.layout_png(model, wide.texture_set(), wide.patch_chart, 256, texture_size=(1024, 256))
        self.assertEqual(struct.unpack(">II", png[16:24]), (256, 64))
        with self.assertRaises(ValueError) as e:
            nat.layout_png(model, wide.texture_set(), wide.patch_chart, 256, texture_size=(0, 256))
        self.assertIn("texture_size", str(e.exception))

        def pattern(atlas, size):
            return nat.sewing_pattern(model, atlas.texture_set(), atlas.patch_chart, atlas.seam_states,
                                      atlas.atlas_scale, texture_size=size)
        areas = lambda p: sorted(piece["area"] for piece in json.loads(p.to_json())["pieces"])
        expected = areas(pattern(square, (512, 512)))
        for got, want in zip(areas(pattern(wide, (1024, 256))), expected):
            self.assertAlmostEqual(got, want, delta=1e-4 * want)  # (outlines joined on an integer grid, placed differently)
        # Without the image's size the pattern takes (u,v) as square: its pieces come out squashed.
        self.assertNotAlmostEqual(areas(pattern(wide, (1, 1)))[-1], expected[-1], delta=0.05 * expected[-1])
        # One side each through the option classes; texture_size sets both.
        o = nat.AtlasOptions()
        o.pack.texture_size = 300
        self.assertEqual((o.pack.texture_width, o.pack.texture_height), (300, 300))
        o.pack.texture_height = 8
        self.assertEqual([p["field"] for p in o.problems()], ["texture_height"])

    def test_build_atlas_with_options(self):
        # Every stage's options as classes: the same atlas as the keywords give, nested
        # fields changed in place, and fields only the classes reach taking effect.
        model = nat.demo_model()
        o = nat.AtlasOptions()
        o.charts.strictness = nat.Strictness.NONE
        o.charts.threshold = 0.3
        o.charts.direction = (0.0, 1.0, 0.0)
        o.pack.texture_size = 512
        self.assertEqual(o.charts.threshold, 0.3)
        self.assertTrue(np.array_equal(o.charts.direction, [0.0, 1.0, 0.0]))
        self.assertEqual(o.problems(), [])
        # print() shows every field of every stage, as set.
        for stage in ("flatten", "fit", "seams", "charts", "pack"):
            fields = [k for k, v in vars(type(getattr(o, stage))).items() if isinstance(v, property)]
            self.assertTrue(fields)
            for f in fields:
                self.assertIn(f"{f}=", repr(getattr(o, stage)))
        self.assertIn("threshold=0.3", repr(o))
        by_options = nat.build_atlas(model, o, threads=1)
        by_keywords = nat.build_atlas(model, strictness="none", threshold=0.3, direction=(0, 1, 0), texture_size=512,
                                      threads=1)
        self.assertEqual(by_options.charts, by_keywords.charts)
        self.assertEqual(by_options.seam_states, by_keywords.seam_states)
        for a, b in zip(by_options.texture_set().to_list(), by_keywords.texture_set().to_list()):
            self.assertTrue(np.array_equal(a["points"], b["points"]))
        # A field no keyword reaches: the paper's identical knots instead of knots inserted
        # where the patch's own cannot follow its flattening.
        inserted = lambda atlas: sum(len(t["knots_u"]) + len(t["knots_v"]) for t in atlas.texture_set().to_list())
        own = sum(len(model.surface(i).knots_u) + len(model.surface(i).knots_v) for i in range(model.patch_count))
        o.fit.refine = False
        self.assertEqual(inserted(nat.build_atlas(model, o, threads=1)), own)
        self.assertGreater(inserted(by_options), own)
        # Out of range: named by problems() and refused by build_atlas.
        o.charts.threshold = 0.0
        o.pack.tiles = 0
        problems = o.problems()
        self.assertEqual([p["field"] for p in problems], ["threshold", "tiles"], problems)
        self.assertEqual([p["found"] for p in problems], ["0", "0"], problems)
        self.assertTrue(problems[0]["message"].startswith("threshold: expected"), problems)
        with self.assertRaises(ValueError) as e:
            nat.build_atlas(model, o)
        self.assertIn("threshold", str(e.exception))
        self.assertIn("tiles", str(e.exception))

    def test_build_atlas_bad_options_and_cancel(self):
        model = nat.demo_model()
        with self.assertRaises(ValueError) as e:
            nat.build_atlas(model, strictness="HARD")
        self.assertIn("strictness", str(e.exception))
        with self.assertRaises(ValueError):
            nat.build_atlas(model, threshold=0.0)
        for tiles in (0, 101):
            with self.assertRaises(ValueError) as e:
                nat.build_atlas(model, tiles=tiles)
            self.assertIn("tiles", str(e.exception))
        ctx = nat.RunContext(1)
        ctx.cancel()
        with self.assertRaises(nat.Cancelled):
            nat.build_atlas(model, context=ctx)


if __name__ == "__main__":
    unittest.main(verbosity=1)
