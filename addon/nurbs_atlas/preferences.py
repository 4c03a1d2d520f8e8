import bpy

from .core.options import DEFAULTS, RANGES, STRICTNESS_ITEMS


class NurbsAtlasPreferences(bpy.types.AddonPreferences):
    """Defaults the atlas uses for new scenes and for scripted runs that give no option."""

    bl_idname = __package__

    strictness: bpy.props.EnumProperty(
        name="Alignment Strictness", items=STRICTNESS_ITEMS, default=DEFAULTS["strictness"],
        description="How strictly patches keep the main texture direction")
    threshold: bpy.props.FloatProperty(
        name="Deformation Threshold", default=DEFAULTS["threshold"], min=RANGES["threshold"][0],
        max=RANGES["threshold"][1], subtype="FACTOR",
        description="Springs longer than this fraction of the adjacent patches' average size are cut")
    grid_cells: bpy.props.IntProperty(
        name="Grid Cells", default=DEFAULTS["grid_cells"], min=RANGES["grid_cells"][0], max=RANGES["grid_cells"][1],
        description="Cells per direction of the grid each patch is flattened on")

    def draw(self, context):
        col = self.layout.column()
        col.prop(self, "strictness")
        col.prop(self, "threshold")
        col.prop(self, "grid_cells")


def get(context=None):
    """The add-on preferences, or None when the add-on is not enabled through preferences."""
    context = context or bpy.context
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None
