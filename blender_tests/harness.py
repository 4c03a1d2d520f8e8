"""Shared set-up of the headless Blender tests: argument parsing, enabling the
add-on from the source tree, an empty scene, and a tiny check/report helper.
Run as: blender -b --factory-startup --python-exit-code 1 --python test_x.py -- --addon-dir DIR --out DIR"""

import argparse
import os
import sys
import traceback


def setup():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser()
    ap.add_argument("--addon-dir", default=os.path.join(os.path.dirname(__file__), "..", "addon"))
    ap.add_argument("--out", default=os.path.join("/tmp", "nurbs_atlas_blender_tests"))
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    import addon_utils
    import bpy

    sys.path.insert(0, os.path.abspath(args.addon_dir))
    bpy.ops.wm.read_homefile(use_empty=True)
    mod = addon_utils.enable("nurbs_atlas", default_set=True, persistent=True)
    if mod is None:
        raise SystemExit("could not enable the nurbs_atlas add-on from " + args.addon_dir)
    bpy.ops.wm.read_homefile(use_empty=True)
    return args


def atlas_uv_check(ob):
    """The native independent UV check on an atlas object as Blender holds it: every
    face corner its own vertex (UVs are per corner), charts from the stored atlas."""
    import json

    import numpy as np
    from nurbs_atlas.blender_io.mesh_out import read_corners
    from nurbs_atlas.core import model_store
    from nurbs_atlas.core.native import native

    mesh = ob.data
    patch_of, _, uv = read_corners(mesh)
    co = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    vi = np.empty(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", vi)
    data = json.loads(ob["nurbs_atlas"])
    chart = model_store.patch_charts(data)
    # Seam gaps only between patches sewn along a seam (and cut along none), as the atlas says.
    measure = None
    if "seam_pairs" in data:
        sewn = {tuple(sorted(p)) for p, st in zip(data["seam_pairs"], data["seam_states"]) if st in (0, "sewn")}
        cut = {tuple(sorted(p)) for p, st in zip(data["seam_pairs"], data["seam_states"]) if st not in (0, "sewn")}
        measure = np.array(sorted(sewn - cut), dtype=np.int32).reshape(-1, 2)
    return native().uv_check(co.reshape(-1, 3).astype(np.float64)[vi], uv.astype(np.float64),
                             np.arange(len(vi), dtype=np.int32).reshape(-1, 3), patch_of[::3].astype(np.int32), chart,
                             measure)


def uv_islands(mesh):
    """UV islands as Blender's own operators take them: faces joined across every edge whose
    UVs agree at both ends (the benchmark's measure, to 1e-6)."""
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
    import blender_uv
    import measure

    _, triangles, corner_uv = blender_uv.corner_arrays(mesh)
    return int(measure.islands(triangles, corner_uv, 1e-6).max()) + 1


def signed_volume(mesh):
    """Volume the mesh encloses, by the divergence theorem: > 0 when its faces point outward."""
    import numpy as np

    co = np.empty(3 * len(mesh.vertices), dtype=np.float64)
    mesh.vertices.foreach_get("co", co)
    vi = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", vi)
    t = co.reshape(-1, 3)[vi.reshape(-1, 3)]
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)


def miswound_edges(mesh):
    """Edges of a triangle mesh that two triangles run in the same direction (faces wound
    against each other; 0 for a consistently wound mesh)."""
    import numpy as np

    vi = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", vi)
    tri = vi.reshape(-1, 3)
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int((counts > 1).sum())


class Checks:
    """Collects failures so one run reports all of them; exit code 1 when any failed."""

    def __init__(self):
        self.passed = 0
        self.failed = []

    def check(self, ok, what):
        if ok:
            self.passed += 1
        else:
            self.failed.append(what)
            print("FAIL:", what)

    def run(self, fn, *a):
        try:
            fn(self, *a)
        except Exception:  # a crash in one case is a failure, not the end of the run
            self.failed.append(fn.__name__ + ": " + traceback.format_exc())
            print("FAIL:", fn.__name__)
            traceback.print_exc()

    def finish(self):
        print(f"{self.passed} passed, {len(self.failed)} failed")
        if self.failed:
            sys.exit(1)
