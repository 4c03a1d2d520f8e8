import bpy

from .properties import option_property


# The options whose defaults the preferences hold (the rest come from the sidebar).
PREFERENCE_OPTIONS = ("strictness", "threshold", "grid_cells")


class NurbsAtlasPreferences(bpy.types.AddonPreferences):
    """Defaults the atlas uses for new scenes and for scripted runs that give no option."""

    bl_idname = __package__

    strictness: option_property("strictness")
    threshold: option_property("threshold")
    grid_cells: option_property("grid_cells")

    def draw(self, context):
        col = self.layout.column()
        for name in PREFERENCE_OPTIONS:
            col.prop(self, name)


def get(context=None):
    """The add-on preferences, or None when the add-on is not enabled through preferences."""
    context = context or bpy.context
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None
