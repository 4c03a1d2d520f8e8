"""A damaged CAD file never takes Blender down: seeded damaged variants of the embedded part
that crash Open CASCADE when read in-process (each tried in a separate Python first) are
imported through File › Import › CAD model; Blender stays alive, every import is cancelled
with an error, and the scene is unchanged. A sound file still imports."""

import os
import subprocess
import sys

import bpy

sys.path.insert(0, os.path.dirname(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "python"))
import harness  # noqa: E402
from cad_damage import damage  # noqa: E402

args = harness.setup()
from nurbs_atlas.core.native import native  # noqa: E402

ADDON = os.path.abspath(args.addon_dir)


def crashes_in_process(path):
    """Whether Open CASCADE, in a Python of its own, dies by a signal reading and meshing `path`."""
    code = ("import sys; sys.path.insert(0, %r); from nurbs_atlas.core.native import native; "
            "native().read_cad(%r).tessellate(1e-3)") % (ADDON, path)
    return subprocess.run(["/usr/bin/python3", "-c", code], capture_output=True, timeout=300).returncode < 0


def scene_state():
    return (sorted(o.name for o in bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials))


def test_crashing_files(c):
    sources = []
    for ext in (".step", ".igs"):
        path = os.path.join(args.out, "part" + ext)
        native().write_cad_demo_part(path)
        sources.append(path)
    found = []
    for seed in range(400):
        src = sources[seed % 2]
        base, ext = os.path.splitext(os.path.basename(src))
        path = os.path.join(args.out, f"{base}-damaged-{seed}{ext}")
        with open(path, "wb") as f, open(src, "rb") as g:
            f.write(damage(g.read(), seed))
        if crashes_in_process(path):
            found.append(path)
        if len(found) == 10:
            break
    c.check(len(found) == 10, f"10 damaged files that crash Open CASCADE in-process found: {len(found)}")
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_cube_add()
    before = scene_state()
    for path in found:
        name = os.path.basename(path)
        try:  # from a script, an operator that reports an error raises it
            result = bpy.ops.import_scene.nurbs_atlas_cad(filepath=path)
            c.check(False, f"{name}: import reports an error: {result}")
        except RuntimeError as exc:
            c.check(name in str(exc) and "crashed" in str(exc), f"{name}: the error names the file and the crash: {exc}")
        c.check(scene_state() == before, f"{os.path.basename(path)}: scene unchanged: {scene_state()} vs {before}")
    # Still alive, and a sound file imports.
    c.check(bpy.ops.import_scene.nurbs_atlas_cad(filepath=sources[0]) == {'FINISHED'}, "a sound file imports afterwards")


def test_time_limit_preference(c):
    """The add-on preference bounds the reader: a large file cut off after 1 s, nothing added."""
    path = os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data", "models", "nist_ctc_02_asme1_ap242-e2.stp")
    c.check(os.path.isfile(path), f"{path} present (CI has ../shared)")
    if not os.path.isfile(path):
        return
    prefs = bpy.context.preferences.addons["nurbs_atlas"].preferences
    bpy.ops.wm.read_homefile(use_empty=True)
    before = scene_state()
    limit = prefs.cad_time_limit
    prefs.cad_time_limit = 1.0
    try:
        bpy.ops.import_scene.nurbs_atlas_cad(filepath=path)
        c.check(False, "a read longer than the time limit is stopped")
    except RuntimeError as exc:
        c.check("longer than 1 s" in str(exc) and "nist_ctc_02" in str(exc), f"stopped by the time limit: {exc}")
    finally:
        prefs.cad_time_limit = limit
    c.check(scene_state() == before, "scene unchanged after the time limit")


if __name__ == "__main__":
    checks = harness.Checks()
    checks.run(test_crashing_files)
    checks.run(test_time_limit_preference)
    checks.finish()
