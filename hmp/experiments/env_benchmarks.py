"""Benchmarks of the environment alone (``hmp bench env|calibrate|soak``; quoted in the README and
docs/benchmarks.md with their command): env throughput, the scenario's calibration by the reference
drivers, memory over many resets. Torch-free; the learners' benchmarks are
:mod:`hmp.experiments.learner_benchmarks`."""

from __future__ import annotations

import os
import time

import numpy as np

from hmp.env import IntersectionEnv
from hmp.reference import BlindCruise, BlindCruiseConfig, PrivilegedYield


def env_throughput(steps: int = 50_000, seed: int = 0, presence: float = 1.0, background: str | None = None,
                   backend: str = "libsumo") -> dict:
    """Env steps/s with uniform random actions, all subtasks present, resets included, one process;
    ``background``: a density of SUMO's own traffic (its warm-up is part of each reset); ``backend``: the
    SUMO backend (``hmp.sumo.backend``; the one that ran is ``backend`` in the result)."""
    env = IntersectionEnv(presence=presence, background=background, sumo_backend=backend)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (steps, 1)).astype(np.float32)
    env.reset(seed=seed)
    ran = env.bridge.session.active_backend
    episodes, n_background = 0, 0
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
            episodes += 1
        if env.bridge.background is not None:
            n_background += len(env.bridge.background.ids)
    dt = time.perf_counter() - t0
    env.close()
    return {"steps": steps, "episodes": episodes, "seconds": dt, "steps_per_s": steps / dt,
            "background": env.background, "mean_background_vehicles": n_background / steps, "backend": ran}


CALIBRATION_SEED0 = 7_000_000  # calibration episodes' seeds: apart from every run's epoch seeds


def _drive(env, agent, seed: int) -> tuple[dict, float, float]:
    """One greedy episode; (last info, return, mean speed)."""
    obs, info = env.reset(seed=seed)
    ret, speed, steps = 0.0, 0.0, 0
    while True:
        obs, r, term, trunc, info = env.step(agent.act(obs, explore=False))
        ret, speed, steps = ret + r, speed + info["speed_mps"], steps + 1
        if term or trunc:
            return info, ret, speed / steps


def scenario_calibration(episodes: int = 400, speeds=(2.0, 3.0, 4.0, 5.0), scenario=None, presence: float = 0.5,
                         seed0: int = CALIBRATION_SEED0) -> list[dict]:
    """The reference drivers on the test-stage setting (each subtask present w.p. ``presence``), the same
    ``episodes`` seeds each: a blind cruise at each of ``speeds`` and the privileged yielding rule.

    Per driver: goal, collision and time-out rates, mean speed and return, and per subtask the
    *conflict rate*: among the episodes in which its vehicle moved and the host met it (no collision with
    an earlier subtask's vehicle first), the share in which the host collided with it."""
    env = IntersectionEnv(scenario=scenario, presence=presence)
    names = list(env.subtask_names)
    drivers = [(f"blind {v:g} m/s", BlindCruise(BlindCruiseConfig(speed_mps=float(v)))) for v in speeds]
    drivers.append(("privileged yielding", PrivilegedYield(env)))
    out = []
    try:
        for label, agent in drivers:
            infos, rets, spd = [], [], []
            t0 = time.perf_counter()
            for ep in range(episodes):
                info, ret, v = _drive(env, agent, seed0 + ep)
                infos.append(info)
                rets.append(ret)
                spd.append(v)
            row = {"driver": label, "episodes": episodes, "seconds": time.perf_counter() - t0,
                   "goal": float(np.mean([i["goal"] for i in infos])),
                   "collision": float(np.mean([i["collision"] for i in infos])),
                   "timeout": float(np.mean([not i["goal"] and not i["collision"] for i in infos])),
                   "no_moving_vehicle": float(np.mean([not any(i[f"subtask_{n}_moved"] for n in names) for i in infos])),
                   "mean_speed_mps": float(np.mean(spd)), "mean_return": float(np.mean(rets))}
            for k, n in enumerate(names):
                earlier = set(names[:k])
                met = [i for i in infos if i[f"subtask_{n}_moved"] and not (i["collision"] and i["collided_with"] in earlier)]
                row[f"{n}_met"] = len(met)
                row[f"{n}_conflict"] = float(np.mean([i["collided_with"] == n for i in met])) if met else float("nan")
            out.append(row)
    finally:
        env.close()
    return out


