"""Esc in Blender's real window (run on a virtual screen with --enable-event-simulate): Generate
Atlas started from the window (its work in the background) and the CAD import of a large STEP
file, each stopped by Esc while it runs, leave the file exactly as it was (no object, mesh,
image or material added, the source still shown: without Esc it would have made its atlas);
Generate left to run makes its atlas.
The large file is one of the shared models (../shared/data/models beside the project). Run as:
blender --factory-startup --enable-event-simulate --python test_cancel.py -- --addon-dir DIR;
exits with 0 when every check passed."""

import os
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ADDON = os.path.abspath(argv[argv.index("--addon-dir") + 1])
MODELS = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data", "models"))
sys.path.insert(0, ADDON)
import addon_utils  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from window_run import check, run, view3d  # noqa: E402

def blocks():
    """What the file holds, by kind: the names of its objects, meshes, images and materials."""
    return {kind: sorted(b.name for b in getattr(bpy.data, kind)) for kind in ("objects", "meshes", "images", "materials")}


def running():
    from nurbs_atlas.operators import RUNNING
    return "atlas" in RUNNING


def suzanne():
    bpy.ops.wm.read_homefile(use_empty=True)
    win, area, region = view3d()
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.mesh.primitive_monkey_add()
    ob = bpy.context.view_layer.objects.active
    ob.modifiers.new("Subdivision", 'SUBSURF').levels = 2
    return ob


def generate(src):
    win, area, region = view3d()
    with bpy.context.temp_override(window=win, area=area, region=region, active_object=src, selected_objects=[src]):
        return bpy.ops.nurbs_atlas.generate('INVOKE_DEFAULT', texture_size=256)


def cases():
    addon_utils.enable("nurbs_atlas", default_set=True)

    # Generate, then Esc while it runs.
    src = suzanne()
    win, _, _ = view3d()  # (a new file makes new windows)
    before = blocks()
    check(generate(src) == {'RUNNING_MODAL'}, "Generate runs in the background from the window")
    for _ in range(100):  # until the work has started
        if running():
            break
        yield
    check(running(), "the sidebar shows the atlas being made")
    win.event_simulate(type='ESC', value='PRESS')
    win.event_simulate(type='ESC', value='RELEASE')
    for _ in range(1200):
        if not running():
            break
        yield
    check(not running(), "the run ends")
    check(blocks() == before, f"after Esc the file is as it was: {blocks()} against {before}")
    check(not src.hide_get(), "the source is still shown")

    # Generate left to run: the atlas is made.
    check(generate(src) == {'RUNNING_MODAL'}, "Generate again")
    for _ in range(1200):
        if not running() and bpy.data.objects.get(f"{src.name} Atlas") is not None:
            break
        yield
    check(bpy.data.objects.get(f"{src.name} Atlas") is not None, "left to run, it makes the atlas")

    # The CAD import of a large file, then Esc while Open CASCADE reads it.
    bpy.ops.wm.read_homefile(use_empty=True)
    before = blocks()
    path = os.path.join(MODELS, "Ventilator.stp")
    check(os.path.exists(path), f"the shared model {path} (CI always has ../shared)")
    win, area, region = view3d()
    with bpy.context.temp_override(window=win, area=area, region=region):
        started = bpy.ops.import_scene.nurbs_atlas_cad('EXEC_DEFAULT', filepath=path)
    check(started == {'RUNNING_MODAL'}, f"the import reads in the background from the window: {started}")
    # At once: the next events the window handles (a slow virtual screen may take seconds
    # per tick, as long as the whole read).
    win.event_simulate(type='ESC', value='PRESS')
    win.event_simulate(type='ESC', value='RELEASE')
    for _ in range(20):
        yield
    check(blocks() == before, f"after Esc the import made nothing: {blocks()} against {before}")


run(cases())
