"""The atlas options, their defaults and ranges — one table used by the add-on
preferences, the scene settings and the operators, so they cannot drift apart."""

STRICTNESS_ITEMS = (
    ("NONE", "None", "Patches rotate freely; the main texture direction is ignored"),
    ("WEAK", "Weak", "Rotation limited around the main texture direction, weighted by how well each patch can follow it"),
    ("STRONG", "Strong", "The main texture direction is kept strictly"),
)

DEFAULTS = {
    "strictness": "WEAK",
    "direction": (0.0, 0.0, 1.0),
    "threshold": 0.10,  # deformation threshold: the tolerance every chart keeps (0.1: 10 %)
    "grid_cells": 16,  # flattening grid cells per direction
    "texture_width": 2048,  # px
    "texture_height": 2048,  # px
    "margin": 4,  # px between charts
    "tiles": 1,  # UDIM tiles the charts spread over (1: the 0-1 square)
    "resolution": 8,  # tessellation samples per knot span
    "deflection": 1e-3,  # Open CASCADE's mesh deflection for CAD models, fraction of the model size
    "subd_level": -1,  # subdivision level of a mesh's atlas; -1: its Subdivision Surface modifier's (2 without)
}

RANGES = {
    "threshold": (0.001, 10.0),
    "grid_cells": (2, 128),
    "texture_width": (64, 16384),
    "texture_height": (64, 16384),
    "texture_size": (64, 16384),  # Generate's shorthand for both sides (a square)
    "margin": (0, 64),
    "tiles": (1, 100),
    "resolution": (1, 64),
    "deflection": (1e-5, 0.1),
    "subd_level": (-1, 6),
}

# Name, description and kind of every option, for the one property factory (option_property).
SPECS = {
    "strictness": ("Alignment Strictness", "How strictly patches keep the main texture direction", "enum"),
    "direction": ("Main Texture Direction", "The direction the texture's v axis follows on the model", "direction"),
    "threshold": ("Deformation Threshold",
                  "The deformation every chart keeps on 95 % of its surface (0.1: area and angles within 10 %); "
                  "larger gives fewer, larger charts", "factor"),
    "grid_cells": ("Grid Cells", "Cells per direction of the grid each patch is flattened on", "int"),
    "texture_width": ("Texture Width", "Width of the atlas image (of each tile); the charts fill any aspect at "
                      "square texels", "pixel"),
    "texture_height": ("Texture Height", "Height of the atlas image (of each tile); the charts fill any aspect at "
                       "square texels", "pixel"),
    "margin": ("Margin", "Space between charts in the atlas", "pixel"),
    "tiles": ("UDIM Tiles", "Tiles the charts spread over at one texel density, each chart inside one: 1 is the "
              "0-1 square; N makes a tiled image of N tiles (1001, 1002, ... in rows of ten) to paint across", "int"),
    "resolution": ("Resolution", "Tessellation samples per knot span (NURBS splines)", "int"),
    "deflection": ("CAD Deflection", "Mesh deflection of imported CAD models, fraction of the model size", "float"),
    "subd_level": ("Subdivision Level", "Level of a mesh's atlas (its limit surface at 2^L x 2^L per face); "
                   "-1: the Subdivision Surface modifier's viewport level, 2 without one", "int"),
}

# The options whose defaults the add-on preferences hold (the two knobs users turn, and the
# grid); the others default to DEFAULTS.
PREFERENCE_OPTIONS = ("strictness", "threshold", "grid_cells")


def stored_texture_size(options):
    """(width, height) in pixels of a stored atlas's image, from its stored options: its
    texture_width and texture_height, or one texture_size (a square) where it holds that."""
    square = options.get("texture_size", DEFAULTS["texture_width"])
    return (int(options.get("texture_width", square)), int(options.get("texture_height", square)))


def option_value(name, argument=None, scene=None, scene_own=False, preference=None):
    """The value atlas option `name` takes, by one rule for every route: the operator's
    argument when one is given (a script, the redo panel); else the scene's value where the
    scene has one of its own (changed in the sidebar or by a script); else, for the options
    the preferences hold, the add-on preference; else the scene's value (its default).
    None stands for "not given" (no option takes None as a value)."""
    if argument is not None:
        return argument
    if scene_own and scene is not None:
        return scene
    if name in PREFERENCE_OPTIONS and preference is not None:
        return preference
    return scene if scene is not None else DEFAULTS[name]
