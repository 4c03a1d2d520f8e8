"""Reading a CAD file in a child process: the command line's ``read-cad`` (shipped inside the
add-on package as ``nurbs-atlas``) reads and meshes the file with Open CASCADE and hands back
the model, the report, the shape and the mesh as files; a child that crashes, hangs past the
time limit or is cancelled becomes a CadReadError naming the file and what happened, and the
calling process (Blender) is never touched by Open CASCADE's faults. No bpy here."""

import atexit
import json
import os
import select
import shutil
import signal
import subprocess
import tempfile
import threading
import time

import numpy as np

DEFAULT_TIMEOUT = 900.0  # seconds: a large assembly reads in well under a minute here


class CadReadError(ValueError):
    """A CAD file that could not be read: the message names the file and the reason."""


def reader_command():
    """The command line program that reads CAD files: beside this package, or $NURBS_ATLAS_CLI."""
    env = os.environ.get("NURBS_ATLAS_CLI")
    if env:
        return env
    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "nurbs-atlas")
    if os.path.isfile(path) and not os.access(path, os.X_OK):
        # Installed from the zip: Blender unpacks it with Python's zipfile, which drops the
        # executable bit the zip records.
        try:
            os.chmod(path, os.stat(path).st_mode | 0o111)
        except OSError:
            pass
    if not os.access(path, os.X_OK):
        raise CadReadError(f"the CAD reader is missing: expected the program {path} (part of the add-on's build)")
    return path


class CadRead:
    """What read-cad wrote: `data` (the model as model_store data), `faces`, `trimmed_faces`,
    `format`, `skipped` [(face, reason)], `repaired_pcurves`, `split_faces` (closed faces cut into
    pieces), `split_notes` (closed faces kept whole, and why), `brep` (bytes) and `mesh` (dict
    of arrays as native tessellate(): positions, parameters, vertex_patch, triangles,
    triangle_patch) when a deflection was given."""

    def __init__(self, folder, with_mesh):
        with open(os.path.join(folder, "model.json")) as f:
            self.data = json.load(f)
        with open(os.path.join(folder, "report.json")) as f:
            report = json.load(f)
        self.faces = int(report["faces"])
        self.trimmed_faces = int(report["trimmed_faces"])
        self.format = report["format"]
        self.repaired_pcurves = int(report.get("repaired_pcurves", 0))
        self.skipped = [(int(face), str(reason)) for face, reason in report["skipped"]]
        self.split_faces = int(report.get("split_faces", 0))
        self.split_notes = [str(n) for n in report.get("split_notes", [])]
        with open(os.path.join(folder, "shape.brep"), "rb") as f:
            self.brep = f.read()
        self.mesh = read_mesh(os.path.join(folder, "mesh.bin")) if with_mesh else None
        self._model = None

    @property
    def model(self):
        """The native Model (built on first use)."""
        if self._model is None:
            from . import model_store
            self._model = model_store.model_from_data(self.data)
        return self._model


def read_mesh(path):
    """A mesh.bin of read-cad or mesh-brep as arrays (its layout: writeMeshBin in native/cli/main.cpp)."""
    raw = np.fromfile(path, dtype=np.uint8)
    if raw.size < 24 or bytes(raw[:8]) != b"NAMESH1\0":
        raise CadReadError(f"{path}: not a mesh written by read-cad")
    nv, nt = (int(x) for x in raw[8:24].view(np.int64))
    sizes = [nv * 24, nv * 16, nv * 4, nt * 12, nt * 4]
    if raw.size != 24 + sum(sizes):
        raise CadReadError(f"{path}: expected {24 + sum(sizes)} bytes for {nv} vertices and {nt} triangles, found {raw.size}")
    out, at = {}, 24
    for key, size, dtype, shape in (("positions", sizes[0], np.float64, (nv, 3)), ("parameters", sizes[1], np.float64, (nv, 2)),
                                    ("vertex_patch", sizes[2], np.int32, (nv,)), ("triangles", sizes[3], np.int32, (nt, 3)),
                                    ("triangle_patch", sizes[4], np.int32, (nt,))):
        out[key] = raw[at:at + size].view(dtype).reshape(shape).copy()
        at += size
    return out


def _stop_if(name, start, timeout, cancelled):
    """CadReadError when the read was cancelled or has run past its time limit."""
    if cancelled is not None and cancelled():
        raise CadReadError(f"{name}: reading cancelled")
    if timeout and time.monotonic() - start > timeout:
        raise CadReadError(f"{name}: the reader took longer than {timeout:g} s and was stopped")


