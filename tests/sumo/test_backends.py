"""libsumo and TraCI give the same episodes, bit for bit: for fixed seeds every SUMO command hmp sends
(name and arguments) and every answer, and the env's observations, rewards, flags and ``info``, without
background traffic and with light and dense. A recorder between the bridge and the backend logs the
commands; one differing argument or answer fails the comparison (tested on a log changed by one ulp)."""

import math

import numpy as np
import pytest

from hmp.env import EnvConfig, IntersectionEnv
from hmp.sumo import SumoSession

DOMAINS = ("vehicle", "simulation", "route")


def _plain(x):
    """An answer as plain data: libsumo and TraCI return different classes for a collision."""
    if isinstance(x, (list, tuple)):
        return tuple(_plain(v) for v in x)
    if hasattr(x, "collider"):
        return tuple(getattr(x, k) for k in ("collider", "victim", "colliderType", "victimType", "colliderSpeed",
                                             "victimSpeed", "type", "lane", "pos"))
    return x


class Recorder:
    """Stands in for ``SumoSession.sim``: forwards every call and logs (command, args, kwargs, answer)."""

    def __init__(self, target, log, prefix=""):
        self._target, self._log, self._prefix = target, log, prefix

    def __getattr__(self, name):
        attr = getattr(self._target, name)
        if name in DOMAINS:
            return Recorder(attr, self._log, f"{name}.")

        def call(*args, **kwargs):
            out = attr(*args, **kwargs)
            if name == "simulationStep" and out == []:
                out = None  # TraCI answers the step with its subscription results (hmp has none), libsumo None
            self._log.append((self._prefix + name, _plain(args), tuple(sorted(kwargs.items())), _plain(out)))
            return out

        return call


def _record(env, log):
    """Wrap the session's API in a recorder each time it starts SUMO (a reload keeps the recorder)."""
    session = env.bridge.session
    start = session.start

    def recorded_start(seed=0):
        fresh = not session.running
        start(seed)
        if fresh:
            session.sim = Recorder(session.sim, log)

    session.start = recorded_start


def _policy(obs, rng):
    """A noisy 5 m/s cruise: collisions, goals and time-outs all occur."""
    return np.array([np.clip((5.0 - obs[3]) / 0.5 + rng.normal(0.0, 0.5), -1.0, 1.0)], dtype=np.float32)


def _episodes(backend, background, seeds, max_steps):
    log, steps = [], []
    env = IntersectionEnv(presence=0.5, move_probability=0.7, background=background, sumo_backend=backend,
                          config=EnvConfig(max_steps=max_steps))
    _record(env, log)
    try:
        for seed in seeds:
            rng = np.random.default_rng(seed)
            obs, info = env.reset(seed=seed)
            assert env.bridge.session.active_backend == backend
            steps.append((obs.tobytes(), info))
            done = False
            while not done:
                obs, r, term, trunc, info = env.step(_policy(obs, rng))
                steps.append((obs.tobytes(), r, term, trunc, info))
                done = term or trunc
            if env.bridge.session.route_file is not None:  # each env writes its own copy
                steps.append(env.bridge.session.route_file.read_text())
            poses = env.vehicle_poses()
            steps.append(poses)
            steps.append(env.bridge.background_lanes([p["vid"] for p in poses if p["role"] == "background"]))
            steps.append(env.bridge.sumo_poses())
        route_dir = env.bridge._route_dir
    finally:
        env.close()
    if route_dir is not None:  # the background route file's folder: a temporary one per env
        log = [(c, tuple(tuple(a.replace(route_dir, "ROUTES") for a in arg) for arg in args), kw, out)
               if c == "load" else (c, args, kw, out) for c, args, kw, out in log]
    return log, steps


def first_difference(a, b):
    """Index of the first entry where two logs differ (None: equal); a shorter log differs at its end."""
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return i
    return None if len(a) == len(b) else min(len(a), len(b))


@pytest.fixture
def libsumo_free():
    assert SumoSession._live is None, "a test before this one left a libsumo session open"


@pytest.mark.parametrize("background, seeds, max_steps", [(None, (0, 1), 400), ("light", (3, 4), 100),
                                                          ("dense", (5, 6), 120)])
def test_libsumo_and_traci_agree_bit_for_bit(libsumo_free, background, seeds, max_steps):
    log_l, steps_l = _episodes("libsumo", background, seeds, max_steps)
    log_t, steps_t = _episodes("traci", background, seeds, max_steps)
    i = first_difference(log_l, log_t)
    assert i is None, f"command {i} differs: libsumo {log_l[i] if i < len(log_l) else '-'} " \
                      f"against TraCI {log_t[i] if i < len(log_t) else '-'}"
    j = first_difference(steps_l, steps_t)
    assert j is None, f"step record {j} differs"
    names = {c for c, *_ in log_l}
    assert {"vehicle.moveToXY", "simulationStep", "load", "simulation.getCollisions"} <= names
    if background:
        assert {"vehicle.getPosition", "vehicle.getAngle", "vehicle.getNextLinks"} <= names
    ends = [s[4] for s in steps_l if isinstance(s, tuple) and len(s) == 5 and (s[2] or s[3])]
    assert len(ends) == len(seeds)
    if background is None:  # seed 0 ends in a collision, seed 1 at the goal
        assert [(e["collision"], e["goal"]) for e in ends] == [(True, False), (False, True)]


def test_the_comparison_sees_one_ulp_in_one_command(libsumo_free):
    log, _ = _episodes("libsumo", None, (0,), 30)
    moves = [i for i, (c, *_) in enumerate(log) if c == "vehicle.moveToXY"]
    k = moves[len(moves) // 2]
    name, args, kwargs, out = log[k]
    changed = list(log)
    changed[k] = (name, (*args[:3], math.nextafter(args[3], math.inf), *args[4:]), kwargs, out)
    assert first_difference(log, list(log)) is None
    assert first_difference(log, changed) == k
    assert first_difference(log, log[:-1]) == len(log) - 1


def test_bench_env_prints_both_backends_and_refuses_an_unknown_one(libsumo_free):
    from typer.testing import CliRunner

    from cli_helpers import one_error_line
    from hmp.cli import app

    cli = CliRunner()
    one_error_line(cli.invoke(app, ["bench", "env", "--backend", "libtraci"]), "--backend 'libtraci'", "traci")
    out = cli.invoke(app, ["bench", "env", "--steps", "200", "--backend", "traci"])
    assert out.exit_code == 0, out.output
    lines = [ln for ln in out.output.splitlines() if ln.startswith("env throughput")]
    assert [ln.split()[2] for ln in lines] == ["libsumo", "traci"] and "machine:" in out.output
    with pytest.raises(ValueError, match="sumo_backend 'TraCI'"):
        IntersectionEnv(sumo_backend="TraCI")
