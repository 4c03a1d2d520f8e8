"""Our packing against Blender 4.5 LTS's Pack Islands on the same charts (issue 18's bar):
each model's atlas is written as the add-on writes it (welded mesh, our UVs), then Pack
Islands (exact shapes, any rotation, the same margin) packs that layer again. Both are
measured the same way: the charts' UV area over the square their layout's larger side makes.

    venv/bpy-4.5.18/bin/python bench/pack_compare.py -- --addon-dir addon --out out/pack

PACK_MODELS=demo,teapot (names as in the table) packs those alone.

Writes pack.json and pack.md. It asserts nothing; it measures."""

import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "blender_tests"))
import harness  # noqa: E402

import blender_uv  # noqa: E402
import measure  # noqa: E402

MARGIN = 4 / 2048
RESOLUTION = 4  # tessellation samples per knot span: the outlines, not the texture, matter here


def efficiency(mesh, layer, faces=None):
    """Σ UV triangle area / (the larger side of the layout's box)², over the first `faces`
    triangles (all by default: a bridged mesh's bridges come last and are left out)."""
    nl = len(mesh.loops)
    uv = np.empty(2 * nl, dtype=np.float64)
    mesh.uv_layers[layer].data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 3, 2)[:faces]
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    side = max(float(np.ptp(uv[..., 0])), float(np.ptp(uv[..., 1])))
    return area / side ** 2 if side > 0 else 0.0


