"""A catalogue of bad input through the add-on (issue 9), each case in its own headless
Blender process so that a crash shows as an exit code, not as a lost test run.

Run as a Blender test, this script starts one child Blender per case with
`--case NAME`; the child builds the scene, runs Generate Atlas (or the CAD import) and
checks the contract: either a clear error report and a scene exactly as before (same
objects, meshes, images, materials), or an atlas whose UVs pass the independent check."""

import os
import subprocess
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

CASES = ["nan", "inf", "weight_zero", "weight_negative", "all_invalid", "point", "line", "scale_tiny",
         "scale_huge", "duplicate", "cad_rejected", "empty_mesh", "mesh_nan", "trim_open", "trim_self_intersecting",
         "trim_crossing_hole", "patches_many"]
# Patches in the many-objects case: 2,500 keeps the test to seconds; the benchmark runs
# 10,000 through the same pipeline (sheet:10000). NURBS_ATLAS_MANY_PATCHES sets another count.
MANY = int(os.environ.get("NURBS_ATLAS_MANY_PATCHES", "2500"))


def _case_arg():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    return argv[argv.index("--case") + 1] if "--case" in argv else None


def _strip_case(argv):
    if "--case" in argv:
        i = argv.index("--case")
        return argv[:i] + argv[i + 2:]
    return argv


case = _case_arg()
if case is not None:
    sys.argv = _strip_case(sys.argv)
args = harness.setup()


def _surface(points, name="bad"):
    """A SURFACE object of one 4x4 NURBS spline with the given (16, 4) points (xyz, w)."""
    bpy.ops.surface.primitive_nurbs_surface_surface_add()
    ob = bpy.context.active_object
    ob.name = name
    sp = ob.data.splines[0]
    sp.points.foreach_set("co", np.asarray(points, dtype=np.float32).ravel())
    ob.data.update_tag()
    return ob


def _grid(scale=1.0, z=None):
    u, v = np.meshgrid(np.linspace(-1, 1, 4), np.linspace(-1, 1, 4))
    zz = 0.3 * u * v if z is None else z
    return np.column_stack([u.ravel() * scale, v.ravel() * scale, np.ravel(zz) * scale, np.ones(16)])


def _counts():
    return (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.images), len(bpy.data.materials),
            len(bpy.data.curves))


def _run_generate(c, what):
    before = _counts()
    try:
        result = bpy.ops.nurbs_atlas.generate(texture_size=256)
        report = ""
    except RuntimeError as exc:  # background mode raises the operator's error report
        result, report = {'CANCELLED'}, str(exc)
    if result == {'FINISHED'}:
        atlas = bpy.context.view_layer.objects.active
        chk = harness.atlas_uv_check(atlas)
        c.check(chk["overlaps_between_charts"] == 0 and chk["flipped"] == 0,
                f"{what}: a valid atlas: {chk}")
        print(f"{what}: atlas written, {chk}")
    else:
        c.check(_counts() == before, f"{what}: refused and the scene unchanged ({before} -> {_counts()})")
        c.check(bool(report), f"{what}: a report says why")
        print(f"{what}: refused: {report.strip()[:300]}")
        if what.startswith("trim_"):
            c.check("face" in report and "trims[" in report, f"{what}: the report names the face and the loop: {report}")


def _cad_knob_with_trims(edit):
    """The embedded knob through the CAD importer, then `edit(trimmed patches)` applied to
    the exact model it keeps on the object (as a damaged file or .blend would carry it)."""
    import json

    from nurbs_atlas.core.native import native
    from nurbs_atlas.blender_io.sources import CAD_KEY

    path = os.path.join(args.out, "knob.brep")
    native().write_cad_revolved_part(path)
    bpy.ops.import_scene.nurbs_atlas_cad(filepath=path)
    ob = bpy.context.active_object
    data = json.loads(ob[CAD_KEY])
    trimmed = [p for p in data["patches"] if p["trims"]]
    edit(trimmed)
    ob[CAD_KEY] = json.dumps(data)
    ob.select_set(True)


def _domain(p):
    ku, kv = p["knots_u"], p["knots_v"]
    return (ku[p["order_u"] - 1], ku[-p["order_u"]]), (kv[p["order_v"] - 1], kv[-p["order_v"]])


def _polyline(points):
    """A trim curve of order 2 through `points` (domain coordinates)."""
    n = len(points)
    return {"order": 2, "knots": [0.0] + [float(i) for i in range(n)] + [float(n - 1)],
            "points": [list(map(float, q)) for q in points], "weights": []}


def _sheet_objects(count):
    """`count` SURFACE objects, one bicubic spline each, tiling a wavy sheet (a model of
    `count` patches, as Blender users build them: many objects)."""
    bpy.ops.surface.primitive_nurbs_surface_surface_add()
    base = bpy.context.active_object
    grid = _grid()
    side = int(np.ceil(np.sqrt(count)))
    for k in range(count):
        i, j = k % side, k // side
        ob = base if k == 0 else base.copy()
        if k:
            ob.data = base.data.copy()
            bpy.context.collection.objects.link(ob)
        p = grid.copy()
        p[:, 0] += 2.0 * i
        p[:, 1] += 2.0 * j
        p[:, 2] = 0.2 * np.sin(p[:, 0]) * np.cos(0.8 * p[:, 1])
        ob.data.splines[0].points.foreach_set("co", p.astype(np.float32).ravel())
        ob.select_set(True)
    bpy.context.view_layer.objects.active = base


