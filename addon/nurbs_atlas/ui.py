import bpy


class NURBS_ATLAS_PT_view3d(bpy.types.Panel):
    bl_label = "NURBS Atlas"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "NURBS Atlas"

    def draw(self, context):
        s = context.scene.nurbs_atlas
        col = self.layout.column()
        col.prop(s, "strictness")
        col.prop(s, "direction")
        col.prop(s, "threshold")
        col.prop(s, "grid_cells")
        col.prop(s, "texture_size")
        col.prop(s, "margin")
        col.prop(s, "resolution")
        col.operator("nurbs_atlas.check")
        if s.last_message:
            col.label(text=s.last_message)
