import bpy

from .properties import ATLAS_OPTIONS, TESSELLATION_OPTIONS


def draw_settings(layout, context):
    s = context.scene.nurbs_atlas
    col = layout.column()
    for name in ATLAS_OPTIONS:
        col.prop(s, name)
    row = col.row(align=True)
    op = row.operator("nurbs_atlas.generate")
    for name in ATLAS_OPTIONS:
        setattr(op, name, getattr(s, name))
    row.operator("nurbs_atlas.check", text="", icon='CHECKMARK')
    op = col.operator("nurbs_atlas.retessellate")
    for name in TESSELLATION_OPTIONS:
        setattr(op, name, getattr(s, name))
    col.operator("nurbs_atlas.export_pattern", icon='EXPORT')
    if s.last_charts:
        box = col.box()
        box.label(text=f"Patches {s.last_patches}, charts {s.last_charts}")
        box.label(text=f"L2 stretch {s.last_l2:.4f}, L∞ {s.last_linf:.2f}")
        box.label(text=f"Within {s.last_threshold:.0%}: area {s.last_within_area:.1%}, "
                       f"angles {s.last_within_angle:.1%}")
        box.label(text=f"Packing {s.last_packing:.2f}, {s.last_seconds:.2f} s")
    elif s.last_message:
        col.label(text=s.last_message)


class NURBS_ATLAS_PT_view3d(bpy.types.Panel):
    bl_label = "NURBS Atlas"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "NURBS Atlas"

    def draw(self, context):
        draw_settings(self.layout, context)


class NURBS_ATLAS_PT_uv(bpy.types.Panel):
    bl_label = "NURBS Atlas"
    bl_space_type = 'IMAGE_EDITOR'
    bl_region_type = 'UI'
    bl_category = "NURBS Atlas"

    def draw(self, context):
        draw_settings(self.layout, context)
