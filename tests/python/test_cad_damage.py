"""Damaged CAD files never end a process by a signal: seeded variants of the embedded parts
(STEP and IGES) and of small shared models go through the command line (`atlas`, `read-cad`)
and through the add-on's reader (core.cad_process); every failure is a message naming the
file. Variants that crash Open CASCADE in-process are among them (counted). A reader that
hangs is stopped by the time limit. Run with Debian's python3 and PYTHONPATH=addon."""

import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

sys.path.insert(0, os.path.dirname(__file__))
from cad_damage import damage  # noqa: E402
from nurbs_atlas.core import cad_process  # noqa: E402
from nurbs_atlas.core.native import native  # noqa: E402

CLI = os.environ.get("NURBS_ATLAS_CLI") or cad_process.reader_command()
MODELS = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data", "models"))
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def run_cli(args):
    return subprocess.run([CLI, *args], capture_output=True, text=True, timeout=600)


def one_variant(path, command):
    """(in-process crash?, checks) for one damaged file through the CLI and cad_process."""
    name = os.path.basename(path)
    out = path + ".out"
    r = run_cli([command, path, "--out", out] + (["--deflection", "1e-3"] if command == "read-cad" else []))
    problems = []
    if r.returncode < 0:
        problems.append(f"{name}: the command line ended by signal {-r.returncode}")
    elif r.returncode != 0 and name not in r.stderr:
        problems.append(f"{name}: the command line failed (exit {r.returncode}) without naming the file: {r.stderr!r}")
    crashed = "crashed" in r.stderr
    try:
        cad = cad_process.read_cad(path, 1e-3)
        read = len({p["source_id"] for p in cad.data["patches"]})  # the pieces of a split face are one
        if cad.mesh is None or read + len(cad.skipped) != cad.faces:
            problems.append(f"{name}: read, but faces read + skipped != faces")
    except cad_process.CadReadError as exc:
        if name not in str(exc):
            problems.append(f"{name}: the add-on's reader failed without naming the file: {exc}")
    return crashed, problems


def test_variants():
    work = tempfile.mkdtemp(prefix="nurbs_atlas_damage_")
    sources = []
    for maker, stem in ((native().write_cad_demo_part, "part"), (native().write_cad_revolved_part, "knob")):
        for ext, count in ((".step", 50 if stem == "part" else 15), (".igs", 30 if stem == "part" else 15)):
            path = os.path.join(work, stem + ext)
            maker(path)
            sources.append((path, count, "atlas"))
    for name in ("bug28366_fuselage.stp", "occ22470.igs", "trj4_k1_geo-ac-214.stp"):
        path = os.path.join(MODELS, name)
        check(os.path.isfile(path), f"shared model {path} present (CI has ../shared)")
        if os.path.isfile(path):
            sources.append((path, 6, "read-cad"))
    jobs = []
    for src, count, command in sources:
        data = open(src, "rb").read()
        base, ext = os.path.splitext(os.path.basename(src))
        for seed in range(count):
            path = os.path.join(work, f"{base}-{seed}{ext}")
            with open(path, "wb") as f:
                f.write(damage(data, seed))
            jobs.append((path, command))
    cad_process.warm_up()
    server = cad_process._server.process.pid
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        results = list(pool.map(lambda j: one_variant(*j), jobs))
    # Every variant, those that crashed Open CASCADE among them, went through one reader
    # server: a crash ends only the fork that read the file.
    check(cad_process._server.process is not None and cad_process._server.process.pid == server,
          "one reader server read every variant")
    crashed = sum(c for c, _ in results)
    for _, problems in results:
        for p in problems:
            check(False, p)
    print(f"{len(jobs)} damaged files; {crashed} crashed the reader in its child process, every one reported")
    check(crashed > 0, "some damaged files crash Open CASCADE (so containment was exercised)")


