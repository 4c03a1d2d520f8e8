"""One atlas model from several sources, and its tessellation per source.

A *group* is the patches one source contributed, in model order:

- ``{"kind": "surface", "patches": [...]}``: Blender NURBS splines, tessellated with a
  number of samples per knot span;
- ``{"kind": "cad", "object": name, "patches": [...], "brep": text}``: an imported CAD
  model, meshed again by Open CASCADE from its kept shape at a relative deflection
  (watertight across the faces' shared edges);
- ``{"kind": "subd", "object": name, "patches": [...], "level": L}``: a Blender mesh's
  subdivision limit surface, one patch per ptex face, tessellated 2^L × 2^L per patch
  (the mesh at subdivision level L; L is the mesh's own unless the caller gives one); with
  ``"faceted": True`` the mesh's own faces, a bilinear patch each (level 0: the faces as
  they are).

Every vertex of either keeps its patch and (u,v), so the UVs are each patch's texture
NURBS there, whatever the tessellation. No bpy here: plain data and the native module.
"""

import numpy as np

from . import cad_process, model_store
from .native import native


def merge(surface_data, parts):
    """(model data, groups): the surface patches first, then each part's patches.

    `surface_data` is model_store.model_to_data() of the splines; `parts` a list of dicts
    {"kind": "cad" | "subd", "object": name, "data": model data in world space, and
    "brep" (cad) or "level" (subd)}. A part's topology is kept (indices moved by its
    offset); when any part has topology, the splines, which have none, are marked as
    having free edges so that they are still sewn by distance."""
    data = {k: v for k, v in surface_data.items() if k != "adjacency"}
    patches = list(surface_data["patches"])
    groups = []
    if patches:
        groups.append({"kind": "surface", "patches": list(range(len(patches)))})
    adjacency = []
    topology = False
    for part in parts:
        offset = len(patches)
        patches.extend(part["data"]["patches"])
        group = {"kind": part["kind"], "object": part["object"], "patches": list(range(offset, len(patches)))}
        for key in ("brep", "level", "corners", "faceted"):
            if part.get(key) is not None:
                group[key] = part[key]
        groups.append(group)
        if "adjacency" in part["data"]:
            topology = True
            # (a, b, edge tolerance): the tolerance is in the part's units, as its points.
            adjacency.extend([pair[0] + offset, pair[1] + offset, *pair[2:]] for pair in part["data"]["adjacency"])
    if topology:
        for p in patches[:len(surface_data["patches"])]:
            p["free_edges"] = True
        data["adjacency"] = adjacency
    data["patches"] = patches
    return data, groups


def _sub_data(model_data, indices):
    return {"metres_per_unit": model_data.get("metres_per_unit", 1.0),
            "patches": [model_data["patches"][i] for i in indices]}


def _sub_model(model_data, indices):
    return model_store.model_from_data(_sub_data(model_data, indices))


def tessellate(model_data, groups, resolution, deflection, subd_level=None, cad_timeout=cad_process.DEFAULT_TIMEOUT):
    """The whole model's tessellation as one dict of arrays (positions, parameters,
    triangles, triangle_patch, vertex_patch; patch indices of the whole model).
    `subd_level`, when given, overrides every subdivision group's own level; CAD groups are
    meshed in a child process stopped after `cad_timeout` seconds."""
    nat = native()
    parts = []
    for g in groups:
        indices = np.asarray(g["patches"], dtype=np.int64)
        if len(indices) == 0:
            continue
        if g["kind"] == "cad" and g.get("brep"):
            # Open CASCADE meshes it in a child process, as the import read it.
            t = cad_process.mesh_brep(g["brep"].encode("ascii"), _sub_data(model_data, g["patches"]), deflection,
                                      name=g.get("object", "CAD object"), timeout=cad_timeout)
            parts.append((t, indices))
            continue
        sub = _sub_model(model_data, g["patches"])
        if g["kind"] == "subd":
            # 2^L per quad's patch; the corner patches of other polygons take half, as
            # Blender's first level splits an n-gon into quads (no T-junctions).
            level = int(g.get("level", 2) if subd_level is None else subd_level)
            segments = np.full(len(indices), 2 ** level, dtype=np.int32)
            segments[np.asarray(g.get("corners", []), dtype=np.int64)] = max(1, 2 ** (level - 1))
            t = nat.tessellate_uniform(sub, segments)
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
