import bpy

from .core import cad_process
from .core.options import PREFERENCE_OPTIONS
from .properties import follow_preferences, option_property


def _changed(name):
    def update(self, context):
        follow_preferences(self, bpy.data.scenes, (name,))
    return update


class NurbsAtlasPreferences(bpy.types.AddonPreferences):
    """Defaults of every scene's atlas options, until a scene is given its own."""

    bl_idname = __package__

    strictness: option_property("strictness", _changed("strictness"))
    threshold: option_property("threshold", _changed("threshold"))
    grid_cells: option_property("grid_cells", _changed("grid_cells"))
    cad_time_limit: bpy.props.FloatProperty(
        name="CAD Time Limit", default=cad_process.DEFAULT_TIMEOUT, min=1.0, soft_max=3600.0, subtype='TIME_ABSOLUTE', unit='TIME_ABSOLUTE',
        description="Seconds Open CASCADE may take to read or mesh a CAD file (in a child process) before it is stopped")

    def draw(self, context):
        col = self.layout.column()
        for name in PREFERENCE_OPTIONS:
            col.prop(self, name)
        col.prop(self, "cad_time_limit")


def get(context=None):
    """The add-on preferences, or None when the add-on is not enabled through preferences."""
    context = context or bpy.context
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None


def cad_time_limit(context=None):
    """Seconds a CAD read or mesh may take (the preference, or its default)."""
    prefs = get(context)
    return float(prefs.cad_time_limit) if prefs is not None else cad_process.DEFAULT_TIMEOUT