CALIBRATION_TARGETS = {"blind_goal_max": 0.60, "blind5_conflict_min": 0.50, "blind3_conflict_min": 0.40,
                       "privileged_goal_min": 0.95, "privileged_speed_min_mps": 4.0}


def calibration_checks(rows: list[dict], targets: dict = CALIBRATION_TARGETS) -> list[tuple[str, bool]]:
    """The targets scenario v1 is calibrated to (issue 10), checked on :func:`scenario_calibration`'s rows."""
    by = {r["driver"]: r for r in rows}
    names = [k[:-len("_conflict")] for k in rows[0] if k.endswith("_conflict")]
    out = []
    for r in rows:
        if r["driver"].startswith("blind"):
            out.append((f"{r['driver']}: goal {100 * r['goal']:.0f}% <= {100 * targets['blind_goal_max']:.0f}%",
                        r["goal"] <= targets["blind_goal_max"]))
    for speed, key in (("5", "blind5_conflict_min"), ("3", "blind3_conflict_min")):
        r = by.get(f"blind {speed} m/s")
        if r is not None:
            for n in names:
                out.append((f"blind {speed} m/s: {n} conflict {100 * r[n + '_conflict']:.0f}% >= "
                            f"{100 * targets[key]:.0f}%", r[n + "_conflict"] >= targets[key]))
    p = by["privileged yielding"]
    out.append((f"privileged yielding: goal {100 * p['goal']:.1f}% >= {100 * targets['privileged_goal_min']:.0f}% at "
                f"{p['mean_speed_mps']:.2f} m/s >= {targets['privileged_speed_min_mps']:.1f} m/s",
                p["goal"] >= targets["privileged_goal_min"] and p["mean_speed_mps"] >= targets["privileged_speed_min_mps"]))
    return out


def rss_mb() -> float:
    """This process's resident set size in MB (Linux /proc; elsewhere the peak from getrusage)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def reset_soak(resets: int = 10_000, warmup: int = 500, steps_per_reset: int = 3, seed: int = 0,
               background: str | None = None) -> dict:
    """Memory growth over many resets (each followed by a few random steps), every subtask present and
    moving, after ``warmup`` resets: an episode must leave nothing behind (issue: determinism). With
    ``background`` also whether one episode (every vehicle's pose for 100 steps of a 5 m/s host) is the
    same after all those resets as before them (``same_traffic``)."""
    env = IntersectionEnv(presence=1.0, move_probability=1.0, background=background)
    rng = np.random.default_rng(seed)

    def run(n: int, first: int) -> None:
        for k in range(n):
            env.reset(seed=first + k)
            for _ in range(steps_per_reset):
                env.step(rng.uniform(-1.0, 1.0, 1).astype(np.float32))

    def traffic() -> list:
        obs, _ = env.reset(seed=seed + 12345)
        out = []
        for _ in range(100):
            obs, _, term, trunc, _ = env.step([float(np.clip((5.0 - obs[3]) / 0.5, -1.0, 1.0))])
            out.append(sorted((p["vid"], p["x_m"], p["y_m"], p["v_mps"]) for p in env.vehicle_poses()))
            if term or trunc:
                break
        return out

    try:
        first = traffic() if background else None
        run(warmup, seed * 10**7)
        before = rss_mb()
        t0 = time.perf_counter()
        run(resets, seed * 10**7 + warmup)
        seconds = time.perf_counter() - t0
        after = rss_mb()
        same = None if first is None else traffic() == first
    finally:
        env.close()
    return {"resets": resets, "warmup": warmup, "rss_before_mb": before, "rss_after_mb": after,
            "growth_mb": after - before, "seconds": seconds, "background": env.background, "same_traffic": same}