class _Server:
    """The reader kept running (``nurbs-atlas serve``, native/cli/serve.h): it loads Open
    CASCADE once, and each read's work runs in a child of it, so a read costs no process
    start. Killed with every request it was running when one is cancelled or overruns its
    time limit (its own session, so the whole group goes); started again for the next."""

    def __init__(self):
        self.process = None
        self.command = None
        self.lock = threading.Lock()

    def start(self, command):
        if self.process is not None and self.process.poll() is None and self.command == command:
            return self.process
        self.stop()
        self.command = command
        self.process = subprocess.Popen(command + ["serve"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        stderr=subprocess.DEVNULL, start_new_session=True)
        return self.process

    def stop(self):
        if self.process is None:
            return
        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.process.wait()
        for f in (self.process.stdin, self.process.stdout):
            f.close()
        self.process = None

    def request(self, command, arguments, name, timeout, cancelled, poll):
        """(exit code or −signal, stderr text) of one request; None when the server could not
        take it (it died): the caller then runs the request in a process of its own."""
        with self.lock:
            try:
                process = self.start(command)
                process.stdin.write(("\t".join(arguments) + "\n").encode())
                process.stdin.flush()
            except OSError:
                self.stop()
                return None
            out = process.stdout.fileno()
            data = b""
            start = time.monotonic()
            try:
                while True:
                    head, _, rest = data.partition(b"\n")
                    if _:
                        code, sig, length = (int(x) for x in head.split())
                        if len(rest) >= length:
                            return (-sig if sig else code), rest[:length].decode("utf-8", "replace")
                    ready, _, _ = select.select([out], [], [], poll)
                    if ready:
                        chunk = os.read(out, 65536)
                        if not chunk:
                            self.stop()
                            return None
                        data += chunk
                    _stop_if(name, start, timeout, cancelled)
            except BaseException:
                self.stop()
                raise


_server = _Server()


def warm_up():
    """Starts the reader in the background, so that the first import does not wait for it."""
    try:
        with _server.lock:
            _server.start([reader_command()])
    except (CadReadError, OSError):
        pass  # the first read reports it


def shut_down():
    with _server.lock:
        _server.stop()


atexit.register(shut_down)


def _run_alone(argv, name, timeout, cancelled, poll):
    """(exit code or −signal, stderr text) of the reader run as a process of its own. Waits on
    the child's stderr pipe, which closes when it exits, so the end is seen at once."""
    child = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    chunks = []
    start = time.monotonic()
    try:
        while True:
            ready, _, _ = select.select([child.stderr], [], [], poll)
            if ready:
                data = os.read(child.stderr.fileno(), 65536)
                if not data:
                    break  # the child has exited (or closed its stderr): wait for it below
                chunks.append(data)
            _stop_if(name, start, timeout, cancelled)
        code = child.wait()
    except BaseException:
        child.kill()
        child.wait()
        raise
    finally:
        child.stderr.close()
    return code, b"".join(chunks).decode("utf-8", "replace")


def _run(argv, name, timeout, cancelled, poll):
    """Runs the reader with `argv` (the program, then its arguments): through the server when
    the program is the add-on's reader and the arguments fit its protocol, else as a process
    of its own; CadReadError unless it ends well."""
    answer = None
    try:
        own = argv[0] == reader_command()
    except CadReadError:
        own = False
    if own and not any("\t" in a or "\n" in a for a in argv):
        answer = _server.request(argv[:1], argv[1:], name, timeout, cancelled, poll)
    if answer is None:
        answer = _run_alone(argv, name, timeout, cancelled, poll)
    code, message = answer
    message = message.strip()
    if code < 0:
        raise CadReadError(f"{name}: the reader crashed ({signal.Signals(-code).name}): the file is probably damaged")
    if code != 0:
        lines = [line.removeprefix("nurbs-atlas: ") for line in message.splitlines()]
        lines = [line for line in lines if line.strip() and line.strip() != "invalid input:"]
        text = "; ".join(lines) if lines else f"the reader failed (exit code {code})"
        raise CadReadError(text if name in text else f"{name}: {text}")


def read_cad(path, deflection=None, timeout=DEFAULT_TIMEOUT, cancelled=None, command=None, poll=0.05):
    """Reads `path` in a child process (and meshes it at the relative `deflection`, if given).

    `cancelled()` is asked every `poll` seconds; when it says yes the child is killed and
    CadReadError("... cancelled") raised. `command` replaces the reader program (tests).
    Raises CadReadError when the child fails, crashes, takes longer than `timeout` seconds or
    is cancelled; its message names the file."""
    name = os.path.basename(path)
    if not os.path.isfile(path):
        raise CadReadError(f"{name}: expected an existing CAD file, found no such file ({path})")
    folder = tempfile.mkdtemp(prefix="nurbs_atlas_cad_")
    try:
        argv = list(command) if command else [reader_command()]
        argv += ["read-cad", path, "--out", folder, "--timeout", "0"]  # the time limit is kept here
        if deflection is not None:
            argv += ["--deflection", repr(float(deflection))]
        _run(argv, name, timeout, cancelled, poll)
        try:
            return CadRead(folder, deflection is not None)
        except (OSError, ValueError, KeyError) as exc:
            raise CadReadError(f"{name}: the reader's output is incomplete: {exc}") from exc
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def mesh_brep(brep, model_data, deflection, name="CAD object", timeout=DEFAULT_TIMEOUT, cancelled=None, poll=0.05):
    """Open CASCADE's mesh of a shape kept as read_cad's `brep` (bytes), with positions from
    `model_data` (model_store data of the patches whose source ids are the shape's faces,
    scaled as the host holds them), in a child process: a dict of arrays as read_mesh's.
    `name` names the object in errors."""
    folder = tempfile.mkdtemp(prefix="nurbs_atlas_mesh_")
    try:
        shape, model = os.path.join(folder, "shape.brep"), os.path.join(folder, "model.json")
        with open(shape, "wb") as f:
            f.write(brep)
        with open(model, "w") as f:
            json.dump(model_data, f)
        _run([reader_command(), "mesh-brep", shape, "--model", model, "--out", folder, "--timeout", "0",
              "--deflection", repr(float(deflection))], name, timeout, cancelled, poll)
        return read_mesh(os.path.join(folder, "mesh.bin"))
    finally:
        shutil.rmtree(folder, ignore_errors=True)
