"""One atlas model from several sources, and its tessellation per source.

A *group* is the patches one source contributed, in model order:

- ``{"kind": "surface", "patches": [...]}``: Blender NURBS splines, tessellated with a
  number of samples per knot span;
- ``{"kind": "cad", "object": name, "patches": [...], "brep": text}``: an imported CAD
  model, meshed again by Open CASCADE from its kept shape at a relative deflection
  (watertight across the faces' shared edges).

Every vertex of either keeps its patch and (u,v), so the UVs are each patch's texture
NURBS there, whatever the tessellation. No bpy here: plain data and the native module.
"""

import numpy as np

from . import model_store
from .native import native


def merge(surface_data, cad_parts):
    """(model data, groups): the surface patches first, then each CAD part's patches.

    `surface_data` is model_store.model_to_data() of the splines; `cad_parts` a list of
    (object name, model data in world space, brep text or None). A CAD part's topology
    is kept (indices moved by its offset); when any part has topology, the splines, which
    have none, are marked as having free edges so that they are still sewn by distance."""
    data = {k: v for k, v in surface_data.items() if k != "adjacency"}
    patches = list(surface_data["patches"])
    groups = []
    if patches:
        groups.append({"kind": "surface", "patches": list(range(len(patches)))})
    adjacency = []
    topology = False
    for name, part, brep in cad_parts:
        offset = len(patches)
        patches.extend(part["patches"])
        group = {"kind": "cad", "object": name, "patches": list(range(offset, len(patches)))}
        if brep:
            group["brep"] = brep
        groups.append(group)
        if "adjacency" in part:
            topology = True
            # (a, b, edge tolerance): the tolerance is in the part's units, as its points.
            adjacency.extend([pair[0] + offset, pair[1] + offset, *pair[2:]] for pair in part["adjacency"])
    if topology:
        for p in patches[:len(surface_data["patches"])]:
            p["free_edges"] = True
        data["adjacency"] = adjacency
    data["patches"] = patches
    return data, groups


def _sub_model(model_data, indices):
    return model_store.model_from_data({"metres_per_unit": model_data.get("metres_per_unit", 1.0),
                                        "patches": [model_data["patches"][i] for i in indices]})


def tessellate(model_data, groups, resolution, deflection):
    """The whole model's tessellation as one dict of arrays (positions, parameters,
    triangles, triangle_patch, vertex_patch; patch indices of the whole model)."""
    nat = native()
    parts = []
    for g in groups:
        indices = np.asarray(g["patches"], dtype=np.int64)
        if len(indices) == 0:
            continue
        sub = _sub_model(model_data, g["patches"])
        if g["kind"] == "cad" and g.get("brep"):
            t = nat.tessellate_brep(g["brep"].encode("ascii"), sub, deflection)
        else:
            t = nat.tessellate(sub, resolution)
        parts.append((t, indices))
    out = {k: [] for k in ("positions", "parameters", "triangles", "triangle_patch", "vertex_patch")}
    base = 0
    for t, indices in parts:
        out["positions"].append(np.asarray(t["positions"], dtype=np.float64).reshape(-1, 3))
        out["parameters"].append(np.asarray(t["parameters"], dtype=np.float64).reshape(-1, 2))
        out["triangles"].append(np.asarray(t["triangles"], dtype=np.int64).reshape(-1, 3) + base)
        out["triangle_patch"].append(indices[np.asarray(t["triangle_patch"], dtype=np.int64)])
        out["vertex_patch"].append(indices[np.asarray(t["vertex_patch"], dtype=np.int64)])
        base += len(out["positions"][-1])
    empty = {"positions": (0, 3), "parameters": (0, 2), "triangles": (0, 3), "triangle_patch": (0,),
             "vertex_patch": (0,)}
    return {k: (np.concatenate(v) if v else np.zeros(empty[k])) for k, v in out.items()}
