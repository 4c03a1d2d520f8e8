"""What the tests in Blender's real window share: checks counted, the 3D View, and the run —
a generator of steps driven by a timer (the window draws and handles events between steps),
Blender ending with 0 when every check passed."""

import os
import traceback

import bpy

results = {"passed": 0, "failed": []}


def check(ok, what):
    if ok:
        results["passed"] += 1
    else:
        results["failed"].append(what)
        print("FAIL:", what, flush=True)


def fail(what):
    """A step that raised: counted as failed, with its traceback."""
    traceback.print_exc()
    results["failed"].append(f"{what}: {traceback.format_exc()}")


def view3d():
    """(window, its 3D View area, that area's main region), of the file open now."""
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == 'VIEW_3D')
    region = next(r for r in area.regions if r.type == 'WINDOW')
    return win, area, region


def run(steps, every=0.1):
    """Takes one step of `steps` every `every` seconds; at its end (or a step that raises)
    prints the count and exits Blender, with 1 when a check failed."""
    def tick():
        try:
            next(steps)
            return every
        except StopIteration:
            pass
        except Exception:
            fail("step")
        print(f"{results['passed']} passed, {len(results['failed'])} failed", flush=True)
        os._exit(1 if results["failed"] else 0)

    bpy.app.timers.register(tick, first_interval=1.0, persistent=True)
