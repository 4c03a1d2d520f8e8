import bpy

from .blender_io.extract import extract_surfaces
from .core.native import NativeUnavailable


class NURBS_ATLAS_OT_check(bpy.types.Operator):
    """Read the selected NURBS surfaces into a model and report every problem found"""

    bl_idname = "nurbs_atlas.check"
    bl_label = "Check NURBS"
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        return any(ob.type == 'SURFACE' for ob in context.selected_objects)

    def execute(self, context):
        settings = context.scene.nurbs_atlas
        try:
            ex = extract_surfaces(context.selected_objects)
        except NativeUnavailable as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        for s in ex.skipped:
            self.report({'WARNING'}, s.message())
        problems = ex.model.validate()
        for p in problems:
            o, i = ex.sources[p["patch"]] if p["patch"] >= 0 else ("?", -1)
            self.report({'WARNING'}, f"{o!r} spline {i}: {p['field']}: expected {p['expected']}, found {p['found']}")
        settings.last_patches = ex.model.patch_count
        settings.last_skipped = len(ex.skipped)
        settings.last_message = (f"{ex.model.patch_count} patches, {len(ex.skipped)} splines skipped, "
                                 f"{len(problems)} problems")
        self.report({'INFO'}, settings.last_message)
        return {'FINISHED'}