def test_time_limit():
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "knob.step")
        native().write_cad_revolved_part(path)
        # A reader that hangs: a test double that sleeps in place of the reader program.
        try:
            cad_process.read_cad(path, 1e-3, timeout=1.0, command=[sys.executable, "-c", "import time; time.sleep(60)"])
            check(False, "a hanging reader is stopped")
        except cad_process.CadReadError as exc:
            check("knob.step" in str(exc) and "longer than 1 s" in str(exc), f"hang reported: {exc}")
        # Regression: a reader that keeps writing to stderr is stopped by the limit too.
        chatty = "import sys\nwhile True:\n    print('working', file=sys.stderr, flush=True)"
        try:
            cad_process.read_cad(path, 1e-3, timeout=1.0, command=[sys.executable, "-c", chatty])
            check(False, "a reader that keeps writing is stopped")
        except cad_process.CadReadError as exc:
            check("longer than 1 s" in str(exc), f"chatty reader stopped: {exc}")
        stopped = {"n": 0}

        def cancel():
            stopped["n"] += 1
            return stopped["n"] > 3
        try:
            cad_process.read_cad(path, 1e-3, cancelled=cancel, command=[sys.executable, "-c", "import time; time.sleep(60)"])
            check(False, "a cancelled read raises")
        except cad_process.CadReadError as exc:
            check("cancelled" in str(exc), f"cancel reported: {exc}")
        # A real reader stopped half-way: the command line's own child dies with it (no orphan
        # Open CASCADE process left running).
        shared = os.path.join(MODELS, "nist_ctc_02_asme1_ap242-e2.stp")
        if os.path.isfile(shared):
            # A copy under a name of its own: other tests running alongside read the shared file.
            big = os.path.join(d, "nist-cancelled.stp")
            shutil.copyfile(shared, big)
            cad_process.warm_up()
            server = cad_process._server.process.pid
            start = time.monotonic()
            try:
                cad_process.read_cad(big, 1e-3, cancelled=lambda: time.monotonic() - start > 0.5)
                check(False, "a cancelled real read raises")
            except cad_process.CadReadError as exc:
                check("cancelled" in str(exc), f"real read cancelled: {exc}")
            time.sleep(0.5)
            # The reader runs in a fork of the server (and that in a fork of its own): the
            # whole group goes with the cancel.
            # (Zombies, dead and waiting for an init that reaps them, do not count.)
            ps = subprocess.run(["ps", "-o", "pid=,stat=", "-g", str(server)], capture_output=True, text=True).stdout
            left = [line for line in ps.splitlines() if line.split()[1:] and not line.split()[1].startswith("Z")]
            check(not left, f"no reader left running after the cancel: {left}")
            check(cad_process._server.process is None, "the cancelled server is gone")
        r = run_cli(["read-cad", path, "--out", os.path.join(d, "o"), "--deflection", "1e-4", "--timeout", "0.01"])
        check(r.returncode == 1 and "timed out after 0.01 s" in r.stderr and "knob.step" in r.stderr,
              f"the command line's own time limit: {r.returncode} {r.stderr!r}")


def test_server():
    """Reads go through one server that loaded Open CASCADE once; a cancelled or overrun read
    stops it and the next read starts another; what a read gives does not depend on which."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "part.step")
        native().write_cad_demo_part(path)
        cad_process.shut_down()
        first = cad_process.read_cad(path, 1e-3)
        pid = cad_process._server.process.pid
        second = cad_process.read_cad(path, 1e-3)
        check(cad_process._server.process.pid == pid, "the second read uses the same server")
        check(first.data == second.data and first.brep == second.brep, "the same model and shape from both reads")
        check(all((first.mesh[k] == second.mesh[k]).all() for k in first.mesh), "the same mesh from both reads")
        try:
            cad_process.read_cad(path, 1e-3, cancelled=lambda: True)
            check(False, "a read cancelled at once raises")
        except cad_process.CadReadError as exc:
            check("cancelled" in str(exc), f"cancelled: {exc}")
        check(cad_process._server.process is None, "the cancel stopped the server")
        third = cad_process.read_cad(path, 1e-3)
        check(cad_process._server.process.pid != pid, "the next read started another server")
        check(third.data == first.data, "and reads the same")
        # A server that died (killed from outside) is replaced at the next read.
        dead = cad_process._server.process.pid
        os.killpg(dead, 9)
        cad_process._server.process.wait()
        fourth = cad_process.read_cad(path, 1e-3)
        check(fourth.data == first.data and cad_process._server.process.pid != dead, "a read after the server died")


def test_clean_read_matches_in_process():
    """The child's model and mesh are the in-process reader's, exactly."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "part.step")
        native().write_cad_demo_part(path)
        mine = cad_process.read_cad(path, 1e-3)
        ref = native().read_cad(path)
        brep = ref.brep()  # before meshing: the shape without a triangulation, as the child writes it
        mesh = ref.tessellate(1e-3)
        import json

        import numpy as np
        check(mine.data == json.loads(ref.model.to_json()), "model as read in-process")
        check(all(np.array_equal(mine.mesh[k], mesh[k]) for k in mesh), "mesh as meshed in-process")
        check(mine.brep == brep and mine.faces == ref.faces and mine.skipped == list(ref.skipped),
              "shape, face count and skipped faces as in-process")
        # Meshing the kept shape again (Generate at a new deflection, Retessellate), scaled
        # as the add-on holds it, in a child process: Open CASCADE's own result exactly.
        data = json.loads(ref.model.to_json())
        for p in data["patches"]:
            p["points"] = (np.asarray(p["points"]) * 0.001).tolist()
        again = cad_process.mesh_brep(brep, data, 2e-4)
        from nurbs_atlas.core import model_store
        expected = native().tessellate_brep(brep, model_store.model_from_data(data), 2e-4)
        check(all(np.array_equal(again[k], expected[k]) for k in expected), "mesh of the kept shape as in-process")
        try:
            cad_process.mesh_brep(brep[:len(brep) // 2], data, 2e-4, name="part")
            check(False, "half a kept shape is refused")
        except cad_process.CadReadError as exc:
            check("part" in str(exc), f"a damaged kept shape is reported: {exc}")


if __name__ == "__main__":
    for test in sys.argv[1:] or ("test_clean_read_matches_in_process", "test_server", "test_time_limit", "test_variants"):
        globals()[test]()
    print(f"{len(failures)} failed")
    sys.exit(1 if failures else 0)
