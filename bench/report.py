"""The benchmark's outputs: the Markdown tables, the pictures (distortion histograms,
ours against LSCM and ABF on the same charts; the scaling plot) and the textured
render of each atlas (Cycles, a colour grid on the "NURBS Atlas" UVs)."""

import contextlib
import math
import os
import sys

import numpy as np

import scaling

PAPER_SECONDS = 1000.0   # the paper's published total for its 116-patch model
PAPER_PATCHES = 116
BLENDER_METHODS = ("blender_abf", "blender_lscm", "blender_smart", "blender_lightmap")
SHORT = {"blender_abf": "ABF", "blender_lscm": "LSCM", "blender_smart": "Smart UV", "blender_lightmap": "Lightmap"}


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


@contextlib.contextmanager
def _quiet():
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def render(bpy, ob, path, size=(480, 360)):
    """Cycles (CPU, 16 samples) of `ob` with a colour grid through its active UV layer."""
    from mathutils import Vector

    scene = bpy.context.scene
    image = bpy.data.images.get("bench grid") or bpy.data.images.new("bench grid", 1024, 1024)
    image.generated_type = 'COLOR_GRID'
    mat = bpy.data.materials.get("bench grid") or bpy.data.materials.new("bench grid")
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    tex = nodes.get("Image Texture") or nodes.new("ShaderNodeTexImage")
    tex.image = image
    bsdf = nodes["Principled BSDF"]
    mat.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    ob.data.materials.clear()
    ob.data.materials.append(mat)
    cam_data = bpy.data.cameras.new("bench camera")
    cam = bpy.data.objects.new("bench camera", cam_data)
    scene.collection.objects.link(cam)
    sun_data = bpy.data.lights.new("bench sun", 'SUN')
    sun_data.energy = 3.0
    sun = bpy.data.objects.new("bench sun", sun_data)
    scene.collection.objects.link(sun)
    try:
        direction = Vector((1.0, -1.3, 0.9)).normalized()
        cam.rotation_euler = (-direction).to_track_quat('-Z', 'Y').to_euler()
        sun.rotation_euler = (-Vector((0.5, -0.8, 1.0)).normalized()).to_track_quat('-Z', 'Y').to_euler()
        corners = [ob.matrix_world @ Vector(c) for c in ob.bound_box]
        scene.camera = cam
        scene.render.resolution_x, scene.render.resolution_y = size
        scene.render.resolution_percentage = 100
        depsgraph = bpy.context.evaluated_depsgraph_get()
        location, _ = cam.camera_fit_coords(depsgraph, [x for c in corners for x in c])
        cam.location = Vector(location) + direction * 0.05 * (corners[6] - corners[0]).length
        cam_data.clip_end = 1e3 * max((corners[6] - corners[0]).length, 1e-3)
        cam_data.clip_start = cam_data.clip_end * 1e-6
        scene.render.engine = 'CYCLES'
        scene.cycles.device = 'CPU'
        scene.cycles.samples = 16
        scene.cycles.use_denoising = False
        if scene.world is None:
            scene.world = bpy.data.worlds.new("bench world")
        scene.world.color = (0.4, 0.4, 0.45)
        scene.render.filepath = path
        scene.render.image_settings.file_format = 'PNG'
        with _quiet():  # Cycles prints a line per step to the process's stdout
            bpy.ops.render.render(write_still=True)
    finally:
        bpy.data.objects.remove(cam)
        bpy.data.cameras.remove(cam_data)
        bpy.data.objects.remove(sun)
        bpy.data.lights.remove(sun_data)


def _pyplot():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        return plt
    except ImportError:
        return None


