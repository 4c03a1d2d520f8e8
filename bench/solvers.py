"""Flattening solvers on the teapot (`nurbs-atlas bench-flatten`): our Newton against the
paper's Gauss-Seidel solver, each fold-free and on the paper's energy alone. The figures
the tests do not assert (which solver reaches the lower energy where both end folded)."""

import re
import subprocess

LINE = re.compile(r"^(fold-free|energy only):\s+paper ([\d.]+) ms, newton ([\d.]+) ms per patch \(median ([\d.]+) ms\): "
                  r"([\d.]+)x; newton energy <= paper on (\d+) / (\d+)")


def measure(cli, bpt):
    """One row per mode: per-patch times, the speed-up and on how many patches Newton's
    energy is at or below the paper solver's."""
    out = subprocess.run([cli, "bench-flatten", bpt], capture_output=True, text=True, check=True).stdout
    rows = []
    for line in out.splitlines():
        m = LINE.match(line)
        if m:
            rows.append({"mode": m.group(1), "paper_ms": float(m.group(2)), "newton_ms": float(m.group(3)),
                         "newton_median_ms": float(m.group(4)), "speedup": float(m.group(5)),
                         "newton_lower": int(m.group(6)), "patches": int(m.group(7))})
    if len(rows) != 2:
        raise RuntimeError(f"bench-flatten printed no summary:\n{out[-2000:]}")
    return rows
