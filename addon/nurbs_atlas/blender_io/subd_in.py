"""Blender MESH objects → the polygon mesh OpenSubdiv refines: vertices in world space,
faces, and creases (Blender's crease c is OpenSubdiv's sharpness 10 c², as Blender's own
Subdivision Surface modifier converts it), read with foreach_get, never per element."""

import numpy as np

from ..core import model_store
from ..core.native import native


def subd_modifier(ob):
    """The object's first Subdivision Surface modifier, or None."""
    return next((m for m in ob.modifiers if m.type == 'SUBSURF'), None)


def mesh_arrays(ob):
    """dict of numpy arrays for native().subdivision_model(): vertices (world), face_sizes,
    face_vertices, crease_edges, crease_sharpness; sharp_corners from the modifier; and the
    mesh loop of each corner (face_loops) and the polygon of each face (face_order) in that
    order."""
    me = ob.data
    nv, nl, npoly, ne = len(me.vertices), len(me.loops), len(me.polygons), len(me.edges)
    co = np.empty(3 * nv, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    m = np.array(ob.matrix_world, dtype=np.float64)
    verts = co.reshape(-1, 3).astype(np.float64) @ m[:3, :3].T + m[:3, 3]
    sizes = np.empty(npoly, dtype=np.int32)
    me.polygons.foreach_get("loop_total", sizes)
    starts = np.empty(npoly, dtype=np.int32)
    me.polygons.foreach_get("loop_start", starts)
    loops = np.empty(nl, dtype=np.int32)
    me.loops.foreach_get("vertex_index", loops)
    # Face after face (loop_start is normally increasing already; make sure), by index
    # arithmetic: the k-th corner of face f is loops[start_f + k].
    order = np.argsort(starts, kind="stable")
    sizes, starts = sizes[order], starts[order]
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    local = np.arange(int(sizes.sum()), dtype=np.int64) - np.repeat(first, sizes)
    m3 = m[:3, :3]
    if np.linalg.det(m3) < 0:  # a mirroring transform: keep the faces counter-clockwise
        local = np.repeat(sizes.astype(np.int64), sizes) - 1 - local
    face_loops = np.repeat(starts.astype(np.int64), sizes) + local
    face_vertices = loops[face_loops]
    mod = subd_modifier(ob)
    edges = np.empty(2 * ne, dtype=np.int32)
    me.edges.foreach_get("vertices", edges)
    crease = edge_creases(me)
    use = crease > 0 if (mod is None or mod.use_creases) else np.zeros(ne, dtype=bool)
    return {"vertices": verts, "face_sizes": sizes.astype(np.int32), "face_vertices": face_vertices.astype(np.int32),
            "crease_edges": edges.reshape(-1, 2)[use].astype(np.int32),
            "crease_sharpness": np.minimum(10.0 * crease[use].astype(np.float64) ** 2, 10.0),
            "sharp_corners": mod is not None and mod.boundary_smooth == 'PRESERVE_CORNERS',
            "face_loops": face_loops, "face_order": order}


def edge_creases(me):
    """Each edge's crease (0 to 1): the "crease_edge" attribute (Blender 4.0 on) or
    MeshEdge.crease (Blender 3.x)."""
    crease = np.zeros(len(me.edges), dtype=np.float32)
    attr = me.attributes.get("crease_edge")
    if attr is not None and attr.domain == 'EDGE' and attr.data_type == 'FLOAT':
        attr.data.foreach_get("value", crease)
    elif len(me.edges) and hasattr(me.edges[0], "crease"):
        me.edges.foreach_get("crease", crease)
    return crease


def subd_part(ob, faceted=False):
    """(model data, info) of a MESH object's limit surface, or with `faceted` of its own
    faces as bilinear patches (ValueError naming the object)."""
    if len(ob.data.polygons) == 0:
        raise ValueError(f"{ob.name!r}: expected a mesh with faces, found none "
                         f"({len(ob.data.vertices)} vertices, {len(ob.data.edges)} edges)")
    arrays = mesh_arrays(ob)
    try:
        if faceted:
            model, info = native().faceted_model(arrays["vertices"], arrays["face_sizes"], arrays["face_vertices"])
        else:
            model, info = native().subdivision_model(
                arrays["vertices"], arrays["face_sizes"], arrays["face_vertices"], arrays["crease_edges"],
                arrays["crease_sharpness"], sharp_corners=arrays["sharp_corners"])
    except ValueError as exc:
        raise ValueError(f"{ob.name!r}: {exc}") from exc
    return model_store.model_to_data(model), info


def corner_patches(arrays, patches):
    """Per corner of `arrays` (mesh_arrays' order): the patch of the subdivision or faceted
    layout (`patches`: the global index of each layout patch) whose corner (0,0) — or, on a
    quad, whose k-th corner — lies there, and that corner's (u,v)."""
    sizes = arrays["face_sizes"].astype(np.int64)
    count = np.where(sizes == 4, 1, sizes)
    first = np.cumsum(count) - count
    k = np.arange(int(sizes.sum()), dtype=np.int64) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    quad = np.repeat(sizes == 4, sizes)
    local = np.repeat(first, sizes) + np.where(quad, 0, k)
    corners = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    uv = np.where(quad[:, None], corners[np.minimum(k, 3)], 0.0)
    return np.asarray(patches, dtype=np.int64)[local], uv