def pictures(bench, folder):
    """Histograms per model and the scaling plot (matplotlib from Debian; skipped, and
    said so in the report, when it is missing)."""
    plt = _pyplot()
    bench["pictures"] = plt is not None
    if plt is None:
        return
    for m in bench["models"]:
        series = [("ours", m["ours"])] + [(SHORT[k], m[k]) for k in ("blender_lscm", "blender_abf")
                                          if k in m and "error" not in m[k]]
        edges = m["ours"]["histogram_edges"]
        labels = [f"{e:.2f}" for e in edges[:-1]] + [f">{edges[-1]:.2f}"]
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
        width = 0.8 / len(series)
        x = np.arange(len(labels))
        within = m["ours"].get("within_tolerance", {})
        t = within.get("threshold")
        for ax, key, share, title in ((axes[0], "area_histogram", "area", "area distortion max(σ, 1/σ)"),
                                      (axes[1], "angle_histogram", "angle", "angle distortion Γ/γ")):
            for i, (name, row) in enumerate(series):
                ax.bar(x + (i - (len(series) - 1) / 2) * width, row[key], width, label=name)
            if t:
                # The threshold's tolerance 1 + t (paper Fig. 7's red line): bar k spans
                # [edges[k], edges[k+1]) and is centred at k, the edges being evenly spaced.
                step = edges[1] - edges[0]
                ax.axvline((1.0 + t - edges[0]) / step - 0.5, color="red", linewidth=1.2,
                           label=f"tolerance 1 + {t:g}: ours {within[share]:.1%} within")
            ax.set_xticks(x[::4])
            ax.set_xticklabels(labels[::4])
            ax.set_ylabel("share of surface area")
            ax.set_title(f"{m['name']}: {title}")
            ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(folder, f"{m['name']}_histograms.png"), dpi=90)
        plt.close(fig)
    swept = [m for m in bench["models"] if m.get("threshold_sweep")]
    if swept:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for m in swept:
            rows = m["threshold_sweep"]
            ax.plot([r["threshold"] for r in rows], [r["charts"] / m["patches"] for r in rows], marker="o",
                    label=m["name"])
        ax.set_xscale("log")
        ax.set_xlabel("deformation threshold t")
        ax.set_ylabel("charts / patches")
        ax.set_title("charts against the threshold (strictness none)")
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(os.path.join(folder, "threshold_charts.png"), dpi=90)
        plt.close(fig)
    if bench.get("scaling"):
        scaling.plot(plt, bench["scaling"], os.path.join(folder, "scaling.png"))


def _f(v, digits=3):
    if v is None:
        return "–"
    if isinstance(v, float) and (math.isinf(v) or math.isnan(v)):
        return "inf" if math.isinf(v) else "nan"
    return f"{v:.{digits}f}"


def _overlaps(row):
    return f"{row['overlaps_within']}/{row['overlaps_between']}"


def _table_section(title, intro, columns):
    """The lines that open a report section holding one table: its heading, a paragraph
    (or none) and the table's header row and rule."""
    return (["", f"## {title}", ""] + ([intro, ""] if intro else []) +
            ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)])


