"""Blender's conventions, headless: Generate in the UV and Object menus, a reason on a
disabled button, Generate on an atlas (what the redo panel polls) making it again in
place, and one precedence for the options — the scene follows the preferences until it
has values of its own, an operator argument wins, and every route gives the same atlas."""

import json
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

args = harness.setup()
from nurbs_atlas import ui  # noqa: E402
from nurbs_atlas.properties import ATLAS_OPTIONS  # noqa: E402

STORE_KEY = "nurbs_atlas"


def prefs():
    return bpy.context.preferences.addons["nurbs_atlas"].preferences


def cylinder_scene():
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.surface.primitive_nurbs_surface_cylinder_add(location=(0, 0, 0))
    return bpy.context.active_object


def atlases():
    return [ob for ob in bpy.data.objects if STORE_KEY in ob]


def stored(ob):
    return json.loads(ob[STORE_KEY])


def test_menus(c):
    for menu, draw in ui.MENUS:
        funcs = getattr(getattr(bpy.types, menu).draw, "_draw_funcs", [])
        c.check(draw in funcs, f"Generate is in {menu}")


def refusal(op):
    """What calling operator `op` with a failing poll says ("" when it runs)."""
    try:
        op()
    except RuntimeError as exc:
        return str(exc)
    return ""


