"""NURBS Atlas benchmark, run inside headless Blender by `nurbs-atlas bench`:

    blender -b --factory-startup --python-exit-code 1 --python bench/run.py -- \
        --addon-dir addon --out out/bench [--models DIR] [--paper] [--quick] [--no-render]

For every model (the embedded ones, Blender's monkey as a subdivision surface, the Newell
teaset and every CAD file of --models): our atlas with its time per stage, then
Blender's Unwrap (angle based, conformal), Smart UV Project and Lightmap Pack, each
followed by Pack Islands, on the same mesh, all measured by the same native code
(bench/measure.py). --paper adds the published algorithm (paper solver, bounding-box
packing) with one and with two diagonals. Then the scaling runs (bench/scaling.py).
Writes bench.json, bench.md and pictures/ (distortion histograms, layouts, renders,
the scaling plot). It asserts no time; it measures.
"""

import argparse
import json
import os
import platform
import sys
import time
import traceback

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import cad_import  # noqa: E402
import cancel  # noqa: E402
import dense  # noqa: E402
import measure  # noqa: E402
import models as bench_models  # noqa: E402
import report  # noqa: E402
import scaling  # noqa: E402
import solvers  # noqa: E402

STAGES = ("flatten", "fit", "seams", "placement", "segmentation", "overlap", "adjust", "pack", "metrics", "total")
MARGIN = 4 / 2048  # our default margin (4 px of 2048), given to Blender's packers too
PAPER_PATCH_LIMIT = 200  # the paper solver takes ~0.2 s a patch: --paper runs up to this size
LIGHTMAP_TRIANGLE_LIMIT = 12000  # Lightmap Pack is a Python operator, quadratic in faces (1.3 s at 4,280)


def parse():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser(prog="nurbs-atlas bench")
    ap.add_argument("--addon-dir", default=os.path.join(HERE, "..", "addon"))
    ap.add_argument("--out", default="out/bench")
    ap.add_argument("--models", default=os.path.join(HERE, "..", "..", "shared", "data", "models"))
    ap.add_argument("--paper", action="store_true", help="also the published algorithm, 1 and 2 diagonals")
    ap.add_argument("--paper-limit", type=int, default=PAPER_PATCH_LIMIT)
    ap.add_argument("--quick", action="store_true", help="embedded models only, scaling to 100 patches")
    ap.add_argument("--lightmap-limit", type=int, default=LIGHTMAP_TRIANGLE_LIMIT,
                    help="Lightmap Pack only on meshes of at most this many triangles")
    ap.add_argument("--no-render", action="store_true")
    ap.add_argument("--no-blender-uv", action="store_true")
    ap.add_argument("--scaling", default=None, help="patch counts (default 10,100,1000,10000; --quick 10,100)")
    ap.add_argument("--only", default="", help="comma-separated model names")
    ap.add_argument("--dense", default="teapot,suzanne,ec_soapbox-A,ec_turbine-A,Ventilator,nist_ctc_02_asme1_ap242-e2",
                    help="comma-separated models also measured at a painting tessellation (>= 100,000 triangles)")
    ap.add_argument("--sweep-limit", type=int, default=700,
                    help="the threshold sweep only on models of at most this many patches")
    return ap.parse_args(argv)


def enable_addon(addon_dir):
    import addon_utils
    import bpy

    sys.path.insert(0, os.path.abspath(addon_dir))
    bpy.ops.wm.read_homefile(use_empty=True)
    if addon_utils.enable("nurbs_atlas", default_set=True) is None:
        raise SystemExit("could not enable the nurbs_atlas add-on from " + addon_dir)
    from nurbs_atlas.core.native import native
    return native()


def our_layout(nat, model, atlas, mesh, kind):
    """(mesh, triangles, UVs): a CAD mesh refined where its triangles would not carry the
    texture (grids stay), each vertex's UV its patch texture NURBS at its (u,v), triangles of mirrored
    patches wound the other way — as the add-on writes them."""
    from nurbs_atlas.blender_io.mesh_out import wound_triangles

    textures = atlas.texture_set()
    if kind == "cad":
        mesh = {k: np.asarray(v) for k, v in textures.refine(mesh, model).items()}
    tris = wound_triangles(np.asarray(mesh["triangles"], dtype=np.int64), np.asarray(mesh["triangle_patch"]),
                           textures.orientation())
    uvs = textures.evaluate(np.asarray(mesh["vertex_patch"], dtype=np.int32), np.asarray(mesh["parameters"]))
    return mesh, tris, uvs


def sewn_pairs(atlas):
    sewn, cut = set(), set()
    for s in atlas.seams:
        (sewn if s["state"] == "sewn" else cut).add((min(s["a"], s["b"]), max(s["a"], s["b"])))
    return np.array(sorted(sewn - cut), dtype=np.int32).reshape(-1, 2)


