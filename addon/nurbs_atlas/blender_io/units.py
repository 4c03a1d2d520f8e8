"""Lengths between Blender's scene and the models: a scene unit is `scale_length` metres,
and CAD files come in millimetres."""

import numpy as np

MM = 0.001  # metres per millimetre


def metres_per_unit(scene):
    """Metres per scene unit (the Unit Scale of the scene's units)."""
    return scene.unit_settings.scale_length


def cad_into_scene(data, scene):
    """A CAD model as read (model data in millimetres, core.cad_process) into the scene's
    units, in place: its control points and its edges' tolerances (lengths too), and its
    metres per unit. Returns the factor, scene units per millimetre, for its mesh."""
    factor = MM / metres_per_unit(scene)
    for p in data["patches"]:
        p["points"] = (np.asarray(p["points"], dtype=np.float64) * factor).tolist()
    for pair in data.get("adjacency", []):
        pair[2:] = [t * factor for t in pair[2:]]
    data["metres_per_unit"] = metres_per_unit(scene)
    return factor
