"""TraCI start-up and shutdown (hmp.sumo.backend): 8 processes with 2 TraCI envs each, started at the same
moment, all run (no port collision); no SUMO process outlives its env, whether the env is closed,
garbage collected or left to the interpreter's exit. Every child runs under a timeout and is killed,
with any SUMO it started, if it overruns."""

import gc
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from hmp.env import IntersectionEnv
from hmp.sumo import SumoError

REPO = Path(__file__).resolve().parents[2]
PROCESSES, ENVS_PER_PROCESS, TIMEOUT_S = 8, 2, 120

CHILD = textwrap.dedent("""
    import atexit, json, sys, time, weakref
    from pathlib import Path

    folder, close = Path(sys.argv[1]), sys.argv[2] == "close"
    pids = []

    def gone():  # the SUMO processes that still exist (a zombie too: nobody waited for it)
        print(json.dumps({"still_there": [p for p in pids if Path(f"/proc/{p}").exists()]}), flush=True)

    if not close:  # registered before the finalizers' exit hook, so it runs after it (last in, first out)
        assert not weakref.finalize._registered_with_atexit
        atexit.register(gone)
    from hmp.env import IntersectionEnv

    envs = [IntersectionEnv(presence=1.0, sumo_backend="traci") for _ in range(ENVS)]
    (folder / f"ready-{sys.argv[3]}").touch()
    while not (folder / "go").exists():  # all children start their SUMOs at the same moment
        time.sleep(0.002)
    for k, env in enumerate(envs):
        env.reset(seed=k)
    pids += [env.bridge.session.sumo_pid for env in envs]
    print(json.dumps({"pids": pids}), flush=True)
    for _ in range(20):
        for env in envs:
            env.step([0.5])
    if close:
        for env in envs:
            env.close()
        gone()
""").replace("ENVS", str(ENVS_PER_PROCESS))


def _running_sumo(pid: int) -> bool:
    """Whether ``pid`` is a live (not zombie) sumo process."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    comm, state = stat[stat.index("(") + 1:stat.rindex(")")], stat[stat.rindex(")") + 2]
    return comm == "sumo" and state not in "ZX"


def _sumo_children(ppids: set[int]) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            fields = stat[stat.rindex(")") + 2:].split()
            if int(fields[1]) in ppids and _running_sumo(int(d.name)):
                out.append(int(d.name))
    return out


def _report(out: str) -> dict:
    merged = {}
    for line in out.splitlines():
        if line.startswith("{"):
            merged.update(json.loads(line))
    return merged


def test_8_processes_start_2_traci_envs_each_at_once_and_leave_no_sumo(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    modes = ["close" if i % 2 == 0 else "exit" for i in range(PROCESSES)]  # half close, half just exit
    children = [subprocess.Popen([sys.executable, "-c", CHILD, str(tmp_path), mode, str(i)], cwd=REPO, env=env,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
                for i, mode in enumerate(modes)]
    deadline = time.monotonic() + TIMEOUT_S
    outs = []
    try:
        while len(list(tmp_path.glob("ready-*"))) < PROCESSES:
            assert time.monotonic() < deadline, "the children did not get ready in time"
            assert all(c.poll() is None for c in children), [c.communicate()[1][-2000:] for c in children
                                                              if c.poll() is not None]
            time.sleep(0.02)
        (tmp_path / "go").touch()
        for c in children:
            outs.append(c.communicate(timeout=max(1.0, deadline - time.monotonic())))
    finally:
        running = [c for c in children if c.poll() is None]
        strays = _sumo_children({c.pid for c in running})
        for c in running:
            os.killpg(c.pid, signal.SIGKILL)
            c.wait()
        for pid in strays:
            os.kill(pid, signal.SIGKILL)
    for c, (out, err) in zip(children, outs):
        assert c.returncode == 0, err[-3000:]
    reports = [_report(out) for out, _ in outs]
    pids = [p for r in reports for p in r["pids"]]
    assert len(set(pids)) == PROCESSES * ENVS_PER_PROCESS
    assert all(r["still_there"] == [] for r in reports), reports  # closed or finalized, and waited for
    assert not [p for p in pids if _running_sumo(p)]


def test_close_garbage_collection_and_a_dead_sumo_leave_nothing():
    env = IntersectionEnv(presence=1.0, sumo_backend="traci")
    env.reset(seed=0)
    pid = env.bridge.session.sumo_pid
    assert _running_sumo(pid)
    env.close()
    assert not Path(f"/proc/{pid}").exists() and env.bridge.session.sumo_pid is None
    env.close()  # twice is fine
    env.reset(seed=1)  # and it starts again
    pid = env.bridge.session.sumo_pid
    del env
    gc.collect()
    assert not Path(f"/proc/{pid}").exists()  # the finalizer closed and waited for it
    env = IntersectionEnv(presence=1.0, sumo_backend="traci")
    env.reset(seed=0)
    env.step([0.5])
    os.kill(env.bridge.session.sumo_pid, signal.SIGKILL)  # SUMO dies under a live env
    env.close()  # SUMO is gone already: close still cleans up
    assert env.bridge.session.sumo_pid is None and not env.bridge.session.running


def test_a_sumo_that_cannot_start_is_one_clear_error_after_one_attempt(monkeypatch):
    from hmp.sumo import backend

    started = []
    popen = subprocess.Popen

    def counting(*args, **kwargs):
        started.append(popen(*args, **kwargs))
        return started[-1]

    monkeypatch.setattr(backend.subprocess, "Popen", counting)
    env = IntersectionEnv(sumo_args=("--no-such-option", "1"), sumo_backend="traci")
    with pytest.raises(SumoError, match=r"could not start .*\(TraCI\).*'--no-such-option'"):
        env.reset(seed=0)
    assert len(started) == 1  # a bad option is not retried on another port
    assert started[0].returncode is not None and not env.bridge.session.running
    env.close()
