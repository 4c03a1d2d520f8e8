import bpy

from .core.options import DEFAULTS, RANGES, STRICTNESS_ITEMS


class NurbsAtlasSettings(bpy.types.PropertyGroup):
    """Per-scene atlas options (the sidebar) and the last run's figures."""

    strictness: bpy.props.EnumProperty(name="Alignment Strictness", items=STRICTNESS_ITEMS,
                                       default=DEFAULTS["strictness"])
    direction: bpy.props.FloatVectorProperty(name="Main Texture Direction", size=3, default=DEFAULTS["direction"],
                                             subtype="DIRECTION")
    threshold: bpy.props.FloatProperty(name="Deformation Threshold", default=DEFAULTS["threshold"],
                                       min=RANGES["threshold"][0], max=RANGES["threshold"][1], subtype="FACTOR")
    grid_cells: bpy.props.IntProperty(name="Grid Cells", default=DEFAULTS["grid_cells"],
                                      min=RANGES["grid_cells"][0], max=RANGES["grid_cells"][1])
    texture_size: bpy.props.IntProperty(name="Texture Size", default=DEFAULTS["texture_size"],
                                        min=RANGES["texture_size"][0], max=RANGES["texture_size"][1], subtype="PIXEL")
    margin: bpy.props.IntProperty(name="Margin", default=DEFAULTS["margin"], min=RANGES["margin"][0],
                                  max=RANGES["margin"][1], subtype="PIXEL")
    resolution: bpy.props.IntProperty(name="Resolution", default=DEFAULTS["resolution"],
                                      min=RANGES["resolution"][0], max=RANGES["resolution"][1],
                                      description="Tessellation samples per knot span")
    # Last run
    last_patches: bpy.props.IntProperty(name="Patches", default=0)
    last_skipped: bpy.props.IntProperty(name="Skipped Splines", default=0)
    last_charts: bpy.props.IntProperty(name="Charts", default=0)
    last_l2: bpy.props.FloatProperty(name="L2 Stretch", default=0.0, precision=4)
    last_linf: bpy.props.FloatProperty(name="L∞ Stretch", default=0.0, precision=2)
    last_packing: bpy.props.FloatProperty(name="Packing Efficiency", default=0.0, precision=3)
    last_seconds: bpy.props.FloatProperty(name="Time", default=0.0, precision=2, description="Seconds the last atlas took")
    last_message: bpy.props.StringProperty(name="Last Result", default="")
