"""Cancellation latency: a run of the pipeline on a generated model is cancelled at
several moments (so in different stages), each in its own run; the time from cancel()
to the call's return with Cancelled is measured. The add-on's Esc does exactly this
(RunContext.cancel, then it waits for the worker)."""

import threading
import time

def measure(nat, patches=3000, moments=(0.25, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0)):
    model = nat.wavy_sheet(patches)
    rows = []
    for at in moments:
        ctx = nat.RunContext(0)
        result = {}

        def work():
            try:
                nat.build_atlas(model, context=ctx)
                result["finished"] = True
            except nat.Cancelled:
                result["cancelled"] = True

        thread = threading.Thread(target=work)
        start = time.perf_counter()
        thread.start()
        thread.join(at)
        if not thread.is_alive():
            rows.append({"at": at, "finished_before": True, "seconds": time.perf_counter() - start})
            break
        progress, stage = ctx.progress, ctx.stage  # the stage the call names itself (RunContext.stage)
        t0 = time.perf_counter()
        ctx.cancel()
        thread.join()
        rows.append({"at": at, "stage": stage, "progress": progress,
                     "latency": time.perf_counter() - t0, "cancelled": bool(result.get("cancelled"))})
    return {"patches": patches, "rows": rows,
            "max_latency": max((r["latency"] for r in rows if "latency" in r), default=None)}
