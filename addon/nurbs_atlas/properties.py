import bpy

from .core.options import DEFAULTS, PREFERENCE_OPTIONS, RANGES, SPECS, STRICTNESS_ITEMS, option_value


def option_property(name, update=None):
    """The bpy property of one atlas option, from core.options' one table: the scene
    settings, the preferences and the operators all declare their options with it."""
    label, description, kind = SPECS[name]
    common = dict(name=label, description=description, default=DEFAULTS[name])
    if update is not None:
        common["update"] = update
    if kind == "enum":
        return bpy.props.EnumProperty(items=STRICTNESS_ITEMS, **common)
    if kind == "direction":
        return bpy.props.FloatVectorProperty(size=3, subtype="DIRECTION", **common)
    lo, hi = RANGES[name]
    if kind == "factor":
        return bpy.props.FloatProperty(min=lo, max=hi, subtype="FACTOR", **common)
    if kind == "float":
        return bpy.props.FloatProperty(min=lo, max=hi, precision=5, **common)
    return bpy.props.IntProperty(min=lo, max=hi, subtype="PIXEL" if kind == "pixel" else "NONE", **common)


# The options of a tessellation, and of a whole atlas, in the sidebar's order.
TESSELLATION_OPTIONS = ("resolution", "deflection", "subd_level")
ATLAS_OPTIONS = ("strictness", "direction", "threshold", "grid_cells", "texture_width", "texture_height", "margin",
                 "tiles") + TESSELLATION_OPTIONS


class TessellationOptions:
    """Mix-in declaring the tessellation options (Blender registers a base class's
    annotations too): the scene settings, Generate Atlas and Retessellate share it."""

    resolution: option_property("resolution")
    deflection: option_property("deflection")
    subd_level: option_property("subd_level")


class AtlasOptions(TessellationOptions):
    """Mix-in declaring every atlas option (ATLAS_OPTIONS)."""

    strictness: option_property("strictness")
    direction: option_property("direction")
    threshold: option_property("threshold")
    grid_cells: option_property("grid_cells")
    texture_width: option_property("texture_width")
    texture_height: option_property("texture_height")
    margin: option_property("margin")
    tiles: option_property("tiles")


# A scene shows, in each option the preferences hold (PREFERENCE_OPTIONS), the preference
# until its own value is changed in the sidebar (or by a script): the sidebar shows the value
# Generate takes (core.options.option_value, the one rule).

_following = [False]  # True while follow_preferences writes: not the user's own change


def _scene_option_changed(name):
    def update(self, context):
        if not _following[0]:
            self["own_" + name] = True
    return update


def scene_option(s, prefs, name, argument=None):
    """The value option `name` takes with scene settings `s`, add-on preferences `prefs`
    (or None) and, when given, an operator's `argument` (core.options.option_value)."""
    return option_value(name, argument=argument, scene=getattr(s, name), scene_own=s.get("own_" + name, False),
                        preference=getattr(prefs, name) if prefs is not None and name in PREFERENCE_OPTIONS else None)


def follow_preferences(prefs, scenes, names=PREFERENCE_OPTIONS):
    """Shows in every scene's settings the value its `names` take now: the preference where
    the scene has no value of its own."""
    if prefs is None:
        return
    _following[0] = True
    try:
        for scene in scenes:
            s = getattr(scene, "nurbs_atlas", None)
            if s is None:
                continue
            for name in names:
                value = scene_option(s, prefs, name)
                if getattr(s, name) != value:
                    setattr(s, name, value)
    finally:
        _following[0] = False


def scene_settings(scene, prefs):
    """The scene's atlas settings, following the preferences first if it never has (a new
    scene, a file made elsewhere)."""
    s = scene.nurbs_atlas
    if not s.get("follows_preferences", False):
        follow_preferences(prefs, (scene,))
        if prefs is not None:
            s["follows_preferences"] = True  # an ID property: no update callback runs
    return s


class NurbsAtlasSettings(AtlasOptions, bpy.types.PropertyGroup):
    """Per-scene atlas options (the sidebar) and the last run's figures."""

    strictness: option_property("strictness", _scene_option_changed("strictness"))
    threshold: option_property("threshold", _scene_option_changed("threshold"))
    grid_cells: option_property("grid_cells", _scene_option_changed("grid_cells"))

    # Last run
    last_patches: bpy.props.IntProperty(name="Patches", default=0)
    last_skipped: bpy.props.IntProperty(name="Skipped Splines", default=0)
    last_charts: bpy.props.IntProperty(name="Charts", default=0)
    last_l2: bpy.props.FloatProperty(name="L2 Stretch", default=0.0, precision=4)
    last_linf: bpy.props.FloatProperty(name="L∞ Stretch", default=0.0, precision=2)
    last_packing: bpy.props.FloatProperty(name="Packing Efficiency", default=0.0, precision=3)
    last_threshold: bpy.props.FloatProperty(name="Threshold", default=0.0, precision=3,
                                            description="The deformation threshold the last atlas was made at")
    last_within_area: bpy.props.FloatProperty(
        name="Area Within Tolerance", default=0.0, precision=3,
        description="Share of the surface whose area distortion stays within the threshold")
    last_within_angle: bpy.props.FloatProperty(
        name="Angles Within Tolerance", default=0.0, precision=3,
        description="Share of the surface whose angle distortion stays within the threshold")
    last_area_levels: bpy.props.FloatVectorProperty(
        name="Area Within", size=5, min=0.0, max=1.0,
        description="Share of the surface whose area distortion stays within ¼, ½, 1, 2 and 4 times the threshold")
    last_angle_levels: bpy.props.FloatVectorProperty(
        name="Angles Within", size=5, min=0.0, max=1.0,
        description="Share of the surface whose angle distortion stays within ¼, ½, 1, 2 and 4 times the threshold")
    last_texel_density: bpy.props.FloatProperty(
        name="Texel Density", default=0.0, precision=2,
        description="Texture pixels per millimetre of the surface (at the scene's unit scale)")
    show_stretch: bpy.props.BoolProperty(name="Stretch", default=False,
                                         description="Show the L2 and L∞ stretch of the last atlas")
    last_seconds: bpy.props.FloatProperty(name="Time", default=0.0, precision=2, description="Seconds the last atlas took")
    last_message: bpy.props.StringProperty(name="Last Result", default="")