def markdown(bench):
    mach = bench["machine"]
    lines = [
        "# NURBS Atlas benchmark",
        "",
        f"{bench['date']}, {mach['cpus']} cores ({mach['processor']}), Blender {mach['blender']}, "
        f"Python {mach['python']}; whole run {bench['seconds']:.0f} s. Written by `nurbs-atlas bench`.",
        "",
        "Every layout is measured by the same native code on the same triangles (`bench/measure.py`): stretch "
        "(L2, L∞; 1 is ideal), area distortion max(σ, 1/σ) and angle distortion Γ/γ (mean / max), charts "
        "(ours) or UV islands (Blender's), overlapping triangle pairs within/between charts, flipped triangles, "
        "and coverage (UV area over its square). Our time is the whole pipeline (flatten to packing, and the "
        "continuous metrics) plus the UVs of this mesh; Blender's is the operator and Pack Islands.",
        "",
        "## Our atlas, per model (paper Table 1 and more)",
        "",
        "| model | patches | trimmed | seams | triangles | charts | L2 | L∞ | area mean/max | angle mean/max | "
        "packing | overlaps | flipped | seam gap | flatten | fit | seams | placement | segmentation | overlap | "
        "adjust | pack | metrics | total (s) |",
        "|" + "---|" * 24,
    ]
    for m in bench["models"]:
        o, s = m["ours"], m["ours"]["seconds"]
        lines.append(
            f"| {m['name']} | {m['patches']} | {m['trimmed']} | {o['seams']} | {m['triangles']} | {o['charts']} | "
            f"{_f(o['l2_stretch'], 4)} | {_f(o['linf_stretch'], 2)} | {_f(o['area_mean'])}/{_f(o['area_max'], 1)} | "
            f"{_f(o['angle_mean'])}/{_f(o['angle_max'], 1)} | {_f(o['packing_efficiency'], 2)} | {_overlaps(o)} | "
            f"{o['flipped']} | {o['max_seam_gap']:.1e} | " +
            " | ".join(_f(s[k], 2) for k in ("flatten", "fit", "seams", "placement", "segmentation", "overlap",
                                               "adjust", "pack", "metrics", "total")) + " |")
    swept = [m for m in bench["models"] if m.get("threshold_sweep")]
    if swept:
        ts = [r["threshold"] for r in swept[0]["threshold_sweep"]]
        lines += ["", "## Charts against the threshold", "",
                  "Strictness none; charts at each threshold t (the tolerance every chart keeps on 95 % of its "
                  "area), charts / patches at t = 0.1, and whether the count never rises with t. Plot: "
                  "`pictures/threshold_charts.png`; layouts at t = 0.05, 0.1, 0.3: `pictures/NAME_layout_tT.png`.",
                  "", "| model | patches | " + " | ".join(f"t = {t:g}" for t in ts) +
                  " | charts / patches at 0.1 | never rises | segmentation at 0.1 / 1 (s) |",
                  "|" + "---|" * (len(ts) + 5)]
        ratios = []
        for m in swept:
            rows = {r["threshold"]: r for r in m["threshold_sweep"]}
            counts = [rows[t]["charts"] for t in ts]
            ratio = rows[0.1]["charts"] / m["patches"] if 0.1 in rows else None
            if ratio is not None:
                ratios.append(ratio)
            monotone = all(b <= a for a, b in zip(counts, counts[1:]))
            seg = f"{_f(rows[0.1]['segmentation'], 2)} / {_f(rows[max(ts)]['segmentation'], 2)}" if 0.1 in rows else "—"
            lines.append(f"| {m['name']} | {m['patches']} | " + " | ".join(str(c) for c in counts) +
                         f" | {_f(ratio, 2)} | {'yes' if monotone else 'no'} | {seg} |")
        if ratios:
            lines += ["", f"Median charts / patches at t = 0.1: {_f(float(np.median(ratios)), 2)} "
                          f"over {len(ratios)} models."]
    lines += ["", "Continuous metrics (quadrature of the texture NURBS over the trimmed domains; tessellation-free):", "",
              "| model | L2 | L∞ | area mean/max | angle mean/max | fold-over samples | within the tolerance: area / angle |",
              "|---|---|---|---|---|---|---|"]
    for m in bench["models"]:
        c, w = m["ours"]["continuous"], m["ours"].get("within_tolerance", {})
        lines.append(f"| {m['name']} | {_f(c['l2_stretch'], 4)} | {_f(c['linf_stretch'], 2)} | "
                     f"{_f(c['area_mean'])}/{_f(c['area_max'], 1)} | {_f(c['angle_mean'])}/{_f(c['angle_max'], 1)} | "
                     f"{c['foldovers']} | {_f(w.get('area'))} / {_f(w.get('angle'))} |")
    if any(k in m for m in bench["models"] for k in BLENDER_METHODS):
        lines += ["", "## Against Blender on the same mesh", "",
                  "Ratios are Blender's over ours: time > 1 means we are faster; L2 > 1 means Blender's stretch is "
                  "higher. ABF and LSCM get seams at our chart boundaries (paper Fig. 8); Smart UV Project "
                  "and Lightmap Pack cut their own.", "",
                  "| model | method | islands | L2 | L∞ | area mean | angle mean | coverage | overlaps | flipped | "
                  "time (s) | time ratio | L2 ratio |", "|" + "---|" * 13]
        for m in bench["models"]:
            o = m["ours"]
            ours_time = o["seconds"]["total"] + o["seconds_uv"]
            lines.append(f"| {m['name']} | **ours** | {o['charts']} | {_f(o['l2_stretch'], 4)} | "
                         f"{_f(o['linf_stretch'], 2)} | {_f(o['area_mean'])} | {_f(o['angle_mean'])} | "
                         f"{_f(o['coverage'], 2)} | {_overlaps(o)} | {o['flipped']} | {_f(ours_time, 2)} | 1 | 1 |")
            for k in BLENDER_METHODS:
                if k not in m:
                    continue
                b = m[k]
                if "error" in b:
                    lines.append(f"| {m['name']} | {SHORT[k]} | failed: {b['error']} |" + " |" * 10)
                    continue
                t = b["seconds"]["total"]
                lines.append(f"| {m['name']} | {SHORT[k]} | {b['charts']} | {_f(b['l2_stretch'], 4)} | "
                             f"{_f(b['linf_stretch'], 2)} | {_f(b['area_mean'])} | {_f(b['angle_mean'])} | "
                             f"{_f(b['coverage'], 2)} | {_overlaps(b)} | {b['flipped']} | {_f(t, 2)} | "
                             f"{_f(t / max(ours_time, 1e-9), 2)} | {_f(b['l2_stretch'] / o['l2_stretch'], 4)} |")
    paper_rows = [m for m in bench["models"] if "paper_d1" in m]
    if paper_rows:
        lines += ["", "## The published algorithm (--paper): paper solver, bounding-box packing", "",
                  "| model | variant | charts | L2 | L∞ | area mean | angle mean | packing | overlaps | flipped | "
                  "flatten (s) | total (s) | ours total (s) |", "|" + "---|" * 13]
        for m in paper_rows:
            for d in (1, 2):
                p = m[f"paper_d{d}"]
                c = p["continuous"]
                lines.append(f"| {m['name']} | {d} diagonal{'s' if d > 1 else ''} | {p['charts']} | "
                             f"{_f(c['l2_stretch'], 4)} | {_f(c['linf_stretch'], 2)} | {_f(c['area_mean'])} | "
                             f"{_f(c['angle_mean'])} | {_f(p['packing_efficiency'], 2)} | {_overlaps(p)} | "
                             f"{p['flipped']} | {_f(p['seconds']['flatten'], 2)} | {_f(p['seconds']['total'], 2)} | "
                             f"{_f(m['ours']['seconds']['total'], 2)} |")
    if bench.get("cad_import"):
        lines += _table_section(
            "CAD import in a child process (best of three)",
            "The add-on reads a CAD file through its reader server (`nurbs-atlas serve`: each read's work in a "
            "contained child process), so that Open CASCADE's faults on a damaged file cannot take Blender down; "
            "against the same work in Blender's process:",
            ("model", "in-process (s)", "child process (s)", "overhead"))
        for r in bench["cad_import"]:
            lines.append(f"| {r['model']} | {_f(r['in_process'], 3)} | {_f(r['child'], 3)} | "
                         f"{100 * r['overhead']:+.0f} % |")
    dense_rows = [m for m in bench["models"] if "dense" in m]
    if dense_rows:
        lines += _table_section(
            f"Where an artist paints: a tessellation of at least {bench['paint_triangles']:,} triangles",
            "The same model tessellated for painting; ours is the atlas (which does not depend on the mesh) plus "
            "its texture NURBS evaluated at the mesh's vertices, Blender's is its unwrap of that mesh plus Pack "
            "Islands (angle based with seams at our charts, and Smart UV Project).",
            ("model", "triangles", "ours (s)", "ours L2", "ABF + pack (s)", "ABF L2", "Smart UV + pack (s)",
             "Smart UV islands", "Smart UV L2", "ours against ABF"))
        for m in dense_rows:
            d = m["dense"]
            o, a, sm = d["ours"], d["blender_abf"], d["blender_smart"]
            versus = (f"{a['seconds'] / o['seconds']:.2f}× faster" if a["seconds"] >= o["seconds"]
                      else f"{o['seconds'] / a['seconds']:.2f}× slower")
            lines.append(f"| {m['name']} | {d['triangles']:,} | {o['seconds']:.2f} | {_f(o['l2_stretch'], 4)} | "
                         f"{a['seconds']:.2f} | {_f(a['l2_stretch'], 4)} | {sm['seconds']:.2f} | {sm['charts']} | "
                         f"{_f(sm['l2_stretch'], 4)} | {versus} |")
    if bench.get("solvers"):
        lines += _table_section(
            "Flattening solvers on the teapot (`nurbs-atlas bench-flatten`, one core)",
            "Newton's time is the best of three runs, the paper solver's of one. Where both end in folded local "
            "minima (fold prevention off), which one is lower depends on the path each takes.",
            ("mode", "paper (ms/patch)", "Newton mean / median (ms/patch)", "speed-up", "Newton's energy ≤ paper's"))
        for r in bench["solvers"]:
            lines.append(f"| {r['mode']} | {r['paper_ms']:.0f} | {r['newton_ms']:.2f} / {r['newton_median_ms']:.2f} | "
                         f"{r['speedup']:.0f}× | {r['newton_lower']}/{r['patches']} |")
    tea = next((m for m in bench["models"] if m["name"] == "teaset"), None)
    lines += ["", "## Targets", ""]
    if tea:
        t = tea["ours"]["seconds"]["total"]
        lines.append(f"- Whole pipeline on the teaset ({tea['patches']} patches): {t:.2f} s; the paper's published "
                     f"total is about {PAPER_SECONDS:.0f} s for {PAPER_PATCHES} patches: "
                     f"{PAPER_SECONDS / t:.0f}× faster (target ≥ 1000×).")
    sc = bench.get("scaling")
    if sc:
        rows = sc["rows"]
        last = rows[-1]
        lines.append(f"- Scaling exponent of the total time over {rows[0]['patches']}–{last['patches']} patches: "
                     f"{sc['exponent_total']:.2f}" + (f" ({sc['exponent_total_from_100']:.2f} from 100 patches)"
                                                      if "exponent_total_from_100" in sc else "") +
                     " (target ≤ 1.2); peak memory at "
                     f"{last['patches']} patches: {last['peak_rss_bytes'] / 2**20:.0f} MB (target ≤ 2 GB).")
    for k in ("blender_abf", "blender_smart"):
        wins = [m for m in bench["models"] if k in m and "error" not in m[k]]
        if not wins:
            continue
        faster = sum(1 for m in wins if m[k]["seconds"]["total"] > m["ours"]["seconds"]["total"] + m["ours"]["seconds_uv"])
        lower = sum(1 for m in wins if m["ours"]["l2_stretch"] <= m[k]["l2_stretch"])
        fewer = sum(1 for m in wins if m["ours"]["charts"] <= m[k]["charts"])
        lines.append(f"- Against {SHORT[k]}: faster on {faster}/{len(wins)} models, L2 no worse on {lower}/{len(wins)}, "
                     f"no more charts on {fewer}/{len(wins)}.")
    if sc:
        lines += ["", "## Scaling (generated wavy sheets, `sheet:N`)", "",
                  "| patches | seams | charts | flatten | placement | segmentation | adjust | pack | metrics | total (s) | "
                  "peak memory (MB) | L2 |", "|" + "---|" * 12]
        for r in sc["rows"]:
            s = r["seconds"]
            lines.append(f"| {r['patches']} | {r['seams']} | {r['charts']} | " +
                         " | ".join(_f(s[k], 2) for k in ("flatten", "placement", "segmentation", "adjust", "pack",
                                                          "metrics", "total")) +
                         f" | {r['peak_rss_bytes'] / 2**20:.0f} | {_f(r['l2_stretch'], 4)} |")
        lines.append("")
        lines.append("Fitted exponents per stage: " + ", ".join(f"{k} {v:.2f}" for k, v in sc["exponent_stage"].items()))
    cn = bench.get("cancel")
    if cn and cn["rows"]:
        lines += _table_section(f"Cancellation (`sheet:{cn['patches']}`, cancelled at several moments, one run each)",
                                None, ("cancelled at (s)", "stage", "returned after (ms)", "raised Cancelled"))
        for r in cn["rows"]:
            if "latency" in r:
                lines.append(f"| {r['at']:.2f} | {r['stage']} | {r['latency'] * 1e3:.0f} | {r['cancelled']} |")
            else:
                lines.append(f"| {r['at']:.2f} | finished in {r['seconds']:.2f} s, before the cancel | – | – |")
        if cn.get("max_latency") is not None:
            lines.append(f"\nLongest: {cn['max_latency'] * 1e3:.0f} ms (target ≤ 500 ms).")
    if bench.get("failures"):
        lines += ["", "## Failures", ""] + [f"- {f['name']}: {f['error']}" for f in bench["failures"]]
    lines += ["", "## Pictures", ""]
    if bench.get("pictures"):
        lines.append("`pictures/NAME_histograms.png` (area and angle distortion, ours against LSCM and ABF on the same charts, the "
                     "threshold's tolerance in red), `pictures/NAME_layout.png` (our atlas), `pictures/NAME_render.png` (a colour grid "
                     "through our UVs, Cycles), `pictures/scaling.png`.")
    else:
        lines.append("matplotlib is missing (Debian: python3-matplotlib): no histograms or scaling plot.")
    return "\n".join(lines) + "\n"
