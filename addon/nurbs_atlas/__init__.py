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


def register():
    import bpy

    from . import properties

    from . import operators

    for cls in _classes():
        bpy.utils.register_class(cls)
    bpy.types.Scene.nurbs_atlas = bpy.props.PointerProperty(type=properties.NurbsAtlasSettings)
    bpy.types.TOPBAR_MT_file_import.append(operators.menu_import)


def unregister():
    import bpy

    from . import operators

    bpy.types.TOPBAR_MT_file_import.remove(operators.menu_import)
    if hasattr(bpy.types.Scene, "nurbs_atlas"):
        del bpy.types.Scene.nurbs_atlas
    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
