"""Our packing against Blender 4.5 LTS's Pack Islands on the same charts (issue 18's bar):
each model's atlas is written as the add-on writes it (welded mesh, our UVs), then Pack
Islands (exact shapes, any rotation, the same margin) packs that layer again. Both are
measured the same way: the charts' UV area over the square their layout's larger side makes.

    venv/bpy-4.5.18/bin/python bench/pack_compare.py -- --addon-dir addon --out out/pack [--models DIR]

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


def efficiency(mesh, layer):
    """Σ UV triangle area / (the larger side of the layout's box)²."""
    nl = len(mesh.loops)
    uv = np.empty(2 * nl, dtype=np.float64)
    mesh.uv_layers[layer].data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 3, 2)
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    side = max(float(np.ptp(uv[..., 0])), float(np.ptp(uv[..., 1])))
    return area / side ** 2 if side > 0 else 0.0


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


def main():
    import bpy  # before harness (addon_utils comes with it in the bpy module)

    args = harness.setup()
    from nurbs_atlas.blender_io.mesh_out import build_mesh, wound_triangles
    from nurbs_atlas.core.native import native

    nat = native()
    folder = os.path.join(HERE, "..", "..", "shared", "data", "models")
    rows = []
    for name, model, mesh in models(nat, folder):
        atlas = nat.build_atlas(model, strictness="none")
        textures = atlas.texture_set()
        tris = wound_triangles(mesh["triangles"].astype(np.int64), mesh["triangle_patch"], textures.orientation())
        uvs = textures.evaluate(mesh["vertex_patch"].astype(np.int32), mesh["parameters"])
        me = build_mesh(bpy, name, mesh["positions"], mesh["parameters"], uvs, tris, mesh["triangle_patch"].astype(np.int32),
                        patch_chart=atlas.patch_chart)
        ob = bpy.data.objects.new(name, me)
        bpy.context.scene.collection.objects.link(ob)
        ours = efficiency(me, "NURBS Atlas")
        _, welded, corner_uv = blender_uv.corner_arrays(me)
        islands = int(measure.islands(welded, corner_uv, 1e-5).max()) + 1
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
        theirs = efficiency(me, "NURBS Atlas")
        # The pieces Blender moved on their own: a chart it split comes apart into several.
        _, welded, corner_uv = blender_uv.corner_arrays(me)
        moved = int(measure.islands(welded, corner_uv, 1e-5).max()) + 1
        row = {"model": name, "patches": model.patch_count, "charts": atlas.summary["charts"], "islands": islands,
               "islands_packed": moved,
               "ours": ours,
               "ours_reported": atlas.summary["packing_efficiency"], "ours_seconds": atlas.summary["seconds"]["pack"],
               "blender": theirs, "blender_seconds": seconds}
        rows.append(row)
        print(f"{name}: {row['charts']} charts ({islands} UV islands, {moved} packed by Blender), ours {ours:.3f} ({row['ours_seconds']:.2f} s), "
              f"Blender {bpy.app.version_string} {theirs:.3f} ({seconds:.2f} s)", flush=True)
        bpy.data.objects.remove(ob)
        bpy.data.meshes.remove(me)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "pack.json"), "w") as f:
        json.dump({"blender": bpy.app.version_string, "margin": MARGIN, "rows": rows}, f, indent=1)
    lines = [f"# Packing: ours against Blender {bpy.app.version_string}'s Pack Islands on the same charts", "",
             "Pack Islands: exact shapes (concave), any rotation, margin 4/2048 as a fraction, on our atlas's UV "
             "layer as the add-on writes it. Efficiency: the charts' UV area over the square of the layout's "
             "larger side. Blender packs UV islands (faces joined by equal UVs); the add-on gives a sewn seam's "
             "two sides one UV, so each chart is one island: *islands packed* counts the pieces Blender moved, "
             "the same as the charts where it packed our charts whole.", "",
             "| model | patches | charts | UV islands | islands packed | ours | ours (s) | Blender | Blender (s) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['model']} | {r['patches']} | {r['charts']} | {r['islands']} | {r['islands_packed']} | {r['ours']:.3f} | {r['ours_seconds']:.2f} | "
                     f"{r['blender']:.3f} | {r['blender_seconds']:.2f} |")
    med = lambda k: float(np.median([r[k] for r in rows])) if rows else 0.0  # noqa: E731
    lines += ["", f"Median: ours {med('ours'):.3f}, Blender {med('blender'):.3f}; ours at least Blender's on "
              f"{sum(r['ours'] >= r['blender'] for r in rows)} of {len(rows)} models."]
    with open(os.path.join(args.out, "pack.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines[-1:]))


if __name__ == "__main__":
    main()
