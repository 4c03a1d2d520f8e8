"""Atlas meshes in Blender: triangles from native arrays into a Mesh datablock with
the "NURBS Atlas" UV layer, the "nurbs_patch" and "nurbs_chart" face attributes and the
"nurbs_uv" face-corner attribute, all through foreach_set (no Python loop over elements)."""

import numpy as np

UV_LAYER = "NURBS Atlas"
PATCH_ATTRIBUTE = "nurbs_patch"
PARAM_ATTRIBUTE = "nurbs_uv"
CHART_ATTRIBUTE = "nurbs_chart"  # the chart, as the sewing pattern names its pieces ("chart K")


def wound_triangles(triangles, triangle_patch, orientation):
    """Triangles (counter-clockwise in (u,v)) of the patches with orientation -1 wound the
    other way. With each texture's orientation, every UV triangle comes out counter-clockwise;
    a texture is mirrored exactly where its patch's front is -(S_u x S_v), so the faces also
    point where the source's do."""
    tris = np.array(triangles, dtype=np.int64, copy=True)
    flip = orientation[triangle_patch] < 0
    tris[flip, 1], tris[flip, 2] = triangles[flip, 2], triangles[flip, 1]
    return tris


def weld(positions, triangles, tolerance):
    """Merges vertices closer than `tolerance` (patches sharing an edge share its
    vertices, so the mesh is connected and shades smoothly); triangles that collapse
    (at a pole) are dropped. Returns (positions, triangles, kept triangle mask)."""
    if len(positions) == 0:
        return positions, triangles, np.ones(len(triangles), dtype=bool)
    key = np.round(positions / max(tolerance, 1e-300)).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    new_tris = inverse[triangles]
    keep = (new_tris[:, 0] != new_tris[:, 1]) & (new_tris[:, 1] != new_tris[:, 2]) & (new_tris[:, 0] != new_tris[:, 2])
    return positions[first], new_tris[keep], keep


# Corners of one vertex in one chart whose UVs lie this close (in the unit square: 0.06
# texels at 2048 px) are the two sides of a sewn seam, apart only by the CAD mesh's own
# parameter tolerance (its vertices carry each face's pcurve parameters); cut seams open
# wider than this but at their very ends. Blender joins UV islands only on equal UVs.
SEWN_UV_TOLERANCE = 3e-5


def _signed_areas(uv, face_sizes):
    """The signed UV area of each face whose corners come in order, `face_sizes` per face."""
    sizes = np.asarray(face_sizes, dtype=np.int64)
    starts = np.cumsum(sizes) - sizes
    following = np.arange(len(uv)) + 1
    following[starts + sizes - 1] = starts
    cross = uv[:, 0] * uv[following, 1] - uv[following, 0] * uv[:, 1]
    return 0.5 * np.add.reduceat(cross, starts) if len(starts) else np.zeros(0)


def join_sewn_corners(corner_vertex, corner_chart, corner_uv, face_sizes, tolerance=SEWN_UV_TOLERANCE):
    """The corner UVs with the corners of each vertex in each chart that lie within
    `tolerance` of one another given one UV (the first corner's), so that a chart is one
    UV island in Blender (Select Linked, Pack Islands); corners apart by more (the sides
    of a cut) keep their own. Up to four groups of corners per vertex and chart. The
    corners come face by face (`face_sizes` each); a face that the move would turn over
    or collapse (a sliver a few 1e-5 across) keeps its own UVs."""
    original = np.asarray(corner_uv, dtype=np.float64)
    uv = np.array(original, copy=True)
    n = len(uv)
    if n == 0:
        return uv
    order = np.lexsort((np.arange(n), corner_chart, corner_vertex))
    v, c, u = np.asarray(corner_vertex)[order], np.asarray(corner_chart)[order], uv[order]
    first = np.r_[True, (v[1:] != v[:-1]) | (c[1:] != c[:-1])]
    group = np.cumsum(first) - 1
    pending = np.ones(n, dtype=bool)
    reference = np.empty(group[-1] + 1, dtype=np.int64)
    for _ in range(4):
        idx = np.flatnonzero(pending)
        if idx.size == 0:
            break
        g = group[idx]
        lead = idx[np.r_[True, g[1:] != g[:-1]]]  # each group's first corner still pending
        reference[group[lead]] = lead
        ref = reference[g]
        close = np.linalg.norm(u[idx] - u[ref], axis=1) <= tolerance
        u[idx[close]] = u[ref[close]]
        pending[idx[close]] = False
    uv[order] = u
    before, after = _signed_areas(original, face_sizes), _signed_areas(uv, face_sizes)
    turned = np.repeat((before != 0) & (np.sign(after) != np.sign(before)), np.asarray(face_sizes, dtype=np.int64))
    uv[turned] = original[turned]
    return uv