def run_case(c, name):
    bpy.ops.wm.read_homefile(use_empty=True)
    if name == "nan":
        p = _grid()
        p[5, 0] = np.nan
        _surface(p)
    elif name == "inf":
        p = _grid()
        p[5, 2] = np.inf
        _surface(p)
    elif name == "weight_zero":
        p = _grid()
        p[6, 3] = 0.0
        _surface(p)
    elif name == "weight_negative":
        p = _grid()
        p[6, 3] = -1.0
        _surface(p)
    elif name == "all_invalid":
        ob = _surface(_grid())
        ob.data.splines[0].order_u = 6  # more than the 4 points: Blender itself draws nothing
    elif name == "point":
        _surface(np.tile([0.5, 0.5, 0.5, 1.0], (16, 1)))
    elif name == "line":
        t = np.linspace(0, 1, 16)
        _surface(np.column_stack([t, 2 * t, 3 * t, np.ones(16)]))
    elif name == "scale_tiny":
        _surface(_grid(1e-9))
    elif name == "scale_huge":
        _surface(_grid(1e9))
    elif name == "duplicate":
        _surface(_grid(), "a")
        _surface(_grid(), "b")
        for ob in bpy.data.objects:
            ob.select_set(True)
    elif name == "cad_rejected":
        path = os.path.join(args.out, "rejected.step")
        with open(path, "w") as f:
            f.write("ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=ADVANCED_FACE('',(#2),#3,.T.);\nENDSEC;\nEND-ISO-10303-21;\n")
        before = _counts()
        try:
            result = bpy.ops.import_scene.nurbs_atlas_cad(filepath=path)
        except RuntimeError as exc:
            result = str(exc)
        c.check(result == {'CANCELLED'} or "rejected.step" in str(result), f"CAD file refused: {result}")
        c.check(_counts() == before, "nothing added")
        return
    elif name == "empty_mesh":
        me = bpy.data.meshes.new("empty")
        ob = bpy.data.objects.new("empty", me)
        bpy.context.collection.objects.link(ob)
        ob.select_set(True)
        bpy.context.view_layer.objects.active = ob
    elif name == "mesh_nan":
        bpy.ops.mesh.primitive_cube_add()
        ob = bpy.context.active_object
        co = np.empty(3 * len(ob.data.vertices), dtype=np.float32)
        ob.data.vertices.foreach_get("co", co)
        co[4] = np.nan
        ob.data.vertices.foreach_set("co", co)
    elif name == "trim_open":
        def drop_last_curve(trimmed):  # a loop of several curves no longer closes
            loop = next(lp for p in trimmed for lp in p["trims"] if len(lp["curves"]) > 1)
            loop["curves"].pop()
        _cad_knob_with_trims(drop_last_curve)
    elif name == "trim_self_intersecting":
        def bow_tie(trimmed):
            p = trimmed[0]
            (u0, u1), (v0, v1) = _domain(p)
            p["trims"] = [{"outer": True, "curves": [_polyline([(u0, v0), (u1, v1), (u1, v0), (u0, v1), (u0, v0)])]}]
        _cad_knob_with_trims(bow_tie)
    elif name == "trim_crossing_hole":
        def crossing_hole(trimmed):  # a hole sticking out through the outer loop
            p = trimmed[0]
            (u0, u1), (v0, v1) = _domain(p)
            du, dv = u1 - u0, v1 - v0
            at = lambda a, b: (u0 + a * du, v0 + b * dv)  # noqa: E731
            outer = [at(0.1, 0.1), at(0.6, 0.1), at(0.6, 0.9), at(0.1, 0.9), at(0.1, 0.1)]
            hole = [at(0.5, 0.3), at(0.5, 0.7), at(0.8, 0.7), at(0.8, 0.3), at(0.5, 0.3)]  # clockwise
            p["trims"] = [{"outer": True, "curves": [_polyline(outer)]}, {"outer": False, "curves": [_polyline(hole)]}]
        _cad_knob_with_trims(crossing_hole)
    elif name == "patches_many":
        import resource
        import time

        t0 = time.perf_counter()
        _sheet_objects(MANY)
        t1 = time.perf_counter()
        before = _counts()
        result = bpy.ops.nurbs_atlas.generate(texture_size=2048, resolution=2)
        t2 = time.perf_counter()
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        c.check(result == {'FINISHED'}, f"{MANY} patches: an atlas ({result})")
        atlas = bpy.context.view_layer.objects.active
        chk = harness.atlas_uv_check(atlas)
        c.check(chk["overlaps_between_charts"] == 0 and chk["flipped"] == 0, f"{MANY} patches: a valid atlas: {chk}")
        c.check(len(bpy.data.objects) == before[0] + 1, f"{MANY} patches: one atlas object added")
        print(f"{name}: atlas written: {MANY} objects built in {t1 - t0:.1f} s, generate {t2 - t1:.1f} s, "
              f"Blender's peak memory {peak:.0f} MB, {chk}")
        return
    _run_generate(c, name)


c = harness.Checks()
if case is not None:
    c.run(run_case, case)
    c.finish()
else:
    # The parent: one child Blender per case; a crash is a non-zero exit.
    here = os.path.abspath(__file__)
    for name in CASES:
        # Blender itself, or (bpy as a Python module, pip's bpy) the same interpreter.
        start = ([bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1", "--python", here]
                 if bpy.app.binary_path else [sys.executable, here])
        cmd = start + ["--", "--addon-dir", args.addon_dir, "--out", args.out, "--case", name]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        lines = [ln for ln in proc.stdout.splitlines() if ln.startswith((name + ":", "FAIL"))]
        print(f"[{name}] exit {proc.returncode}: " + " | ".join(lines)[:400])
        c.check(proc.returncode == 0, f"{name}: the child Blender ended cleanly (exit {proc.returncode})"
                + ("" if proc.returncode == 0 else "\n" + proc.stdout[-2000:] + proc.stderr[-2000:]))
    c.finish()
