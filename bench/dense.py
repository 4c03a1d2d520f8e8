"""Where an artist paints: the model tessellated to at least PAINT_TRIANGLES triangles, and
on that same mesh our UVs (the atlas, which does not depend on the mesh, plus evaluating its
texture NURBS at the vertices) against Blender's Unwrap (angle based, seams at our charts) and
Smart UV Project, each with Pack Islands. Every layout measured by the same native code."""

import math
import time

import numpy as np

import blender_uv
import measure
import models as bench_models

PAINT_TRIANGLES = 100_000
METHODS = ("blender_abf", "blender_smart")


def dense_mesh(nat, entry, model, mesh):
    """A tessellation of `model` with at least PAINT_TRIANGLES triangles, in the way its kind
    is tessellated (`mesh`: the benchmark's default one)."""
    have = max(len(mesh["triangles"]), 1)
    if entry.kind == "cad":
        cad = nat.read_cad(entry.path)
        deflection = bench_models.CAD_DEFLECTION * have / PAINT_TRIANGLES
        for _ in range(12):
            dense = {k: np.asarray(v) for k, v in cad.tessellate(deflection).items()}
            if len(dense["triangles"]) >= PAINT_TRIANGLES:
                return dense
            deflection *= 0.5 * len(dense["triangles"]) / PAINT_TRIANGLES
        return dense
    scale = math.sqrt(PAINT_TRIANGLES / have)
    if entry.kind == "nurbs":
        samples = math.ceil(bench_models.SAMPLES_PER_SPAN * scale)
        return {k: np.asarray(v) for k, v in nat.tessellate(model, samples).items()}
    segments = np.full(model.patch_count, math.ceil(2 ** bench_models.SUBD_LEVEL * scale), dtype=np.int32)
    return {k: np.asarray(v) for k, v in nat.tessellate_uniform(model, segments).items()}


def run(bpy, nat, entry, model, atlas, mesh, our_layout, sewn, margin):
    """One row: triangles, and per layout its seconds, charts or islands and mesh L2."""
    from nurbs_atlas.blender_io.mesh_out import build_mesh

    dense = dense_mesh(nat, entry, model, mesh)
    t0 = time.perf_counter()
    dense, tris, uvs = our_layout(nat, model, atlas, dense, entry.kind)
    seconds_uv = time.perf_counter() - t0
    tri_patch = np.asarray(dense["triangle_patch"], dtype=np.int32)
    ob_mesh = build_mesh(bpy, entry.name + " dense", dense["positions"], dense["parameters"], uvs, tris, tri_patch)
    ob = bpy.data.objects.new(entry.name + " dense", ob_mesh)
    bpy.context.scene.collection.objects.link(ob)
    try:
        positions, welded, corner_uv = blender_uv.corner_arrays(ob_mesh)
        face_patch = np.empty(len(ob_mesh.polygons), dtype=np.int32)
        ob_mesh.attributes["nurbs_patch"].data.foreach_get("value", face_patch)
        chart = np.asarray(atlas.patch_chart)
        ours = measure.measure(nat, positions, welded, corner_uv, chart[face_patch], face_patch, sewn)
        atlas_seconds = atlas.summary["seconds"]["total"]
        row = {"triangles": int(len(welded)),
               "ours": {"seconds": atlas_seconds + seconds_uv, "seconds_atlas": atlas_seconds, "seconds_uv": seconds_uv,
                        "charts": int(atlas.summary["charts"]), "l2_stretch": ours["l2_stretch"],
                        "overlaps": int(ours["overlaps_within"] + ours["overlaps_between"])}}
        blender_uv.mark_chart_seams(ob_mesh, welded, corner_uv, chart[face_patch], 1e-5)
        for method in METHODS:
            seconds, uv = blender_uv.run(bpy, ob, method, margin)
            m = measure.measure(nat, positions, welded, uv)
            row[method] = {"seconds": seconds, "charts": int(m["charts"]), "l2_stretch": m["l2_stretch"],
                           "overlaps": int(m["overlaps_within"] + m["overlaps_between"])}
        print(f"  at {row['triangles']} triangles: ours {row['ours']['seconds']:.2f} s, " +
              ", ".join(f"{k} {row[k]['seconds']:.2f} s" for k in METHODS), flush=True)
        return row
    finally:
        bpy.data.objects.remove(ob)
        bpy.data.meshes.remove(ob_mesh)
