"""The add-on's plain-Python core (no bpy): what it reports after Generate.
Run with /usr/bin/python3 tests/python/test_core.py (PYTHONPATH=addon)."""

import os
import sys
import unittest

import numpy as np

from nurbs_atlas.blender_io.mesh_out import join_sewn_corners, stitch_t_junctions, weld
from nurbs_atlas.core import figures
from nurbs_atlas.core.native import native
from nurbs_atlas.core.options import DEFAULTS, PREFERENCE_OPTIONS, RANGES, option_value, stored_texture_size

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "bench"))
import measure  # noqa: E402


class StretchWarnings(unittest.TestCase):
    def test_names_the_worst_patches_first(self):
        l2 = [1.0, 2.5, 1.2, 7.0, 2.5, 3.0, 2.0]
        labels = [f"patch {p}" for p in range(len(l2))]
        w = figures.stretch_warnings(l2, labels, "WEAK")
        self.assertEqual(len(w), 4)
        self.assertTrue(w[0].startswith("patch 3: L2 stretch 7.00"))
        self.assertTrue(w[1].startswith("patch 5: L2 stretch 3.00"))
        self.assertTrue(w[2].startswith("patch 1: L2 stretch 2.50"))  # a tie goes by patch
        self.assertEqual(w[3], "1 more patches stretch over 2")
        self.assertIn("strictness None", w[0])

    def test_at_the_limit_or_below_nothing(self):
        self.assertEqual(figures.stretch_warnings([1.0, 2.0, 1.9], ["a", "b", "c"], "STRONG"), [])

    def test_advice_follows_the_strictness(self):
        self.assertIn("holds its rotation", figures.stretch_warnings([3.0], ["a"], "STRONG")[0])
        none = figures.stretch_warnings([3.0], ["a"], "NONE")[0]
        self.assertNotIn("strictness None", none)
        self.assertIn("grid cells", none)


class OptionRanges(unittest.TestCase):
    """The add-on's sliders stay inside what the core accepts (its one table, options.h): a
    value the add-on offers is never refused by build_atlas."""

    def test_within_the_core(self):
        core = native().atlas_option_ranges()
        self.assertEqual(sorted(core), ["grid_cells", "margin", "texture_height", "texture_size", "texture_width",
                                        "threshold", "tiles"])
        for name, (lo, hi) in RANGES.items():
            if name not in core:
                continue  # tessellation options: the add-on's own
            self.assertGreaterEqual(lo, core[name]["min"], name)
            self.assertLessEqual(hi, core[name]["max"], name)
            self.assertTrue(lo <= DEFAULTS.get(name, DEFAULTS["texture_width"]) <= hi, name)
        self.assertTrue(set(core) <= set(RANGES))


class StoredTextureSize(unittest.TestCase):
    """The image size a stored atlas's sewing pattern needs, from its stored options."""

    def test_both_sides_or_one_square(self):
        self.assertEqual(stored_texture_size({"texture_width": 1024, "texture_height": 256}), (1024, 256))
        self.assertEqual(stored_texture_size({"texture_size": 512}), (512, 512))
        self.assertEqual(stored_texture_size({}), (DEFAULTS["texture_width"], DEFAULTS["texture_height"]))


class OptionPrecedence(unittest.TestCase):
    """One rule for which value an option takes: the operator's argument, then the scene's
    own value, then the add-on preference (for the options it holds), then the scene's."""

    def test_argument_first(self):
        self.assertEqual(option_value("threshold", argument=0.5, scene=0.2, scene_own=True, preference=0.3), 0.5)

    def test_then_the_scene_where_it_has_its_own(self):
        self.assertEqual(option_value("threshold", scene=0.2, scene_own=True, preference=0.3), 0.2)

    def test_then_the_preference(self):
        self.assertEqual(option_value("threshold", scene=0.2, scene_own=False, preference=0.3), 0.3)
        self.assertEqual(option_value("strictness", scene="WEAK", preference="NONE"), "NONE")

    def test_the_scene_for_what_the_preferences_do_not_hold(self):
        self.assertNotIn("texture_width", PREFERENCE_OPTIONS)
        self.assertEqual(option_value("texture_width", scene=1024, preference=4096), 1024)
        self.assertEqual(option_value("margin"), DEFAULTS["margin"])

    def test_an_argument_equal_to_the_default_still_wins(self):
        # Given is given: a script asking for 0.1 gets 0.1 whatever the preference says.
        self.assertEqual(option_value("threshold", argument=DEFAULTS["threshold"], preference=0.3),
                         DEFAULTS["threshold"])


