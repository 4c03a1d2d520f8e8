"""One measure for every UV layout of the benchmark, ours and Blender's alike.

A layout is a triangle mesh with a UV per face corner: `positions` (n, 3), `triangles`
(m, 3) into them (welded: triangles that share a 3D edge share its vertices) and
`corner_uv` (m, 3, 2). Everything is measured by the native library's own code — the
distortion of `mesh_distortion` (the definition of metrics.h) and the independent
overlap check of `uv_check` — so that the figures of two tools differ only by their
UVs. No Python loop over vertices or triangles.
"""

import numpy as np


def half_edges(triangles):
    """(edge key per half-edge (3m,), the triangle of each, its two corner indices)."""
    m = len(triangles)
    a = triangles.reshape(-1)
    b = triangles[:, [1, 2, 0]].reshape(-1)
    n = int(triangles.max()) + 1 if m else 1
    key = np.minimum(a, b).astype(np.int64) * n + np.maximum(a, b)
    tri = np.repeat(np.arange(m, dtype=np.int64), 3)
    corner_a = np.arange(3 * m, dtype=np.int64)
    corner_b = (tri * 3 + (corner_a % 3 + 1) % 3)
    swap = a > b  # corner of the smaller vertex first, so both sides compare alike
    ca, cb = np.where(swap, corner_b, corner_a), np.where(swap, corner_a, corner_b)
    return key, tri, ca, cb


def shared_edges(triangles):
    """Pairs of half-edges on one mesh edge, every pair where more than two triangles meet
    there: (key, tri_left, tri_right, corners of each side)."""
    key, tri, ca, cb = half_edges(triangles)
    order = np.argsort(key, kind="stable")
    k = key[order]
    pairs = []
    for d in range(1, len(k)):
        same = np.nonzero(k[d:] == k[:-d])[0]
        if not len(same):
            break
        pairs.append((order[same], order[same + d]))
    i = np.concatenate([p[0] for p in pairs]) if pairs else np.zeros(0, dtype=np.int64)
    j = np.concatenate([p[1] for p in pairs]) if pairs else np.zeros(0, dtype=np.int64)
    return key[i], tri[i], tri[j], (ca[i], cb[i]), (ca[j], cb[j])


def uv_continuous(corner_uv, sides, tolerance):
    """Whether the UVs of both sides of each shared edge agree within `tolerance`."""
    uv = corner_uv.reshape(-1, 2)
    (la, lb), (ra, rb) = sides
    return (np.abs(uv[la] - uv[ra]).max(axis=1) <= tolerance) & (np.abs(uv[lb] - uv[rb]).max(axis=1) <= tolerance)


def components(count, left, right):
    """Connected components of `count` items joined by the pairs (left, right): labels 0..k-1."""
    label = np.arange(count, dtype=np.int64)
    if len(left):
        while True:
            low = np.minimum(label[left], label[right])
            changed = False
            for side in (left, right):
                before = label[side]
                np.minimum.at(label, side, low)
                changed = changed or bool((label[side] != before).any())
            label = label[label]  # pointer jumping
            while True:
                jumped = label[label]
                if (jumped == label).all():
                    break
                label = jumped
            if not changed:
                break
    _, dense = np.unique(label, return_inverse=True)
    return dense.reshape(-1)


def islands(triangles, corner_uv, tolerance=1e-6):
    """UV islands: triangles joined across shared edges whose UVs agree on both sides."""
    _, left, right, sa, sb = shared_edges(triangles)
    keep = uv_continuous(corner_uv, (sa, sb), tolerance)
    return components(len(triangles), left[keep], right[keep])


def measure(nat, positions, triangles, corner_uv, triangle_chart=None, triangle_patch=None, measure_pairs=None):
    """The figures of one layout: distortion (stretch, area, angle, histograms), charts
    (ours) or islands, overlapping triangle pairs within and between them, flipped
    triangles, UV coverage of its square and, for ours, the largest gap along sewn seams."""
    positions = np.asarray(positions, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    corner_uv = np.asarray(corner_uv, dtype=np.float64).reshape(-1, 3, 2)
    # Slivers of the mesher (3D area below 1e-6 of the mean), whose UVs collapse in
    # Blender's float32 UV layers, would make any layout's stretch infinite: they are
    # left out by their 3D area alone, so of every layout alike, and counted.
    p = positions[triangles]
    area3 = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    sliver = area3 < 1e-6 * max(float(area3.mean()) if len(area3) else 0.0, 1e-300)
    if sliver.any():
        keep = ~sliver
        triangles, corner_uv = triangles[keep], corner_uv[keep]
        if triangle_chart is not None:
            triangle_chart, triangle_patch = np.asarray(triangle_chart)[keep], np.asarray(triangle_patch)[keep]
    m = len(triangles)
    corner_pos = positions[triangles].reshape(-1, 3)
    uv = corner_uv.reshape(-1, 2)
    corners = np.arange(3 * m, dtype=np.int32).reshape(-1, 3)
    distortion = nat.mesh_distortion(corner_pos, uv, corners)
    if triangle_chart is None:
        island = islands(triangles, corner_uv)
        patch, chart = island.astype(np.int32), np.arange(int(island.max()) + 1 if m else 0, dtype=np.int32)
    else:
        patch = np.asarray(triangle_patch, dtype=np.int32)
        chart = np.zeros(int(patch.max()) + 1 if m else 0, dtype=np.int32)
        chart[patch] = np.asarray(triangle_chart, dtype=np.int32)
    check = nat.uv_check(corner_pos, uv, corners, patch, chart, measure_pairs)
    e1, e2 = corner_uv[:, 1] - corner_uv[:, 0], corner_uv[:, 2] - corner_uv[:, 0]
    uv_area = float(np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum() / 2) if m else 0.0
    side = float(max(np.ptp(uv[:, 0]), np.ptp(uv[:, 1]))) if m else 0.0
    return {
        "triangles": m,
        "slivers_left_out": int(sliver.sum()),
        "charts": int(len(np.unique(chart))) if m else 0,
        "l2_stretch": distortion["l2_stretch"],
        "linf_stretch": distortion["linf_stretch"],
        "area_mean": distortion["area_mean"],
        "area_max": distortion["area_max"],
        "angle_mean": distortion["angle_mean"],
        "angle_max": distortion["angle_max"],
        "area_histogram": list(distortion["area_histogram"]),
        "angle_histogram": list(distortion["angle_histogram"]),
        "histogram_edges": list(distortion["histogram_edges"]),
        "overlaps_within": int(check["overlaps_within_charts"]),
        "overlaps_between": int(check["overlaps_between_charts"]),
        "flipped": int(check["flipped"]),
        "max_seam_gap": float(check["max_seam_gap"]),
        "coverage": uv_area / side ** 2 if side > 0 else 0.0,
    }