def test_disabled_button_says_why(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    c.check(not bpy.ops.nurbs_atlas.generate.poll(), "Generate is disabled with nothing selected")
    message = refusal(bpy.ops.nurbs_atlas.generate)
    c.check("Select NURBS surfaces" in message, f"the poll failure says what to select: {message!r}")
    message = refusal(bpy.ops.nurbs_atlas.retessellate)
    c.check("active object" in message, f"Retessellate says it needs an atlas: {message!r}")


def test_generate_on_an_atlas(c):
    """With only the new atlas selected (as after Generate, where the redo panel polls),
    Generate passes its poll and makes the atlas again from its sources, in its place."""
    cyl = cylinder_scene()
    c.check(bpy.ops.nurbs_atlas.generate(threshold=0.1, texture_size=256, resolution=4) == {'FINISHED'}, "generate")
    made = atlases()
    c.check(len(made) == 1 and bpy.context.selected_objects == made, f"only the atlas is selected: {made}")
    if len(made) != 1:
        return
    name = made[0].name
    # The atlas lies on its source: the source is hidden (kept), so nothing z-fights.
    c.check(cyl.hide_get() and not made[0].hide_get(), "the source is hidden, the atlas shown")
    c.check(bpy.ops.nurbs_atlas.generate.poll(), "Generate polls true with the atlas selected")
    c.check(bpy.ops.nurbs_atlas.generate(threshold=0.3, texture_size=256, resolution=4) == {'FINISHED'},
            "generate on the atlas")
    again = atlases()
    c.check(len(again) == 1 and again[0].name == name, f"one atlas, named as before: {[o.name for o in again]}")
    if again:
        c.check(abs(stored(again[0])["options"]["threshold"] - 0.3) < 1e-6, "made at the new threshold")
    c.check(cyl.name in bpy.data.objects, "the source is kept")
    c.check(bpy.ops.nurbs_atlas.generate(hide_sources=False, texture_size=256, resolution=4) == {'FINISHED'},
            "generate on the atlas, sources shown")
    c.check(not cyl.hide_get(), "Hide Sources off: the source shows again")
    again = atlases()
    # Its source deleted, an atlas cannot be made again: an error, nothing changed.
    bpy.data.objects.remove(cyl)
    again[0].select_set(True)
    before = len(bpy.data.objects)
    try:
        result = bpy.ops.nurbs_atlas.generate()
    except RuntimeError:
        result = {'CANCELLED'}
    c.check(result == {'CANCELLED'} and len(bpy.data.objects) == before, f"no source: cancelled, {result}")


def test_one_precedence(c):
    p = prefs()
    saved = {name: getattr(p, name) for name in ("strictness", "threshold", "grid_cells")}
    try:
        cylinder_scene()
        s = bpy.context.scene.nurbs_atlas
        # The scene follows the preferences...
        p.threshold = 0.3
        p.strictness = 'NONE'
        c.check(abs(s.threshold - 0.3) < 1e-6 and s.strictness == 'NONE',
                f"the sidebar shows the preferences: {s.threshold}, {s.strictness}")
        # ... and a scripted run uses what the sidebar shows.
        bpy.ops.nurbs_atlas.generate(texture_size=256, resolution=4)
        scripted = atlases()[-1]
        opts = stored(scripted)["options"]
        c.check(abs(opts["threshold"] - 0.3) < 1e-6 and opts["strictness"] == 'NONE', f"scripted run: {opts}")
        # The panel's button passes every sidebar value: the same atlas.
        cyl = bpy.data.objects["SurfCylinder"]
        for ob in bpy.context.selected_objects:
            ob.select_set(False)
        cyl.hide_set(False)  # Generate hid it under its atlas
        cyl.select_set(True)
        bpy.context.view_layer.objects.active = cyl
        panel = {name: getattr(s, name) for name in ATLAS_OPTIONS}
        panel.update(texture_width=256, texture_height=256, resolution=4)
        panel["direction"] = tuple(panel["direction"])
        bpy.ops.nurbs_atlas.generate(**panel)
        button = [ob for ob in atlases() if ob != scripted][-1]
        c.check(stored(button)["charts"] == stored(scripted)["charts"]
                and stored(button)["options"] == stored(scripted)["options"],
                "the panel's route and the scripted route give the same atlas")
        # A value of the scene's own stays when the preferences change.
        s.threshold = 0.2
        p.threshold = 0.5
        c.check(abs(s.threshold - 0.2) < 1e-6, f"the scene's own threshold stays: {s.threshold}")
        c.check(s.strictness == 'NONE', "the others still follow")
        p.grid_cells = 12
        c.check(s.grid_cells == 12, f"grid cells follow: {s.grid_cells}")
        # An operator argument wins over both.
        cyl.hide_set(False)
        cyl.select_set(True)
        bpy.context.view_layer.objects.active = cyl
        bpy.ops.nurbs_atlas.generate(threshold=0.05, texture_size=256, resolution=4)
        newest = max(atlases(), key=lambda ob: ob.name)
        c.check(abs(stored(newest)["options"]["threshold"] - 0.05) < 1e-6, "the argument wins")
        # A scene made later starts from the preferences.
        scene = bpy.data.scenes.new("Later")
        from nurbs_atlas.properties import scene_settings
        t = scene_settings(scene, p)
        c.check(abs(t.threshold - 0.5) < 1e-6 and t.grid_cells == 12 and t.strictness == 'NONE',
                f"a new scene starts from the preferences: {t.threshold}, {t.grid_cells}, {t.strictness}")
    finally:
        for name, value in saved.items():
            setattr(p, name, value)


def test_result_figures(c):
    """The panel's figures: the share within ¼ … 4 times the threshold, rising, the threshold's
    own in the middle; texel density from the texture size, the atlas's scale and the scene's
    unit; and while an atlas is being made, Generate waits and says why."""
    cylinder_scene()
    bpy.context.scene.unit_settings.scale_length = 0.5  # 1 unit = 0.5 m
    bpy.ops.nurbs_atlas.generate(threshold=0.1, texture_size=512, resolution=4)
    s = bpy.context.scene.nurbs_atlas
    area, angle = list(s.last_area_levels), list(s.last_angle_levels)
    c.check(area == sorted(area) and angle == sorted(angle), f"cumulative: {area}, {angle}")
    c.check(abs(area[2] - s.last_within_area) < 1e-6 and abs(angle[2] - s.last_within_angle) < 1e-6,
            f"the threshold's share in the middle: {area[2]} / {s.last_within_area}")
    ob = atlases()[-1]
    expected = 512 * stored(ob)["atlas_scale"] / (1000.0 * 0.5)
    c.check(abs(s.last_texel_density - expected) < 1e-6 * expected, f"texel density {s.last_texel_density} px/mm, {expected}")
    from nurbs_atlas import operators
    c.check(not operators.RUNNING, "no job left running")
    operators.RUNNING["atlas"] = ("charts", 40)
    try:
        ob.select_set(True)
        c.check(not bpy.ops.nurbs_atlas.generate.poll(), "Generate waits while an atlas is being made")
    finally:
        operators.RUNNING.clear()


c = harness.Checks()
for t in (test_menus, test_disabled_button_says_why, test_generate_on_an_atlas, test_one_precedence,
          test_result_figures):
    c.run(t)
c.finish()
