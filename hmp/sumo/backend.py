"""The two ways hmp talks to SUMO (DESIGN §3): libsumo in this process, or TraCI to a SUMO process.

Both expose the same module-level API (``vehicle.moveToXY``, ``simulationStep``, ``load``, ``close``,
...): the libsumo module itself, or a ``traci.connection.Connection`` of one SUMO process. A session
binds one of them once (``SumoSession.sim``) and the bridge calls it without knowing which it is.

- **libsumo** (the default) runs SUMO inside this process, one simulation per process. It is the fast
  one: a command is a function call.
- **TraCI** runs one ``sumo`` process per session and sends every command over a local TCP socket, so
  any number of sessions live in one process (vector envs, an evaluation env beside a training env).
  TraCI sends doubles as 8 bytes, so the same seeds give bit-identical episodes (tested). The cost is a
  socket round trip per command (``hmp bench env --backend traci``).

Start-up without port collisions (SMARTS issues #1759, #2139; ``sumolib``'s free-port helper races, since
the port it returns is free only until someone binds it): :meth:`TraciLink.start` holds a file lock
shared by every hmp process of this user (:data:`START_LOCK`) from picking the port until its own SUMO
has answered, so two hmp starts never pick the same port at once. SUMO stops listening once it has
accepted its client, so a later pick of the same port reaches a new listener only. Against programs that
do not take the lock, each attempt checks that the SUMO that answered is its own (each process gets a
unique ``--error-log`` path, read back with ``simulation.getOption``) and retries with a new port when
its SUMO died of a socket error (port taken) or another one answered, :data:`START_ATTEMPTS` times; a
SUMO that exits for another reason (a bad option or file) is reported at once, with its last error.

A SUMO process never outlives its session: :meth:`TraciLink.close` ends it (TraCI's close, then a
kill after :data:`CLOSE_TIMEOUT_S`), a ``weakref.finalize`` does the same when the session is garbage
collected or the interpreter exits, and SUMO quits by itself when its client's socket closes (a
killed interpreter). A forked child does not close its parent's SUMO.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
import warnings
import weakref
from pathlib import Path
from typing import Sequence

import filelock
import sumolib
import traci
from sumolib.miscutils import getFreeSocketPort

BACKENDS = ("libsumo", "traci")
DEFAULT_BACKEND = "libsumo"
TRACI_ERRORS = (traci.TraCIException, traci.FatalTraCIError, OSError)
START_ATTEMPTS = 5  # new port each time
CONNECT_TIMEOUT_S = 30.0  # per attempt: SUMO loads the network before it opens its port
LOCK_TIMEOUT_S = 300.0  # longer than one start's worst case (START_ATTEMPTS x CONNECT_TIMEOUT_S)
CLOSE_TIMEOUT_S = 10.0
START_LOCK = Path(tempfile.gettempdir()) / f"hmp-traci-start-{os.getuid() if hasattr(os, 'getuid') else 0}.lock"
FALLBACK_WARNING = (
    "hmp: a libsumo simulation already runs in this process (libsumo allows one), so this environment runs "
    "SUMO through TraCI instead: the same episodes, bit for bit, but a socket round trip per command, "
    "several times fewer env steps/s (`hmp bench env --backend traci` prints both). Pass "
    "sumo_backend=\"traci\" to choose it and silence this warning, or run each env in its own process "
    "(e.g. SB3's SubprocVecEnv) to keep libsumo's speed.")

_warned = False


def check_backend(name: str) -> str:
    """``name`` if it is a backend hmp has, else ValueError naming the choices."""
    if name not in BACKENDS:
        raise ValueError(f"sumo_backend {name!r}: choose one of {list(BACKENDS)}")
    return name


def warn_fallback() -> None:
    """The one-time warning of an env that takes TraCI because libsumo is taken."""
    global _warned
    if not _warned:
        _warned = True
        warnings.warn(FALLBACK_WARNING, RuntimeWarning, stacklevel=2)


class TraciStartError(RuntimeError):
    """SUMO did not start or did not answer on its TraCI port (every attempt failed)."""


class TraciLink:
    """One ``sumo`` process and the TraCI connection to it (``conn``: the API object)."""

    def __init__(self, conn, proc: subprocess.Popen, workdir: str) -> None:
        self.conn, self.proc, self.workdir = conn, proc, workdir
        self._finalizer = weakref.finalize(self, _shutdown, conn, proc, workdir, os.getpid())

    @property
    def pid(self) -> int:
        return self.proc.pid

    @classmethod
    def start(cls, sumo_args: Sequence[str], binary: str | None = None) -> "TraciLink":
        """Start ``sumo`` with ``sumo_args`` (plus its port and error log) and connect to it."""
        binary = binary or sumolib.checkBinary("sumo")
        workdir = tempfile.mkdtemp(prefix="hmp-traci-")
        token = os.path.join(workdir, "sumo-errors.log")  # unique: proves which SUMO answered
        stderr = os.path.join(workdir, "sumo-stderr.log")  # SUMO's messages (the reason it did not start)
        why = "no attempt made"
        try:
            with filelock.FileLock(str(START_LOCK), timeout=LOCK_TIMEOUT_S):
                for _ in range(START_ATTEMPTS):
                    port = getFreeSocketPort()
                    try:
                        with open(stderr, "wb") as err:  # this attempt's messages only
                            proc = subprocess.Popen([binary, *sumo_args, "--remote-port", str(port), "--error-log",
                                                     token], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                                    stderr=err, start_new_session=True)
                    except OSError as exc:
                        why = f"cannot run {binary}: {exc}"
                        break
                    conn = None
                    try:
                        conn, why, again = _connect(port, proc, token, stderr)
                    finally:
                        if conn is None:  # this attempt failed, or was interrupted: its SUMO goes
                            _kill(proc)
                    if conn is not None:
                        return cls(conn, proc, workdir)
                    if not again:
                        break
        except filelock.Timeout:
            why = f"another hmp process held {START_LOCK} for {LOCK_TIMEOUT_S:.0f} s"
        except BaseException:
            shutil.rmtree(workdir, ignore_errors=True)
            raise
        shutil.rmtree(workdir, ignore_errors=True)
        raise TraciStartError(why)

    def close(self) -> None:
        """Close the connection and end the SUMO process (idempotent)."""
        self._finalizer()

    @property
    def closed(self) -> bool:
        return not self._finalizer.alive


def _connect(port: int, proc: subprocess.Popen, token: str, stderr: str):
    """(connection, "", False) to ``proc``'s SUMO on ``port``, or (None, why, whether a new port may help)."""
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    while time.monotonic() < deadline:
        if proc.poll() is not None:  # a taken port is worth another try, a bad option or file is not
            errors = _errors(stderr)
            return None, f"sumo exited with code {proc.returncode}{errors}", "socket" in errors.lower() or not errors
        try:
            conn = traci.connect(port, numRetries=0, proc=proc)  # numRetries=0: quiet, one try
        except TRACI_ERRORS:
            time.sleep(0.01)
            continue
        try:
            mine = conn.simulation.getOption("error-log") == token
        except TRACI_ERRORS:
            mine = False
        if mine:
            return conn, "", False
        try:  # another program's SUMO took this port and accepted us: let it go, try a new port
            conn.close(wait=False)
        except TRACI_ERRORS:
            pass
        return None, f"another SUMO answered on port {port}", True
    return None, f"sumo did not open its TraCI port within {CONNECT_TIMEOUT_S:.0f} s", True


def _errors(path: str) -> str:
    """": <SUMO's error lines, joined>" from its messages in ``path``, or ""."""
    try:
        lines = [ln.strip() for ln in Path(path).read_text(errors="replace").splitlines()]
    except OSError:
        return ""
    errors = [ln.removeprefix("Error: ") for ln in lines if ln.startswith("Error")]
    return f": {'; '.join(errors)}" if errors else ""


def _kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
    proc.wait()


def _end(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            proc.wait(timeout=CLOSE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _shutdown(conn, proc: subprocess.Popen, workdir: str, owner_pid: int) -> None:
    """TraCI close, then wait for (at worst kill) the SUMO process; nothing in a forked child."""
    if os.getpid() != owner_pid:
        return
    try:
        conn.close(wait=False)
    except Exception:  # noqa: BLE001 (SUMO already gone: a broken socket, whatever its error class)
        pass
    _end(proc)
    shutil.rmtree(workdir, ignore_errors=True)


__all__ = ["BACKENDS", "DEFAULT_BACKEND", "FALLBACK_WARNING", "START_LOCK", "TRACI_ERRORS", "TraciLink",
           "TraciStartError", "check_backend", "warn_fallback"]