def ours_row(summary, figures, seconds_uv):
    row = dict(figures)
    row["seconds"] = {s: summary["seconds"][s] for s in STAGES}
    row["seconds_uv"] = seconds_uv
    row["packing_efficiency"] = summary["packing_efficiency"]
    row["continuous"] = {k: summary["metrics"][k] for k in ("l2_stretch", "linf_stretch", "area_mean", "area_max",
                                                           "angle_mean", "angle_max", "foldovers")}
    row["seams"] = summary["seams"]
    row["within_tolerance"] = summary["within_tolerance"]
    return row


SWEEP = (0.02, 0.05, 0.1, 0.2, 0.5, 1.0)
SWEEP_PICTURES = (0.05, 0.1, 0.3)


def threshold_sweep(nat, model, name, pictures):
    """Charts and time at each threshold of SWEEP (strictness none), and the layout at the
    thresholds of SWEEP_PICTURES (the paper's Fig. 7 tolerance as the artist turns it)."""
    rows = []
    for t in sorted(set(SWEEP) | set(SWEEP_PICTURES)):
        a = nat.build_atlas(model, strictness="NONE", threshold=t)
        s = a.summary
        rows.append({"threshold": t, "charts": s["charts"], "seconds": s["seconds"]["total"],
                     "segmentation": s["seconds"]["segmentation"], "l2_stretch": s["metrics"]["l2_stretch"],
                     "foldovers": s["metrics"]["foldovers"]})
        if t in SWEEP_PICTURES:
            with open(os.path.join(pictures, f"{name}_layout_t{t:g}.png"), "wb") as f:
                f.write(a.layout_png(512))
    print("  charts at t = " + ", ".join(f"{r['threshold']:g}: {r['charts']}" for r in rows), flush=True)
    return rows


def run_model(bpy, nat, entry, args, pictures):
    from nurbs_atlas.blender_io.mesh_out import build_mesh

    import blender_uv

    t0 = time.perf_counter()
    model, mesh = entry.load()
    load_seconds = time.perf_counter() - t0
    out = {"name": entry.name, "kind": entry.kind, "source": entry.source, "patches": model.patch_count,
           "trimmed": sum(1 for i in range(model.patch_count) if model.is_trimmed(i)),
           "load_seconds": load_seconds}
    print(f"{entry.name}: {model.patch_count} patches, {len(mesh['triangles'])} triangles", flush=True)
    atlas = nat.build_atlas(model, strictness="NONE")
    summary = atlas.summary
    t0 = time.perf_counter()
    mesh, tris, uvs = our_layout(nat, model, atlas, mesh, entry.kind)
    seconds_uv = time.perf_counter() - t0
    chart = np.asarray(atlas.patch_chart)
    tri_patch = np.asarray(mesh["triangle_patch"], dtype=np.int32)
    ob_mesh = build_mesh(bpy, entry.name, mesh["positions"], mesh["parameters"], uvs, tris, tri_patch)
    ob = bpy.data.objects.new(entry.name, ob_mesh)
    bpy.context.scene.collection.objects.link(ob)
    positions, welded, corner_uv = blender_uv.corner_arrays(ob_mesh)
    face_patch = np.empty(len(ob_mesh.polygons), dtype=np.int32)
    ob_mesh.attributes["nurbs_patch"].data.foreach_get("value", face_patch)
    ours = measure.measure(nat, positions, welded, corner_uv, chart[face_patch], face_patch, sewn_pairs(atlas))
    out["ours"] = ours_row(summary, ours, seconds_uv)
    out["triangles"] = ours["triangles"]
    print(f"  ours: {summary['charts']} charts, L2 {ours['l2_stretch']:.4f}, {summary['seconds']['total']:.2f} s",
          flush=True)
    with open(os.path.join(pictures, f"{entry.name}_layout.png"), "wb") as f:
        f.write(atlas.layout_png(768))
    if model.patch_count <= args.sweep_limit:
        out["threshold_sweep"] = threshold_sweep(nat, model, entry.name, pictures)
    if not args.no_blender_uv:
        out["seams_marked"] = blender_uv.mark_chart_seams(ob_mesh, welded, corner_uv, chart[face_patch], 1e-5)
        for method in blender_uv.METHODS:
            if method == "blender_lightmap" and out["triangles"] > args.lightmap_limit:
                out[method] = {"error": f"skipped: {out['triangles']} triangles > --lightmap-limit "
                                        f"{args.lightmap_limit} (a quadratic Python operator)"}
                continue
            try:
                seconds, uv = blender_uv.run(bpy, ob, method, MARGIN)
                row = measure.measure(nat, positions, welded, uv)
                row["seconds"] = {"total": seconds}
                out[method] = row
                print(f"  {method}: {row['charts']} islands, L2 {row['l2_stretch']:.4f}, {seconds:.2f} s", flush=True)
            except Exception as exc:  # one method failing is a result, not the end of the benchmark
                out[method] = {"error": f"{type(exc).__name__}: {exc}"}
                print(f"  {method} failed: {exc}", flush=True)
                if bpy.context.object and bpy.context.object.mode != 'OBJECT':
                    bpy.ops.object.mode_set(mode='OBJECT')
        ob_mesh.uv_layers.active = ob_mesh.uv_layers["NURBS Atlas"]
        if entry.name in args.dense.split(","):
            out["dense"] = dense.run(bpy, nat, entry, model, atlas, mesh, our_layout, sewn_pairs(atlas), MARGIN)
    if args.paper and model.patch_count <= args.paper_limit:
        for diagonals in (1, 2):
            paper = nat.build_atlas(model, strictness="NONE", solver="paper", diagonals=diagonals, pack="boxes")
            s = paper.summary
            check = paper.check(model, bench_models.SAMPLES_PER_SPAN)
            out[f"paper_d{diagonals}"] = {
                "charts": s["charts"], "seconds": {k: s["seconds"][k] for k in STAGES},
                "packing_efficiency": s["packing_efficiency"],
                "continuous": {k: s["metrics"][k] for k in ("l2_stretch", "linf_stretch", "area_mean", "area_max",
                                                             "angle_mean", "angle_max", "foldovers")},
                "overlaps_within": int(check["overlaps_within_charts"]),
                "overlaps_between": int(check["overlaps_between_charts"]),
                "flipped": int(check["flipped"])}
            print(f"  paper, {diagonals} diagonal(s): {s['charts']} charts, {s['seconds']['total']:.2f} s", flush=True)
    if not args.no_render:
        t0 = time.perf_counter()
        report.render(bpy, ob, os.path.join(pictures, f"{entry.name}_render.png"))
        out["render_seconds"] = time.perf_counter() - t0
    bpy.data.objects.remove(ob)
    bpy.data.meshes.remove(ob_mesh)
    return out


