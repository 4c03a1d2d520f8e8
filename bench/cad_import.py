"""What reading a CAD file in a child process costs: the add-on's import (core.cad_process:
`nurbs-atlas read-cad`, then the model, report, shape and mesh read back) against the same
work in Blender's own process (read, mesh, shape text, model as data), best of three each."""

import json
import time

DEFLECTION = 1e-3
RUNS = 3


def _best(fn):
    best = float("inf")
    for _ in range(RUNS):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def measure(nat, entries):
    from nurbs_atlas.core import cad_process  # the add-on, once run.py has put it on the path

    rows = []
    for e in entries:
        if e.kind != "cad" or not getattr(e, "path", None):
            continue

        def in_process(path=e.path):
            cad = nat.read_cad(path)
            cad.tessellate(DEFLECTION)
            cad.brep()
            json.loads(cad.model.to_json())

        def contained(path=e.path):
            cad_process.read_cad(path, DEFLECTION)

        a, b = _best(in_process), _best(contained)
        rows.append({"model": e.name, "in_process": a, "child": b, "overhead": b / a - 1.0})
        print(f"  CAD import {e.name}: in-process {a:.3f} s, child process {b:.3f} s ({100 * (b / a - 1):+.0f} %)",
              flush=True)
    return rows
