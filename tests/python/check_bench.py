"""Checks what `nurbs-atlas bench --quick` wrote (run by CTest after bench_quick):
python3 tests/python/check_bench.py OUT_DIR (PYTHONPATH=addon)."""

import json
import os
import sys
import unittest

import numpy as np

from nurbs_atlas import _native as nat

OUT = sys.argv.pop(1) if len(sys.argv) > 1 else "build/test_out/bench"


class Bench(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(os.path.join(OUT, "bench.json")) as f:
            cls.bench = json.load(f)
        cls.models = {m["name"]: m for m in cls.bench["models"]}

    def test_cad_import_cost_is_measured(self):
        rows = {r["model"]: r for r in self.bench["cad_import"]}
        self.assertEqual(sorted(rows), ["knob", "part"])
        for r in rows.values():
            self.assertGreater(r["in_process"], 0.0)
            self.assertGreater(r["child"], 0.0)

    def test_models_and_no_failure(self):
        self.assertEqual(self.bench["failures"], [])
        self.assertEqual(sorted(self.models), ["demo", "knob", "part"])

    def test_ours_is_the_atlas_of_the_library(self):
        # The benchmark's figures are the library's own run on the same model.
        model = nat.split_closed_patches(nat.demo_model(), 4)[0]
        summary = nat.build_atlas(model, strictness="NONE").summary
        ours = self.models["demo"]["ours"]
        self.assertEqual(ours["charts"], summary["charts"])
        self.assertEqual(self.models["demo"]["patches"], model.patch_count)
        self.assertAlmostEqual(ours["continuous"]["l2_stretch"], summary["metrics"]["l2_stretch"], places=12)
        self.assertEqual(ours["within_tolerance"], summary["within_tolerance"])
        for m in self.models.values():
            o = m["ours"]
            self.assertEqual((o["overlaps_within"], o["overlaps_between"], o["flipped"]), (0, 0, 0), m["name"])
            self.assertLess(o["max_seam_gap"], 1e-3, m["name"])
            self.assertTrue(1.0 <= o["l2_stretch"] < 1.01, (m["name"], o["l2_stretch"]))
            self.assertTrue(0.1 < o["coverage"] <= 1.0, m["name"])
            self.assertGreater(o["seconds"]["total"], 0.0)

    def test_every_blender_method_measured(self):
        for m in self.models.values():
            for k in ("blender_abf", "blender_lscm", "blender_smart", "blender_lightmap"):
                row = m[k]
                self.assertNotIn("error", row, (m["name"], k))
                self.assertEqual(row["triangles"], m["ours"]["triangles"], (m["name"], k))
                self.assertGreaterEqual(row["charts"], 1)
                # Measured: a number >= 1, or inf where the method collapsed a triangle with an
                # area in 3D to none in UV (Smart UV on the knob's thinnest triangles).
                self.assertTrue(not np.isnan(row["l2_stretch"]) and row["l2_stretch"] >= 1.0 - 1e-9, (m["name"], k))
                self.assertAlmostEqual(sum(row["area_histogram"]), 1.0, places=6)
            # Seams at our chart boundaries: Blender's unwrap finds at least our charts as islands.
            self.assertGreaterEqual(m["blender_abf"]["charts"], m["ours"]["charts"], m["name"])

    def test_threshold_sweep(self):
        for m in self.bench["models"]:
            rows = m["threshold_sweep"]
            self.assertEqual([r["threshold"] for r in rows], [0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0], m["name"])
            self.assertTrue(all(1 <= r["charts"] <= m["patches"] for r in rows), m["name"])
            self.assertLessEqual(rows[-1]["charts"], rows[0]["charts"], m["name"])
            # The sweep's t = 0.1 is the main atlas.
            self.assertEqual(rows[2]["charts"], m["ours"]["charts"], m["name"])

    def test_cancellation_honoured(self):
        rows = [r for r in self.bench["cancel"]["rows"] if "latency" in r]
        self.assertTrue(rows)
        for r in rows:
            self.assertTrue(r["cancelled"], r)

    def test_scaling_rows(self):
        rows = self.bench["scaling"]["rows"]
        self.assertEqual([r["patches"] for r in rows], [10, 30])
        for r in rows:
            self.assertGreater(r["peak_rss_bytes"], 0)
            self.assertLess(r["peak_rss_bytes"], 2 ** 31)  # its own peak, not Blender's

    def test_reports(self):
        with open(os.path.join(OUT, "bench.md")) as f:
            md = f.read()
        for heading in ("## Our atlas, per model", "## Charts against the threshold", "## Against Blender on the same mesh",
                        "## Scaling", "## Cancellation"):
            self.assertIn(heading, md)
        for name in ("demo_layout.png", "demo_histograms.png", "scaling.png", "threshold_charts.png",
                     "demo_layout_t0.05.png", "demo_layout_t0.3.png"):
            with open(os.path.join(OUT, "pictures", name), "rb") as f:
                self.assertEqual(f.read(4), b"\x89PNG", name)


if __name__ == "__main__":
    unittest.main(verbosity=1)
