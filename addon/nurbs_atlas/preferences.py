import bpy

from .properties import option_property


class NurbsAtlasPreferences(bpy.types.AddonPreferences):
    """Defaults the atlas uses for new scenes and for scripted runs that give no option."""

    bl_idname = __package__

    strictness: option_property("strictness")
    threshold: option_property("threshold")
    grid_cells: option_property("grid_cells")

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
