# NURBS Atlas — texture atlases directly from trimmed NURBS models, keeping the NURBS.
# Blender 3.4 add-on: this folder is the add-on package; the native extension
# (_native*.so) is built into it by CMake.

bl_info = {
    "name": "NURBS Atlas",
    "author": "NURBS Atlas developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > NURBS Atlas",
    "description": "Texture atlases directly from trimmed NURBS models (Guthe & Klein 2003), keeping the NURBS",
    "category": "UV",
}

# The bpy modules are imported in register(), so that `core/` and the native
# extension stay importable from plain Python (tests, pipelines) without bpy.


def _classes():
    from . import operators, preferences, properties, ui

    return (
        preferences.NurbsAtlasPreferences,
        properties.NurbsAtlasSettings,
        operators.NURBS_ATLAS_OT_check,
        operators.NURBS_ATLAS_OT_generate,
        operators.NURBS_ATLAS_OT_retessellate,
        operators.NURBS_ATLAS_OT_export_pattern,
        operators.IMPORT_SCENE_OT_nurbs_atlas_cad,
        ui.NURBS_ATLAS_PT_view3d,
        ui.NURBS_ATLAS_PT_uv,
    )


def _follow_preferences_everywhere(*_args):
    """Every scene that never followed the preferences does now (after register, after a file loads)."""
    import bpy

    from . import preferences, properties

    prefs = preferences.get()
    for scene in bpy.data.scenes:
        properties.scene_settings(scene, prefs)


def _follow_in_new_scene(scene, *_args):
    from . import preferences, properties

    if not scene.nurbs_atlas.get("follows_preferences", False):
        properties.scene_settings(scene, preferences.get())


def register():
    import bpy

    from . import operators, properties, ui

    for cls in _classes():
        bpy.utils.register_class(cls)
    bpy.types.Scene.nurbs_atlas = bpy.props.PointerProperty(type=properties.NurbsAtlasSettings)
    bpy.types.TOPBAR_MT_file_import.append(operators.menu_import)
    for menu, draw in ui.MENUS:
        if hasattr(bpy.types, menu):
            getattr(bpy.types, menu).append(draw)
    # Kept across file loads (marked here: this module does not import bpy at its top).
    bpy.app.handlers.load_post.append(bpy.app.handlers.persistent(_follow_preferences_everywhere))
    bpy.app.handlers.depsgraph_update_post.append(bpy.app.handlers.persistent(_follow_in_new_scene))
    # bpy.data is not open to writing while add-ons register: the scenes follow right after.
    bpy.app.timers.register(_follow_preferences_everywhere, first_interval=0.0)


def unregister():
    import bpy

    from . import operators, ui

    for handlers, fn in ((bpy.app.handlers.load_post, _follow_preferences_everywhere),
                         (bpy.app.handlers.depsgraph_update_post, _follow_in_new_scene)):
        if fn in handlers:
            handlers.remove(fn)
    if bpy.app.timers.is_registered(_follow_preferences_everywhere):
        bpy.app.timers.unregister(_follow_preferences_everywhere)
    for menu, draw in ui.MENUS:
        if hasattr(bpy.types, menu):
            getattr(bpy.types, menu).remove(draw)
    bpy.types.TOPBAR_MT_file_import.remove(operators.menu_import)
    if hasattr(bpy.types.Scene, "nurbs_atlas"):
        del bpy.types.Scene.nurbs_atlas
    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