def build_mesh(bpy, name, positions, parameters, uvs, triangles, triangle_patch, uv_layer=True, patch_chart=None):
    """A new Mesh: `positions` (n,3), per-vertex `parameters` (u,v) and `uvs` (n,2),
    `triangles` (m,3) already wound, `triangle_patch` (m,); with `patch_chart` (the chart of
    each patch) the "nurbs_chart" face attribute, and the UVs of a sewn seam's two sides made
    one (join_sewn_corners). Vertices at one 3D point are welded; UVs and (u,v) are per face
    corner, so welding loses nothing."""
    positions = np.asarray(positions, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    corner_uv = np.asarray(uvs if uvs is not None else parameters, dtype=np.float64)[triangles].reshape(-1, 2)
    corner_param = np.asarray(parameters, dtype=np.float64)[triangles].reshape(-1, 2)
    extent = float(np.linalg.norm(positions.max(axis=0) - positions.min(axis=0))) if len(positions) else 1.0
    verts, tris, keep = weld(positions, triangles, 1e-9 * max(extent, 1e-300))
    corner_keep = np.repeat(keep, 3)
    corner_uv, corner_param = corner_uv[corner_keep], corner_param[corner_keep]
    patch = np.asarray(triangle_patch, dtype=np.int32)[keep]
    if patch_chart is not None and uv_layer:
        corner_uv = join_sewn_corners(tris.reshape(-1), np.asarray(patch_chart)[np.repeat(patch, 3)], corner_uv,
                                      np.full(len(tris), 3))

    mesh = bpy.data.meshes.new(name)
    nt = len(tris)
    mesh.vertices.add(len(verts))
    mesh.vertices.foreach_set("co", verts.astype(np.float32).ravel())
    mesh.loops.add(3 * nt)
    mesh.loops.foreach_set("vertex_index", tris.astype(np.int32).ravel())
    mesh.polygons.add(nt)
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * nt, 3, dtype=np.int32))
    mesh.polygons.foreach_set("loop_total", np.full(nt, 3, dtype=np.int32))
    mesh.polygons.foreach_set("use_smooth", np.ones(nt, dtype=bool))
    mesh.update(calc_edges=True)
    if uv_layer:
        uv = mesh.uv_layers.new(name=UV_LAYER)
        uv.data.foreach_set("uv", corner_uv.astype(np.float32).ravel())
        mesh.uv_layers.active = uv
    attr = mesh.attributes.new(PATCH_ATTRIBUTE, 'INT', 'FACE')
    attr.data.foreach_set("value", patch)
    if patch_chart is not None:
        chart = mesh.attributes.new(CHART_ATTRIBUTE, 'INT', 'FACE')
        chart.data.foreach_set("value", np.asarray(patch_chart, dtype=np.int32)[patch])
    param = mesh.attributes.new(PARAM_ATTRIBUTE, 'FLOAT2', 'CORNER')
    param.data.foreach_set("vector", corner_param.astype(np.float32).ravel())
    mesh.validate(verbose=False)
    return mesh


def read_corners(mesh):
    """(patch per corner, (u,v) per corner, UV per corner) of an atlas mesh, as arrays."""
    nl = len(mesh.loops)
    param = np.empty(2 * nl, dtype=np.float32)
    mesh.attributes[PARAM_ATTRIBUTE].data.foreach_get("vector", param)
    uv = np.empty(2 * nl, dtype=np.float32)
    mesh.uv_layers[UV_LAYER].data.foreach_get("uv", uv)
    npoly = len(mesh.polygons)
    face_patch = np.empty(npoly, dtype=np.int32)
    mesh.attributes[PATCH_ATTRIBUTE].data.foreach_get("value", face_patch)
    totals = np.empty(npoly, dtype=np.int32)
    mesh.polygons.foreach_get("loop_total", totals)
    return np.repeat(face_patch, totals), param.reshape(-1, 2), uv.reshape(-1, 2)