def _islands(tris, corner_uv):
    """UV islands as Blender joins them: triangles across edges whose corners' UVs agree."""
    return int(measure.islands(np.asarray(tris), np.asarray(corner_uv).reshape(-1, 3, 2), 1e-12).max()) + 1


class TJunctions(unittest.TestCase):
    """A chart whose two patches are meshed apart along their sewn seam is one UV island once
    its T-junctions are split (Blender joins islands across shared edges only)."""

    @staticmethod
    def mesh(right_chart=0):
        # The unit square in two triangles (patch 0), beside [1, 2] × [0, 1] as a 2 × 2 grid of
        # quads (patch 1): the grid's vertex (1, 0.5) lies on the square's edge. UV = position / 2.
        left = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
        right = [[1 + 0.5 * i, 0.5 * j, 0] for j in range(3) for i in range(3)]
        pos = np.array(left + right, dtype=float)
        tris = [[0, 1, 2], [0, 2, 3]]
        for j in range(2):
            for i in range(2):
                a = 4 + 3 * j + i
                tris += [[a, a + 1, a + 4], [a, a + 4, a + 3]]
        tris = np.array(tris)
        verts, welded, _ = weld(pos, tris, 1e-9)
        corner_uv = (pos[:, :2] / 2)[tris].reshape(-1, 2)
        chart = np.array([0, 0] + [right_chart] * 8)
        return verts, welded, corner_uv, chart

    def test_split_joins_the_chart(self):
        verts, tris, uv, chart = self.mesh()
        self.assertEqual(_islands(tris, uv), 2)
        t, u, p, source = stitch_t_junctions(verts, tris, uv, uv, chart)
        u = join_sewn_corners(t.reshape(-1), np.repeat(chart[source], 3), u, np.full(len(t), 3))
        self.assertEqual(len(t), 11)  # the square's triangle along the seam in two
        self.assertEqual(_islands(t, u), 1)
        self.assertEqual(sorted(np.bincount(source).tolist()), [1] * 9 + [2])
        area = lambda q: 0.5 * np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0])  # noqa: E731
        a = area(u.reshape(-1, 3, 2))
        self.assertTrue((a > 0).all())  # nothing turned over
        self.assertAlmostEqual(float(a.sum()), 0.5, places=12)  # the UV layout unchanged: 1 × 2 / 4
        # The new corners: the square's two triangles along the seam meet at the grid's vertex,
        # its (u,v) halfway along the square's edge.
        v = int(np.flatnonzero(np.isclose(verts, [1.0, 0.5, 0.0]).all(axis=1))[0])
        new = (t == v) & (source[:, None] < 2)
        self.assertEqual(int(new.sum()), 2)
        self.assertTrue(np.allclose(p.reshape(-1, 3, 2)[new], [0.5, 0.25]))

    def test_other_chart_and_conforming_mesh_left_alone(self):
        verts, tris, uv, chart = self.mesh(right_chart=1)  # a cut seam: two charts
        t, u, _, _ = stitch_t_junctions(verts, tris, uv, uv, chart)
        self.assertTrue(np.array_equal(t, tris) and np.array_equal(u, uv))
        t2, u2, _, _ = stitch_t_junctions(verts, t[:2], u[:6], u[:6], chart[:2])  # no T-junction
        self.assertTrue(np.array_equal(t2, tris[:2]))
        verts, tris, uv, chart = self.mesh()  # the square not to be split (a subdivision level's grid)
        t3, _, _, _ = stitch_t_junctions(verts, tris, uv, uv, chart, tri_stitch=[False] * 2 + [True] * 8)
        self.assertTrue(np.array_equal(t3, tris))


if __name__ == "__main__":
    unittest.main(verbosity=1)