def main():
    args = parse()
    nat = enable_addon(args.addon_dir)
    import bpy

    out_dir = os.path.abspath(args.out)
    pictures = os.path.join(out_dir, "pictures")
    work = os.path.join(out_dir, "work")
    os.makedirs(pictures, exist_ok=True)
    os.makedirs(work, exist_ok=True)
    started = time.perf_counter()
    entries = bench_models.entries(nat, args.models, work, quick=args.quick)
    if args.only:
        wanted = set(args.only.split(","))
        entries = [e for e in entries if e.name in wanted]
    results, failures = [], []
    for entry in entries:
        try:
            results.append(run_model(bpy, nat, entry, args, pictures))
        except Exception as exc:
            traceback.print_exc()
            failures.append({"name": entry.name, "error": f"{type(exc).__name__}: {exc}"})
    print("CAD import in a child process", flush=True)
    imports = cad_import.measure(nat, entries)
    teapot = os.path.join(args.models, "teapot.bpt")
    flatten_solvers = None
    if not args.quick and os.path.exists(teapot):
        print("flattening solvers on the teapot", flush=True)
        flatten_solvers = solvers.measure(scaling.cli_path(args.addon_dir), teapot)
    print("cancellation latency", flush=True)
    cancelled = (cancel.measure(nat, 300, (0.05, 0.2, 0.5)) if args.quick else cancel.measure(nat))
    for r in cancelled["rows"]:
        if "latency" in r:
            print(f"  cancelled at {r['at']:.2f} s ({r['stage']}): returned in {r['latency'] * 1e3:.0f} ms", flush=True)
    spec = args.scaling if args.scaling is not None else ("10,100" if args.quick else "10,100,1000,10000")
    sizes = [int(s) for s in spec.split(",") if s]
    print("scaling:", sizes, flush=True)
    scale = scaling.summary(scaling.run(scaling.cli_path(args.addon_dir), sizes)) if sizes else None
    bench = {
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "processor": report.cpu_name(),
                    "blender": bpy.app.version_string, "python": platform.python_version()},
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "models": results, "failures": failures, "scaling": scale, "cancel": cancelled, "cad_import": imports,
        "solvers": flatten_solvers, "paint_triangles": dense.PAINT_TRIANGLES,
        "seconds": time.perf_counter() - started,
    }
    report.pictures(bench, pictures)
    bench["seconds"] = time.perf_counter() - started
    with open(os.path.join(out_dir, "bench.json"), "w") as f:
        json.dump(bench, f, indent=1)
    with open(os.path.join(out_dir, "bench.md"), "w") as f:
        f.write(report.markdown(bench))
    print(f"bench: {len(results)} models, {len(failures)} failed, {bench['seconds']:.0f} s -> "
          f"{os.path.join(out_dir, 'bench.md')}", flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    if code:
        sys.exit(code)
