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
         "scale_huge", "duplicate", "cad_rejected", "empty_mesh", "mesh_nan"]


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
    _run_generate(c, name)


c = harness.Checks()
if case is not None:
    c.run(run_case, case)
    c.finish()
else:
    # The parent: one child Blender per case; a crash is a non-zero exit.
    here = os.path.abspath(__file__)
    for name in CASES:
        cmd = [bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1", "--python", here, "--",
               "--addon-dir", args.addon_dir, "--out", args.out, "--case", name]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        lines = [ln for ln in proc.stdout.splitlines() if ln.startswith((name + ":", "FAIL"))]
        print(f"[{name}] exit {proc.returncode}: " + " | ".join(lines)[:400])
        c.check(proc.returncode == 0, f"{name}: the child Blender ended cleanly (exit {proc.returncode})"
                + ("" if proc.returncode == 0 else "\n" + proc.stdout[-2000:] + proc.stderr[-2000:]))
    c.finish()
