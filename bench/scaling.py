"""Scaling: the pipeline on generated models of N patches (the CLI's sheet:N, a wavy
sheet of bicubic patches, every seventh with a hole), each run in its own process so
that its peak memory is its own; time and memory against N with the fitted exponent."""

import json
import os
import subprocess

import numpy as np


def run(cli, sizes, threads=0):
    rows = []
    for n in sizes:
        proc = subprocess.Popen([cli, "bench-scale", f"sheet:{n}", "--threads", str(threads)], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        out, err = proc.communicate()
        if proc.returncode != 0:
            raise RuntimeError(f"bench-scale sheet:{n} failed ({proc.returncode}): {err.strip()}")
        row = json.loads(out.strip().splitlines()[-1])
        rows.append(row)
        print(f"  sheet:{n}: {row['wall_seconds']:.2f} s, peak {row['peak_rss_bytes'] / 2**20:.0f} MB, "
              f"{row['charts']} charts", flush=True)
    return rows


def exponent(ns, values):
    """Least-squares slope of log(value) against log(n): value ~ n^slope."""
    x, y = np.log(np.asarray(ns, dtype=float)), np.log(np.maximum(np.asarray(values, dtype=float), 1e-12))
    return float(np.polyfit(x, y, 1)[0]) if len(x) >= 2 else float("nan")


def summary(rows):
    ns = [r["patches"] for r in rows]
    stages = ["flatten", "fit", "seams", "placement", "segmentation", "overlap", "adjust", "pack", "metrics", "total"]
    out = {"rows": rows, "exponent_total": exponent(ns, [r["seconds"]["total"] for r in rows]),
           "exponent_memory": exponent(ns, [r["peak_rss_bytes"] for r in rows]),
           "exponent_stage": {s: exponent(ns, [r["seconds"][s] for r in rows]) for s in stages}}
    big = [r for r in rows if r["patches"] >= 100]
    if len(big) >= 2:  # without the smallest sizes, where fixed costs dominate
        nb = [r["patches"] for r in big]
        out["exponent_total_from_100"] = exponent(nb, [r["seconds"]["total"] for r in big])
    return out


def plot(plt, result, path):
    rows = result["rows"]
    ns = np.array([r["patches"] for r in rows], dtype=float)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for stage in ("total", "flatten", "metrics", "segmentation", "pack"):
        a.loglog(ns, [max(r["seconds"][stage], 1e-4) for r in rows], marker="o", label=stage)
    a.loglog(ns, ns / ns[0] * rows[0]["seconds"]["total"], "k:", label="linear")
    a.set_xlabel("patches")
    a.set_ylabel("seconds (2 threads)")
    a.set_title(f"time ~ n^{result['exponent_total']:.2f}")
    a.legend(fontsize=8)
    b.loglog(ns, [r["peak_rss_bytes"] / 2**20 for r in rows], marker="o", color="tab:red")
    b.axhline(2048, color="k", linestyle=":", label="2 GB target")
    b.set_xlabel("patches")
    b.set_ylabel("peak memory (MB)")
    b.set_title(f"memory ~ n^{result['exponent_memory']:.2f}")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def cli_path(addon_dir):
    """The nurbs-atlas executable next to the build the add-on's extension came from."""
    env = os.environ.get("NURBS_ATLAS_CLI")
    if env:
        return env
    root = os.path.abspath(os.path.join(addon_dir, ".."))
    return os.path.join(root, "build", "native", "nurbs-atlas")
