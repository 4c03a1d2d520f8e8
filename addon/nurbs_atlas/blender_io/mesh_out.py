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


def _cell_keys(cells):
    """One int64 key per integer cell (k, 3) (21 bits an axis: ample for the cells of one
    mesh; keys that alias only add candidates, which the distance test drops)."""
    c = cells.astype(np.int64) & 0x1FFFFF
    return (c[:, 0] << 42) | (c[:, 1] << 21) | c[:, 2]


def _ragged(counts):
    """For groups of `counts` entries: (group of each entry, its index within the group)."""
    counts = np.asarray(counts, dtype=np.int64)
    group = np.repeat(np.arange(len(counts)), counts)
    start = np.cumsum(counts) - counts
    return group, np.arange(int(counts.sum())) - start[group]


def stitch_t_junctions(verts, tris, corner_uv, corner_param, tri_chart, tri_stitch=None, passes=3):
    """Triangles split where a vertex of one patch lies on a mesh edge of another in the same
    chart (a T-junction: two patches sewn along a seam and meshed apart there, a NURBS grid of
    other spans or a CAD face meshed on its own), so that the chart is one UV island in
    Blender, which joins islands across shared edges only, and the mesh has no crack there.
    A vertex v counts as on a border edge (a, b) (an edge of one triangle only) when it lies
    within a twentieth of the edge's length from it in 3D, strictly between its ends, its UV in
    that chart within as much (at least SEWN_UV_TOLERANCE) of the edge's UVs, and a border
    edge from v ends at a, at b or on (a, b) as well (the other side runs along it). The
    triangle (a, b, c) becomes the fan (a, v1, c), (v1, v2, c), … (vk, b, c); a new corner
    takes v's UV in that chart (the texture where v is) and the parameters on (a, b) at v,
    unless a fan triangle would turn over, where it takes the UV on (a, b). One edge of a
    triangle per pass. `tri_stitch`: which triangles may be split or give their vertices
    (all by default). Returns (triangles, corner UVs, corner parameters, the source triangle
    of each)."""
    tris = np.asarray(tris, dtype=np.int64)
    corner_uv = np.asarray(corner_uv, dtype=np.float64).reshape(-1, 2)
    corner_param = np.asarray(corner_param, dtype=np.float64).reshape(-1, 2)
    source = np.arange(len(tris))
    tri_chart = np.asarray(tri_chart, dtype=np.int64)
    tri_stitch = np.ones(len(tris), dtype=bool) if tri_stitch is None else np.asarray(tri_stitch, dtype=bool)
    for _ in range(passes):
        m = len(tris)
        if m == 0:
            break
        a, b = tris.reshape(-1), tris[:, [1, 2, 0]].reshape(-1)
        nv = int(tris.max()) + 1
        key = np.minimum(a, b) * nv + np.maximum(a, b)
        _, inverse, count = np.unique(key, return_inverse=True, return_counts=True)
        stitched = np.repeat(tri_stitch[source], 3)
        he = np.flatnonzero((count[inverse.reshape(-1)] == 1) & stitched)  # border half-edges: corner he to the next
        if len(he) == 0:
            break
        pa, pb = verts[a[he]], verts[b[he]]
        length = np.linalg.norm(pb - pa, axis=1)
        # Each vertex on the border with its UV in each chart it has a corner in.
        corner_vertex, corner_chart = a, np.repeat(tri_chart[source], 3)
        charts = int(corner_chart.max()) + 1
        vc_keys, vc_first = np.unique(corner_vertex[stitched] * charts + corner_chart[stitched], return_index=True)
        vc_first = np.flatnonzero(stitched)[vc_first]
        border = np.unique(np.concatenate([a[he], b[he]]))
        # Cells of about the usual border edge, coarse enough that the longest edge's box
        # spans at most 33 along an axis and all boxes a few million cells.
        cell = max(float(np.percentile(length, 90)), float(length.max()) / 32, 1e-300)
        while (np.floor(np.maximum(pa, pb) / cell) - np.floor(np.minimum(pa, pb) / cell) + 1).prod(axis=1).sum() > 4e6:
            cell *= 2
        vcell = np.floor(verts[border] / cell).astype(np.int64)
        vkey = _cell_keys(vcell)
        vorder = np.argsort(vkey, kind="stable")
        vkey_sorted, border_sorted = vkey[vorder], border[vorder]
        lo = np.floor(np.minimum(pa, pb) / cell).astype(np.int64)
        hi = np.floor(np.maximum(pa, pb) / cell).astype(np.int64)
        span = hi - lo + 1
        e, k = _ragged(span.prod(axis=1))  # every cell of every edge's box
        sx, sy = span[e, 0], span[e, 1]
        cells = lo[e] + np.stack([k % sx, (k // sx) % sy, k // (sx * sy)], axis=1)
        ck = _cell_keys(cells)
        first = np.searchsorted(vkey_sorted, ck, side="left")
        last = np.searchsorted(vkey_sorted, ck, side="right")
        g, j = _ragged(last - first)
        edge, vertex = e[g], border_sorted[first[g] + j]
        # The candidates: not a corner of the edge's triangle, near the edge, strictly inside.
        t = he[edge] // 3
        ok = (vertex != tris[t, 0]) & (vertex != tris[t, 1]) & (vertex != tris[t, 2])
        d = pb[edge] - pa[edge]
        s = np.einsum("ij,ij->i", verts[vertex] - pa[edge], d) / np.maximum(length[edge] ** 2, 1e-300)
        off = np.linalg.norm(verts[vertex] - (pa[edge] + s[:, None] * d), axis=1)
        ok &= (s > 1e-3) & (s < 1 - 1e-3) & (off <= 0.05 * length[edge])
        # In the edge's chart, at the edge's place in UV.
        want = vertex * charts + tri_chart[source[t]]
        at = np.minimum(np.searchsorted(vc_keys, want), len(vc_keys) - 1)
        ok &= vc_keys[at] == want
        v_uv = corner_uv[vc_first[at]]
        ua, ub = corner_uv[he[edge]], corner_uv[3 * t + (he[edge] % 3 + 1) % 3]
        on_uv = ua + s[:, None] * (ub - ua)
        uv_len = np.linalg.norm(ub - ua, axis=1)
        ok &= np.linalg.norm(v_uv - on_uv, axis=1) <= np.maximum(0.05 * uv_len, SEWN_UV_TOLERANCE)
        edge, vertex, s, v_uv, on_uv = edge[ok], vertex[ok], s[ok], v_uv[ok], on_uv[ok]
        # The other side runs along the edge: a border edge from v ends at a, at b or on (a, b)
        # too (a vertex of some other part that only comes near the edge does not count).
        ends = np.concatenate([a[he], b[he]])
        nbr_order = np.argsort(ends, kind="stable")
        nbr_from, nbr_to = ends[nbr_order], np.concatenate([b[he], a[he]])[nbr_order]
        first = np.searchsorted(nbr_from, vertex, side="left")
        last = np.searchsorted(nbr_from, vertex, side="right")
        g, j = _ragged(last - first)
        w = nbr_to[first[g] + j]
        ea, eb = a[he[edge[g]]], b[he[edge[g]]]
        dg = verts[eb] - verts[ea]
        sw = np.einsum("ij,ij->i", verts[w] - verts[ea], dg) / np.maximum(length[edge[g]] ** 2, 1e-300)
        offw = np.linalg.norm(verts[w] - (verts[ea] + sw[:, None] * dg), axis=1)
        along = (w == ea) | (w == eb) | ((sw >= 0) & (sw <= 1) & (offw <= 0.05 * length[edge[g]]))
        runs = np.zeros(len(edge), dtype=bool)
        np.logical_or.at(runs, g, along)
        edge, vertex, s, v_uv, on_uv = edge[runs], vertex[runs], s[runs], v_uv[runs], on_uv[runs]
        if len(edge) == 0:
            break
        # Once per vertex and edge; one edge per triangle (its first), points along it in order.
        _, once = np.unique(edge * nv + vertex, return_index=True)
        edge, vertex, s, v_uv, on_uv = edge[once], vertex[once], s[once], v_uv[once], on_uv[once]
        t = he[edge] // 3
        chosen = np.full(m, 3, dtype=np.int64)
        np.minimum.at(chosen, t, he[edge] % 3)
        keep = (he[edge] % 3) == chosen[t]
        edge, vertex, s, v_uv, on_uv, t = edge[keep], vertex[keep], s[keep], v_uv[keep], on_uv[keep], t[keep]
        order = np.lexsort((s, t))
        edge, vertex, s, v_uv, on_uv, t = edge[order], vertex[order], s[order], v_uv[order], on_uv[order], t[order]
        split, inserted = np.unique(t, return_counts=True)
        # The fan of each split triangle: its points a, v1 … vk, b as corner rows of a table
        # (original corners first, then the new ones).
        i0 = chosen[split]
        ca, cb, cc = 3 * split + i0, 3 * split + (i0 + 1) % 3, 3 * split + (i0 + 2) % 3
        p_uv = np.concatenate([corner_uv, v_uv])
        p_uv_on = np.concatenate([corner_uv, on_uv])
        pa_par, pb_par = corner_param[3 * t + chosen[t]], corner_param[3 * t + (chosen[t] + 1) % 3]
        p_par = np.concatenate([corner_param, pa_par + s[:, None] * (pb_par - pa_par)])
        p_vertex = np.concatenate([tris.reshape(-1), vertex])
        new_row = 3 * m + np.arange(len(vertex))
        chain_start = np.cumsum(inserted + 2) - (inserted + 2)
        chain = np.empty(int((inserted + 2).sum()), dtype=np.int64)
        chain[chain_start] = ca
        chain[chain_start + inserted + 1] = cb
        grp, pos = _ragged(inserted)
        chain[chain_start[grp] + 1 + pos] = new_row
        fan_group, fan_pos = _ragged(inserted + 1)
        first_c = chain[chain_start[fan_group] + fan_pos]
        second_c = chain[chain_start[fan_group] + fan_pos + 1]
        fan = np.stack([first_c, second_c, cc[fan_group]], axis=1)
        # A fan triangle that the texture's UV at v would turn over keeps the UV on (a, b).
        before = _signed_areas(corner_uv[np.stack([ca, cb, cc], axis=1)].reshape(-1, 2), np.full(len(split), 3))
        turned = np.sign(_signed_areas(p_uv[fan].reshape(-1, 2), np.full(len(fan), 3))) != np.sign(before[fan_group])
        bad = np.zeros(len(split), dtype=bool)
        np.logical_or.at(bad, fan_group, turned)
        rows_uv = np.where(bad[fan_group][:, None, None], p_uv_on[fan], p_uv[fan])
        unsplit = np.ones(m, dtype=bool)
        unsplit[split] = False
        tris = np.concatenate([tris[unsplit], p_vertex[fan]])
        corner_uv = np.concatenate([corner_uv.reshape(-1, 3, 2)[unsplit], rows_uv]).reshape(-1, 2)
        corner_param = np.concatenate([corner_param.reshape(-1, 3, 2)[unsplit], p_par[fan]]).reshape(-1, 2)
        source = np.concatenate([source[unsplit], source[split[fan_group]]])
    return tris, corner_uv, corner_param, source


def build_mesh(bpy, name, positions, parameters, uvs, triangles, triangle_patch, uv_layer=True, patch_chart=None,
               stitch_patches=None):
    """A new Mesh: `positions` (n,3), per-vertex `parameters` (u,v) and `uvs` (n,2),
    `triangles` (m,3) already wound, `triangle_patch` (m,); with `patch_chart` (the chart of
    each patch) the "nurbs_chart" face attribute, the T-junctions along sewn seams split
    (stitch_t_junctions; on the patches `stitch_patches`, all by default: a subdivision
    level's grid is Blender's own and has none) and the UVs of a sewn seam's two sides made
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
        stitch = None
        if stitch_patches is not None:
            stitch = np.zeros(len(patch_chart), dtype=bool)
            stitch[np.asarray(stitch_patches, dtype=np.int64)] = True
            stitch = stitch[patch]
        tris, corner_uv, corner_param, source = stitch_t_junctions(verts, tris, corner_uv, corner_param,
                                                                    np.asarray(patch_chart)[patch], stitch)
        patch = patch[source]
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
