"""The add-on skeleton: clean register/unregister, preferences with the atlas
defaults, and extraction of selected SURFACE objects that reports (never fails
on) hidden and invalid splines, naming them."""

import math
import os
import sys

import bpy
import addon_utils  # after bpy: run as a module (pip's bpy), bpy puts it on the path
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

args = harness.setup()
from nurbs_atlas.blender_io.extract import Source, extract_surfaces, spline_points_world  # noqa: E402


def test_preferences(c):
    prefs = bpy.context.preferences.addons["nurbs_atlas"].preferences
    c.check(prefs.strictness == "WEAK", f"default strictness {prefs.strictness}")
    c.check(abs(prefs.threshold - 0.1) < 1e-6, f"default threshold {prefs.threshold}")
    c.check(prefs.grid_cells == 16, f"default grid cells {prefs.grid_cells}")
    prefs.strictness = "STRONG"
    c.check(prefs.strictness == "STRONG", "preferences are writable")
    prefs.strictness = "WEAK"


def test_register_cycle(c):
    addon_utils.disable("nurbs_atlas", default_set=True)
    c.check(not hasattr(bpy.types.Scene, "nurbs_atlas"), "unregister removes the scene settings")
    c.check(not hasattr(bpy.ops.nurbs_atlas, "check") or "check" not in dir(bpy.ops.nurbs_atlas),
            "unregister removes the operators")
    addon_utils.enable("nurbs_atlas", default_set=True, persistent=True)
    c.check(hasattr(bpy.types.Scene, "nurbs_atlas"), "register again restores them")
    c.check(bpy.context.scene.nurbs_atlas.grid_cells == 16, "scene settings have the defaults")


def new_surface(kind, location):
    getattr(bpy.ops.surface, f"primitive_nurbs_surface_{kind}_add")(location=location)
    return bpy.context.active_object


def test_extraction(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    a = new_surface("sphere", (0, 0, 0))
    b = new_surface("surface", (3, 0, 0))
    b.rotation_euler = (0.0, 0.0, math.pi / 2)
    b.scale = (2, 2, 2)
    bpy.context.view_layer.update()
    # A second spline in b, then hide it; a third with a zero weight.
    bpy.context.view_layer.objects.active = b
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.curve.select_all(action='DESELECT')
    bpy.ops.surface.primitive_nurbs_surface_surface_add(location=(3, 3, 0))
    bpy.ops.surface.primitive_nurbs_surface_surface_add(location=(3, -3, 0))
    bpy.ops.object.mode_set(mode='OBJECT')
    c.check(len(b.data.splines) == 3, f"b has {len(b.data.splines)} splines")
    b.data.splines[1].hide = True
    sp = b.data.splines[2]
    co = np.empty(len(sp.points) * 4, dtype=np.float32)
    sp.points.foreach_get("co", co)
    co[4 * 5 + 3] = 0.0  # weight of point 5
    sp.points.foreach_set("co", co)
    ex = extract_surfaces([a, b])
    c.check(ex.model.patch_count == 2, f"two patches kept, got {ex.model.patch_count}")
    c.check(ex.sources == [Source(a.name, 0), Source(b.name, 0)], f"sources {ex.sources}")
    kinds = {(s.object_name, s.spline_index): s for s in ex.skipped}
    hidden = kinds.get((b.name, 1))
    c.check(hidden is not None and hidden.kind == "hidden", f"hidden spline reported: {ex.skipped}")
    bad = kinds.get((b.name, 2))
    c.check(bad is not None and bad.kind == "invalid" and "weight" in bad.reason and "points[5]" in bad.reason
            and b.name in bad.message() and "spline 2" in bad.message(), f"zero weight reported: {bad}")
    # World transform applied: the first control point of b matches matrix_world @ co.
    want = spline_points_world(b.data.splines[0], b.matrix_world)[0, :3]
    got = ex.model.surface(1).points[0, 0]
    c.check(np.allclose(want, got, atol=1e-6), f"world transform: {want} vs {got}")
    c.check(abs(got[0] - 3.0) > 0.5 or abs(got[1]) > 0.5, "point actually moved by the transform")
    c.check(ex.model.validate() == [], f"kept patches validate: {ex.model.validate()}")
    # The check operator reports and does not fail.
    for ob in (a, b):
        ob.select_set(True)
    bpy.context.view_layer.objects.active = a
    result = bpy.ops.nurbs_atlas.check()
    c.check(result == {'FINISHED'}, f"check operator: {result}")
    msg = bpy.context.scene.nurbs_atlas.last_message
    c.check("2 patches" in msg and "2 splines skipped" in msg, f"last message: {msg}")


def test_flatten_blender_sphere(c):
    """Blender's own NURBS sphere primitive (cyclic, with poles): finite, no grid fold-overs."""
    from nurbs_atlas.core.native import native

    bpy.ops.wm.read_homefile(use_empty=True)
    ob = new_surface("sphere", (0, 0, 0))
    ex = extract_surfaces([ob])
    c.check(ex.model.patch_count == 1, f"sphere patches {ex.model.patch_count}")
    (r,) = native().flatten(ex.model)
    c.check(np.isfinite(r["grid_flat"]).all(), "sphere flattening finite")
    c.check(r["dropped_springs"] > 0, f"pole springs dropped: {r['dropped_springs']}")
    c.check(r["grid_foldovers"] == 0, f"sphere grid fold-overs {r['grid_foldovers']}")
    c.check(np.isfinite(r["metrics"]["l2_stretch"]), f"sphere L2 {r['metrics']['l2_stretch']}")
    print(f"Blender NURBS sphere: energy {r['energy']:.4g}, L2 {r['metrics']['l2_stretch']:.4f}, "
          f"Linf {r['metrics']['linf_stretch']:.4g}, texture fold-over samples {r['metrics']['foldovers']}")


c = harness.Checks()
c.run(test_preferences)
c.run(test_register_cycle)
c.run(test_extraction)
c.run(test_flatten_blender_sphere)
c.finish()
