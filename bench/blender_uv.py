"""Blender's own unwraps on our atlas mesh, run headless and timed: Unwrap (angle based
and conformal = LSCM, with seams at our chart boundaries), Smart UV Project and
Lightmap Pack, each followed by Pack Islands with our margin. bpy only here."""

import math
import time

import numpy as np

from measure import shared_edges, uv_continuous

METHODS = {
    "blender_abf": "Unwrap, angle based (seams at our charts)",
    "blender_lscm": "Unwrap, conformal = LSCM (seams at our charts)",
    "blender_smart": "Smart UV Project (66°)",
    "blender_lightmap": "Lightmap Pack",
}


def corner_arrays(mesh):
    """(vertex positions (n,3), triangles (m,3), corner UVs of the active layer (m,3,2))."""
    nv, nl = len(mesh.vertices), len(mesh.loops)
    co = np.empty(3 * nv, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    vi = np.empty(nl, dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", vi)
    uv = np.empty(2 * nl, dtype=np.float32)
    mesh.uv_layers.active.data.foreach_get("uv", uv)
    return co.reshape(-1, 3).astype(np.float64), vi.reshape(-1, 3).astype(np.int64), uv.reshape(-1, 3, 2).astype(np.float64)


def mark_chart_seams(mesh, tri, corner_uv, triangle_chart, tolerance):
    """Seams on the edges between two charts, and where our UVs part within a chart
    (`tri`, `corner_uv`: corner_arrays() of the mesh with our UVs active)."""
    key, left, right, sa, sb = shared_edges(tri)
    cut = (triangle_chart[left] != triangle_chart[right]) | ~uv_continuous(corner_uv, (sa, sb), tolerance)
    ne = len(mesh.edges)
    ev = np.empty(2 * ne, dtype=np.int32)
    mesh.edges.foreach_get("vertices", ev)
    ev = ev.reshape(-1, 2).astype(np.int64)
    n = int(tri.max()) + 1
    ekey = np.minimum(ev[:, 0], ev[:, 1]) * n + np.maximum(ev[:, 0], ev[:, 1])
    order = np.argsort(ekey)
    at = order[np.searchsorted(ekey[order], key[cut])]
    seam = np.zeros(ne, dtype=bool)
    seam[at] = True
    mesh.edges.foreach_set("use_seam", seam)
    return int(seam.sum())


def run(bpy, ob, method, margin):
    """Runs one method into a new UV layer of `ob`, returns (seconds, corner UVs (m,3,2))."""
    mesh = ob.data
    layer = mesh.uv_layers.new(name=method)
    mesh.uv_layers.active = layer
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    t0 = time.perf_counter()
    if method == "blender_abf":
        bpy.ops.uv.unwrap(method='ANGLE_BASED', margin=margin)
    elif method == "blender_lscm":
        bpy.ops.uv.unwrap(method='CONFORMAL', margin=margin)
    elif method == "blender_smart":
        bpy.ops.uv.smart_project(angle_limit=math.radians(66.0), island_margin=margin)
    elif method == "blender_lightmap":
        bpy.ops.uv.lightmap_pack(PREF_CONTEXT='ALL_FACES', PREF_PACK_IN_ONE=True, PREF_NEW_UVLAYER=False,
                                 PREF_MARGIN_DIV=0.1)
    else:
        raise ValueError(method)
    bpy.ops.uv.pack_islands(rotate=True, margin=margin)
    seconds = time.perf_counter() - t0
    bpy.ops.object.mode_set(mode='OBJECT')
    _, _, uv = corner_arrays(mesh)
    return seconds, uv