def bridged(mesh, layer):
    """A copy of `mesh` in which every chart is one UV island for Blender wherever its parts
    touch. Where parts of a chart meet only at corners of equal UV (at a point; the add-on
    splits the T-junctions of a seam meshed apart), Blender, which joins islands across shared
    edges, packs them apart. At such a
    meeting of corners a (vertex va) and b (vb) of two pieces, the triangle (va, a', vb) with
    a' the next corner of a's triangle shares that triangle's edge (va, a'), and the triangle
    (vb, b', va) shares (vb, b') of b's; the two share (va, vb) (one triangle (va, a', b')
    where va is vb), all at the corners' own UVs. One bridge per pair of pieces joins them;
    the bridges come after the mesh's own triangles (efficiency leaves them out), slivers
    across the seam. Returns (the copy, its own triangle count)."""
    import bmesh

    _, tri, corner_uv = blender_uv.corner_arrays(mesh)
    m = len(tri)
    face_chart = np.empty(m, dtype=np.int32)
    mesh.attributes["nurbs_chart"].data.foreach_get("value", face_chart)
    island = measure.islands(tri, corner_uv, 0.0)  # Blender's test: UVs equal on both ends
    vertex, uv = tri.reshape(-1), corner_uv.reshape(-1, 2)
    chart, piece = np.repeat(face_chart, 3), np.repeat(island, 3)
    order = np.lexsort((piece, uv[:, 1], uv[:, 0], chart))
    key = np.stack([chart[order], uv[order, 0], uv[order, 1]], axis=1)
    same = np.flatnonzero((key[1:] == key[:-1]).all(axis=1) & (piece[order][1:] != piece[order][:-1]))
    parent = np.arange(int(island.max()) + 1 if m else 0)

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    def after(c, step):  # the corner `step` on from corner c in its triangle
        return 3 * (c // 3) + (c % 3 + step) % 3

    out = mesh.copy()
    bm = bmesh.new()
    bm.from_mesh(out)
    bm.verts.ensure_lookup_table()
    uv_layer = bm.loops.layers.uv[layer]

    def add(corners):
        """The face on the corners' vertices at their UVs, or None where it cannot be made."""
        vs = [int(vertex[c]) for c in corners]
        if len(set(vs)) < 3:
            return None
        try:
            face = bm.faces.new([bm.verts[v] for v in vs])
        except ValueError:  # that face exists already
            return None
        for loop, c in zip(face.loops, corners):
            loop[uv_layer].uv = uv[c]
        return face

    def bridge(ca, cb):
        for sa in (1, 2):
            for sb in (1, 2):
                if vertex[ca] == vertex[cb]:
                    if add((ca, after(ca, sa), after(cb, sb))):
                        return True
                    continue
                first = add((ca, after(ca, sa), cb))
                if first is None:
                    continue
                if add((cb, after(cb, sb), ca)):
                    return True
                bm.faces.remove(first)
        return False

    for k in same:  # one per place where two pieces of a chart meet: few
        ca, cb = int(order[k]), int(order[k + 1])
        ra, rb = root(piece[ca]), root(piece[cb])
        if ra != rb and bridge(ca, cb):
            parent[ra] = rb
    bm.to_mesh(out)
    bm.free()
    return out, m


def models(nat, folder):
    """(name, model, mesh): the mesh the benchmark measures on, watertight so that a chart is
    one UV island (a CAD model's Open CASCADE mesh; NURBS patches on a grid per knot span)."""
    def grid(model):
        return {k: np.asarray(v) for k, v in nat.tessellate(model, RESOLUTION).items()}
    model = nat.demo_model()
    yield "demo", model, grid(model)
    for name in ("teapot.bpt", "teacup.bpt", "teaspoon.bpt"):
        path = os.path.join(folder, name)
        if os.path.exists(path):
            model = nat.split_closed_patches(nat.read_bpt(path), 4)[0]
            yield os.path.splitext(name)[0], model, grid(model)
    for name in sorted(os.listdir(folder)):
        if name.lower().endswith((".stp", ".step", ".igs", ".iges")):
            cad = nat.read_cad(os.path.join(folder, name))
            yield os.path.splitext(name)[0], cad.model, {k: np.asarray(v) for k, v in cad.tessellate(1e-3).items()}


def pack_islands(bpy, mesh, faces):
    """Pack Islands on every UV of `mesh` (an object of its own, removed after): (efficiency
    over its first `faces` triangles, seconds, UV islands after, bridges and all)."""
    ob = bpy.data.objects.new(mesh.name, mesh)
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    # Every UV selected (the layer was written from Python, so none is).
    bpy.context.scene.tool_settings.use_uv_select_sync = True
    t0 = time.perf_counter()
    bpy.ops.uv.pack_islands(shape_method='CONCAVE', rotate=True, rotate_method='ANY', margin_method='FRACTION',
                            margin=MARGIN)
    seconds = time.perf_counter() - t0
    bpy.ops.object.mode_set(mode='OBJECT')
    _, welded, corner_uv = blender_uv.corner_arrays(mesh)
    moved = int(measure.islands(welded, corner_uv, 1e-5).max()) + 1
    result = efficiency(mesh, mesh.uv_layers.active.name, faces), seconds, moved
    bpy.data.objects.remove(ob)
    return result


def main():
    import bpy  # before harness (addon_utils comes with it in the bpy module)

    args = harness.setup()
    from nurbs_atlas.blender_io.mesh_out import UV_LAYER, build_mesh, wound_triangles
    from nurbs_atlas.core.native import native

    nat = native()
    folder = os.path.join(HERE, "..", "..", "shared", "data", "models")
    rows = []
    only = set(filter(None, os.environ.get("PACK_MODELS", "").split(",")))
    for name, model, mesh in models(nat, folder):
        if only and name not in only:
            continue
        atlas = nat.build_atlas(model, strictness="none")
        textures = atlas.texture_set()
        tris = wound_triangles(mesh["triangles"].astype(np.int64), mesh["triangle_patch"], textures.orientation())
        uvs = textures.evaluate(mesh["vertex_patch"].astype(np.int32), mesh["parameters"])
        me = build_mesh(bpy, name, mesh["positions"], mesh["parameters"], uvs, tris, mesh["triangle_patch"].astype(np.int32),
                        patch_chart=atlas.patch_chart)
        ours = efficiency(me, UV_LAYER)
        _, welded, corner_uv = blender_uv.corner_arrays(me)
        islands = int(measure.islands(welded, corner_uv, 1e-5).max()) + 1
        whole, own = bridged(me, UV_LAYER)
        _, welded, corner_uv = blender_uv.corner_arrays(whole)
        whole_islands = int(measure.islands(welded, corner_uv, 1e-5).max()) + 1
        theirs, seconds, whole_moved = pack_islands(bpy, whole, own)
        # As the add-on writes the mesh: Blender packs the pieces of a chart apart.
        pieces, pieces_seconds, moved = pack_islands(bpy, me, len(me.polygons))
        row = {"model": name, "patches": model.patch_count, "charts": atlas.summary["charts"], "islands": islands,
               "islands_bridged": whole_islands, "islands_packed_bridged": whole_moved, "islands_packed": moved,
               "ours": ours,
               "ours_reported": atlas.summary["packing_efficiency"], "ours_seconds": atlas.summary["seconds"]["pack"],
               "blender": theirs, "blender_seconds": seconds, "blender_pieces": pieces,
               "blender_pieces_seconds": pieces_seconds}
        rows.append(row)
        print(f"{name}: {row['charts']} charts ({islands} UV islands, {whole_islands} bridged, {whole_moved} after "
              f"packing), ours {ours:.3f} ({row['ours_seconds']:.2f} s), "
              f"Blender {bpy.app.version_string} {theirs:.3f} ({seconds:.2f} s) on whole charts, {pieces:.3f} on "
              f"{moved} pieces", flush=True)
        bpy.data.meshes.remove(me)
        bpy.data.meshes.remove(whole)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "pack.json"), "w") as f:
        json.dump({"blender": bpy.app.version_string, "margin": MARGIN, "rows": rows}, f, indent=1)
    lines = [f"# Packing: ours against Blender {bpy.app.version_string}'s Pack Islands on the same charts", "",
             "Pack Islands: exact shapes (concave), any rotation, margin 4/2048 as a fraction, on our atlas's UV "
             "layer as the add-on writes it. Efficiency: the charts' UV area over the square of the layout's "
             "larger side. Blender packs UV islands (faces joined across edges with equal UVs). The add-on splits "
             "the mesh at the T-junctions of a sewn seam, so a chart is one island where its faces meet along an "
             "edge; parts of a chart that meet only at a point Blender packs apart: *UV islands* counts the pieces "
             "as the add-on writes the mesh. *Blender* packs the same mesh with a sliver triangle bridging each "
             "such meeting, so that each chart is one island wherever its parts touch (*bridged*), as our packer "
             "packs it; *Blender, pieces* packs the mesh as written.", "",
             "| model | patches | charts | UV islands | bridged | ours | ours (s) | Blender | Blender (s) | "
             "Blender, pieces | pieces (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['model']} | {r['patches']} | {r['charts']} | {r['islands']} | {r['islands_bridged']} | "
                     f"{r['ours']:.3f} | {r['ours_seconds']:.2f} | {r['blender']:.3f} | {r['blender_seconds']:.2f} | "
                     f"{r['blender_pieces']:.3f} | {r['blender_pieces_seconds']:.2f} |")
    med = lambda k: float(np.median([r[k] for r in rows])) if rows else 0.0  # noqa: E731
    lines += ["", f"Median: ours {med('ours'):.3f}, Blender {med('blender'):.3f} ({med('blender_pieces'):.3f} on "
              f"pieces); ours at least Blender's on {sum(r['ours'] >= r['blender'] for r in rows)} of {len(rows)} "
              f"models ({sum(r['ours'] >= r['blender_pieces'] for r in rows)} against pieces)."]
    with open(os.path.join(args.out, "pack.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines[-1:]))


if __name__ == "__main__":
    main()
