import bpy

from .operators import RUNNING
from .properties import ATLAS_OPTIONS, TESSELLATION_OPTIONS


# The options in the sidebar's groups, with labels that fit it at its default width (the
# options' own names are in their tooltips).
SIDEBAR_GROUPS = (
    ("Charts", (("strictness", "Strictness"), ("direction", "Direction"), ("threshold", "Threshold"),
                ("grid_cells", "Grid Cells"))),
    ("Texture", (("texture_width", "Width"), ("texture_height", "Height"), ("margin", "Margin"),
                 ("tiles", "UDIM Tiles"))),
    ("Mesh", (("resolution", "Resolution"), ("deflection", "Deflection"), ("subd_level", "Subdivision"))),
)
assert sorted(n for _, opts in SIDEBAR_GROUPS for n, _ in opts) == sorted(ATLAS_OPTIONS)


def draw_settings(layout, context):
    s = context.scene.nurbs_atlas
    layout.use_property_split = True
    layout.use_property_decorate = False
    for heading, options in SIDEBAR_GROUPS:
        if heading != "Charts":
            layout.separator()
            layout.label(text=heading)
        col = layout.column()
        for name, label in options:
            if name == "direction":
                # The direction ball draws over a label beside it: the label goes above. The
                # direction means nothing when strictness is None.
                sub = col.column(align=True)
                sub.active = s.strictness != 'NONE'
                sub.label(text=label)
                sub.prop(s, name, text="")
            else:
                col.prop(s, name, text=label)
    layout.use_property_split = False
    col = layout.column()
    if "atlas" in RUNNING:
        stage, pct = RUNNING["atlas"]
        col.label(text=f"{stage.capitalize()} … {pct} %", icon='TIME')  # Esc cancels: the status bar says so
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
        draw_result(col.box(), s)
    elif s.last_message:
        col.label(text=s.last_message)


def _percent(x):
    return f"{100 * x:.3g} %"


def draw_result(box, s):
    """The last atlas as a painter reads it: charts, the share of the surface within the
    threshold and around it (Fig. 7's histogram, cumulative, the threshold marked), texel
    density and packing; the stretch figures under a disclosure."""
    box.label(text=f"{s.last_patches} patches → {s.last_charts} charts")
    head = box.split(factor=0.38)
    head.label(text="Within")
    cols = head.row(align=True)
    cols.label(text="Area")
    cols.label(text="Angles")
    for i, k in enumerate((0.25, 0.5, 1.0, 2.0, 4.0)):
        row = box.split(factor=0.38)
        row.label(text=_percent(k * s.last_threshold) + (" ◂" if k == 1.0 else ""))
        bars = row.row(align=True)
        bars.enabled = False  # figures, not settings
        bars.prop(s, "last_area_levels", index=i, text="", slider=True)
        bars.prop(s, "last_angle_levels", index=i, text="", slider=True)
    box.label(text=f"Texel density {s.last_texel_density:.3g} px/mm")
    box.label(text=f"Packing {s.last_packing:.2f}, {s.last_seconds:.2f} s")
    row = box.row()
    row.prop(s, "show_stretch", icon='TRIA_DOWN' if s.show_stretch else 'TRIA_RIGHT', emboss=False)
    if s.show_stretch:
        box.label(text=f"L2 {s.last_l2:.4f}, L∞ {s.last_linf:.2f}")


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


def _menu_generate(self, context):
    self.layout.separator()
    self.layout.operator("nurbs_atlas.generate", text="NURBS Atlas", icon='UV')


def _menu_object(self, context):
    self.layout.separator()
    self.layout.operator("nurbs_atlas.generate", text="Generate NURBS Atlas", icon='UV')


# (menu class, draw function) appended at register: the UV menu (U) in the 3D View's Edit
# Mode, the UV Editor's UV menu and the Object menu; F3's menu search finds them there.
MENUS = (
    ("VIEW3D_MT_uv_map", _menu_generate),
    ("IMAGE_MT_uvs_unwrap", _menu_generate),
    ("VIEW3D_MT_object", _menu_object),
)
