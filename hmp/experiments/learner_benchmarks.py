"""Benchmarks of the learners in the environment (``hmp bench learn|stage0|membership``; quoted in the
README and docs/benchmarks.md with their command): one env step + one update beside the bare update and
Stable-Baselines3, the stage-0 check, the MP library's membership test. The environment's own benchmarks
are :mod:`hmp.experiments.env_benchmarks`."""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import replace
from functools import partial
from pathlib import Path

import numpy as np
import torch

from hmp.baselines import FlatDDPG, FlatDDPGConfig, FlatTD3, FlatTD3Config
from hmp.env import IntersectionEnv
from hmp.rl import DDPGConfig, LearnSchedule, TD3Config
from hmp.rl.update_timing import ddpg_update_step, td3_update_step

from .methods import make_agent
from .policy_artefact import load_policy
from .rundir import eval_env
from .tensorboard_log import RunLog


def learning_step(steps: int = 2000, warmup: int = 1200, seed: int = 0, rounds: int = 5) -> dict:
    """Steps/s of one env step + one DDPG update (Table I nets, batch 64, one update per env step), beside
    (a) the bare DDPG update on the same networks, (b) Stable-Baselines3's DDPG with the same network
    sizes, batch size and update ratio on the same env, (tb) the hmp step with the run's TensorBoard
    logging (:class:`hmp.experiments.tensorboard_log.RunLog`, as the runner calls it: every step, and each
    episode's end), and (td3) one env step + one TD3 update (:class:`hmp.baselines.FlatTD3`, its own
    defaults but one update per env step) with (td3_bare) its bare update, all in this process on one
    thread. Beside each of hmp's four, the same with the pinned reference implementation of the update and
    of acting (``DDPG.update_reference``, autograd and ``Adam.step``; ``lean = False``): ``*_ref``, and
    ``lean_*`` the speed-ups of the lean path (:mod:`hmp.rl.lean`, bit-identical) over it.

    The contenders are timed in ``rounds`` interleaved blocks of ``steps // rounds`` (a, hmp, tb, b, a,
    ...), so a slow spell of the machine hits all of them; the figures are the medians over rounds, and
    the ratios are medians of the per-round ratios. ``per_round`` keeps every round's milliseconds.
    """
    torch.set_num_threads(1)
    block = max(1, steps // rounds)
    bare, bare_td3 = ddpg_update_step(seed=seed), td3_update_step(seed=seed)
    bare_ref, bare_td3_ref = ddpg_update_step(seed=seed, lean=False), td3_update_step(seed=seed, lean=False)
    env = IntersectionEnv(presence=1.0)
    agent, td3_agent, agent_ref, td3_ref = _bench_learners(env, warmup, seed)
    timed = {"bare": _repeat(bare), "bare_ref": _repeat(bare_ref), "hmp": partial(_learner_steps, env, agent),
             "hmp_ref": partial(_learner_steps, env, agent_ref), "td3_bare": _repeat(bare_td3),
             "td3_bare_ref": _repeat(bare_td3_ref), "td3": partial(_learner_steps, env, td3_agent),
             "td3_ref": partial(_learner_steps, env, td3_ref)}
    tb_dir = tempfile.TemporaryDirectory(prefix="hmp-bench-tb-")
    log = RunLog.open(Path(tb_dir.name), agent, resume=False)
    if log is not None:  # the tensorboard package is installed
        timed["tb"] = partial(_logged_steps, env, agent, log)
    env.reset(seed=seed)
    model = _sb3_ddpg(env, warmup, seed)
    if model is not None:  # the stable-baselines3 package is installed
        timed["sb3"] = partial(_sb3_steps, model)
    _warm_up(timed, model, warmup)
    per_round = _timed_rounds(timed, rounds, block)
    env.close()
    log_us = float("nan")
    if log is not None:
        log_us = _log_cost_us(log, agent.ddpg.update, agent.buffer, episode_steps=400)
        log.close()
    tb_dir.cleanup()
    return _learning_step_figures(per_round, rounds, block, log_us)


def _bench_learners(env, warmup: int, seed: int) -> tuple:
    """The four learners of :func:`learning_step`, learning from ``warmup // 2`` with one update per env step:
    hmp's DDPG and TD3 on the lean path, then each again on the pinned reference path."""
    every_step = LearnSchedule(train_every_steps=1, gradient_steps=1)
    cfg = FlatDDPGConfig(ddpg=replace(DDPGConfig(), learning_starts=warmup // 2), schedule=every_step)
    agent = FlatDDPG(env.observation_space.low, env.observation_space.high, cfg, seed=seed)
    td3_cfg = FlatTD3Config(td3=replace(TD3Config(), learning_starts=warmup // 2), schedule=every_step)
    td3_agent = FlatTD3(env.observation_space.low, env.observation_space.high, td3_cfg, seed=seed)
    agent_ref = FlatDDPG(env.observation_space.low, env.observation_space.high, cfg, seed=seed)
    agent_ref.ddpg.lean = False
    td3_ref = FlatTD3(env.observation_space.low, env.observation_space.high, td3_cfg, seed=seed)
    td3_ref.td3.lean = False
    return agent, td3_agent, agent_ref, td3_ref


def _learner_steps(env, learner, n: int) -> None:
    """``n`` env steps of ``learner``, each acting, stepping and observing (one update per step once it learns)."""
    obs = env.reset()[0]  # libsumo runs one simulation per process: every learner shares this env,
    for _ in range(n):    # and each block starts from a reset of its own
        a = learner.act(obs, explore=True)
        nxt, r, term, trunc, info = env.step(a)
        learner.observe(obs, a, r, nxt, term, trunc, info)
        obs = nxt if not (term or trunc) else env.reset()[0]


def _repeat(update):
    """A bare update as a contender: ``n`` calls of it."""
    def run(n: int) -> None:
        for _ in range(n):
            update()
    return run


def _logged_steps(env, agent, log, n: int) -> None:
    """``n`` env steps of ``agent`` with the run's TensorBoard logging, called as the runner calls it."""
    obs = env.reset()[0]
    ret, ep_steps, epoch = 0.0, 0, 0
    for _ in range(n):
        a = agent.act(obs, explore=True)
        log_driver = log.driver(agent)
        nxt, r, term, trunc, info = env.step(a)
        log.step(agent.observe(obs, a, r, nxt, term, trunc, info), log_driver)
        ret, ep_steps = ret + r, ep_steps + 1
        if term or trunc:
            log.episode_end(agent.end_episode())
            log.epoch({"return": ret, "goal": int(info["goal"]), "collision": int(info["collision"]),
                       "timeout": int(trunc), "mean_speed_mps": info["speed_mps"], "steps": ep_steps,
                       "epoch": epoch, "n_mps": 0}, "bench", epoch, 0, True)
            ret, ep_steps, epoch = 0.0, 0, epoch + 1
        obs = nxt if not (term or trunc) else env.reset()[0]


def _sb3_ddpg(env, warmup: int, seed: int):
    """Stable-Baselines3's DDPG with hmp's network sizes, batch size and update ratio on ``env``; None
    without the package."""
    try:
        from stable_baselines3 import DDPG as SB3DDPG

        return SB3DDPG("MlpPolicy", env, learning_starts=warmup // 2, batch_size=64, train_freq=1,
                       gradient_steps=1, buffer_size=100_000, policy_kwargs={"net_arch": [400, 300]}, seed=seed,
                       device="cpu", verbose=0)
    except ImportError:
        return None


def _sb3_steps(model, n: int) -> None:
    model._last_obs = model.env.reset()  # the shared env was stepped by hmp in between
    model.learn(total_timesteps=n, reset_num_timesteps=False)


def _warm_up(timed: dict, model, warmup: int) -> None:
    """Fill the replay memories past learning_starts and let every path run a while."""
    timed["bare"](warmup // 4)
    timed["hmp"](warmup)
    timed["td3_bare"](warmup // 4)
    timed["td3"](warmup)
    timed["bare_ref"](warmup // 4)
    timed["td3_bare_ref"](warmup // 4)
    timed["hmp_ref"](warmup)
    timed["td3_ref"](warmup)
    if "tb" in timed:
        timed["tb"](warmup // 4)
    if model is not None:
        model.learn(total_timesteps=warmup)


def _timed_rounds(timed: dict, rounds: int, block: int) -> dict[str, list[float]]:
    """Milliseconds per step of each contender in each of ``rounds`` rounds, a block of each in turn."""
    per_round: dict[str, list[float]] = {k: [] for k in timed}
    for _ in range(rounds):
        for name, run in timed.items():
            t0 = time.perf_counter()
            run(block)
            per_round[name].append((time.perf_counter() - t0) * 1e3 / block)
    return per_round


def _learning_step_figures(per_round: dict[str, list[float]], rounds: int, block: int, log_us: float) -> dict:
    """:func:`learning_step`'s figures: medians over the rounds, and ratios as medians of the per-round ratios."""
    ms = {k: np.asarray(v) for k, v in per_round.items()}
    out: dict = {"rounds": rounds, "block": block, "per_round": per_round}
    out["bare_update_ms"] = float(np.median(ms["bare"]))
    out["hmp_step_ms"] = float(np.median(ms["hmp"]))
    out["sb3_step_ms"] = float(np.median(ms["sb3"])) if "sb3" in ms else float("nan")
    out["bare_updates_per_s"] = 1e3 / out["bare_update_ms"]
    out["hmp_steps_per_s"] = 1e3 / out["hmp_step_ms"]
    out["sb3_steps_per_s"] = 1e3 / out["sb3_step_ms"]
    out["hmp_vs_bare"] = float(np.median(ms["bare"] / ms["hmp"]))  # share of the bare update's rate
    out["hmp_vs_sb3"] = float(np.median(ms["sb3"] / ms["hmp"])) if "sb3" in ms else float("nan")
    out["td3_step_ms"] = float(np.median(ms["td3"]))
    out["td3_bare_update_ms"] = float(np.median(ms["td3_bare"]))
    out["td3_vs_ddpg_step"] = float(np.median(ms["td3"] / ms["hmp"]))  # time of a TD3 step per DDPG step
    out["td3_vs_ddpg_update"] = float(np.median(ms["td3_bare"] / ms["bare"]))
    out["tb_step_ms"] = float(np.median(ms["tb"])) if "tb" in ms else float("nan")
    out["tb_slowdown"] = float(np.median(ms["tb"] / ms["hmp"]) - 1.0) if "tb" in ms else float("nan")
    for key, a, b in (("lean_update", "bare_ref", "bare"), ("lean_step", "hmp_ref", "hmp"),
                      ("lean_td3_update", "td3_bare_ref", "td3_bare"), ("lean_td3_step", "td3_ref", "td3")):
        out[key] = float(np.median(ms[a] / ms[b]))  # the reference's time per lean time, median of the rounds
    out["log_us_per_step"] = log_us
    out["log_share"] = log_us / (1e3 * out["hmp_step_ms"])
    return out


def _log_cost_us(log, update, buffer, episode_steps: int, n: int = 20_000) -> float:
    """Microseconds per env step that the run's TensorBoard logging itself costs: ``n`` calls of
    ``log.step`` with a real update's metrics (one update per step, every 100th written) and one
    ``log.epoch`` per ``episode_steps``, timed alone (the interleaved rounds are too noisy for a 2% cut)."""
    metrics = update(buffer.sample(64))
    row = {"return": 1.0, "goal": 1, "collision": 0, "timeout": 0, "mean_speed_mps": 5.0, "steps": episode_steps,
           "epoch": 0, "n_mps": 0}
    t0 = time.perf_counter()
    for i in range(1, n + 1):
        log.step(metrics, None)
        if i % episode_steps == 0:
            log.episode_end({"epsilon": 0.1})
            log.epoch(row, "bench", 1, 1, True)
    return (time.perf_counter() - t0) * 1e6 / n


def _learn_epochs(env, agent, n: int, seed0: int, progress=None) -> list[dict]:
    out = []
    for ep in range(n):
        obs, _ = env.reset(seed=seed0 + ep)
        while True:
            a = agent.act(obs, explore=True)
            nxt, r, term, trunc, info = env.step(a)
            agent.observe(obs, a, r, nxt, term, trunc, info)
            obs = nxt
            if term or trunc:
                break
        m = agent.end_episode()
        out.append(info)
        if progress:
            progress(ep, info, m)
    return out


def stage0_check(train_epochs: int = 80, eval_episodes: int = 20, seed: int = 0, method: str = "mps",
                 progress=None, then_epochs: int = 0) -> dict:
    """Stage 0 (empty road) for ``train_epochs`` learning epochs, then ``eval_episodes`` greedy ones.

    Returns the goal rate and mean speed of the greedy episodes, the number of MPs, whether the chain
    covers the start state, and the wall time (DESIGN §5; issue: "reaches the goal at about 5 m/s")."""
    torch.set_num_threads(1)
    env = IntersectionEnv(presence=0.0)
    agent = make_agent(method, env, seed)
    agent.set_stage("stage0_empty")
    t0 = time.perf_counter()
    train_goals = [i["goal"] for i in _learn_epochs(env, agent, train_epochs, 1000 * seed, progress)]
    train_s = time.perf_counter() - t0
    goals, speeds, steps = [], [], []
    for ep in range(eval_episodes):
        obs, _ = env.reset(seed=10_000 + ep)
        v = []
        while True:
            obs, r, term, trunc, info = env.step(agent.act(obs, explore=False))
            v.append(info["speed_mps"])
            if term or trunc:
                break
        agent.end_episode()
        goals.append(info["goal"])
        speeds.append(float(np.mean(v)))
        steps.append(info["step"])
    met = agent.metrics()
    manager = {}
    if then_epochs:  # the MP manager: unchanged stage first, then the lane-change subtask switched on
        before = agent.metrics()
        _learn_epochs(env, agent, then_epochs, 50_000 + 1000 * seed)
        unchanged = agent.metrics()
        env.set_stage({"lane_change": 1.0})
        agent.set_stage("stage1_lane_change")
        _learn_epochs(env, agent, then_epochs, 60_000 + 1000 * seed)
        switched = agent.metrics()
        manager = {"mps_after_stage0": before.get("n_mps", 0), "ddqn_after_stage0": before.get("ddqn_actions", 0),
                   "mps_after_unchanged": unchanged.get("n_mps", 0), "ddqn_after_unchanged": unchanged.get("ddqn_actions", 0),
                   "mps_after_lane_change": switched.get("n_mps", 0),
                   "ddqn_after_lane_change": switched.get("ddqn_actions", 0)}
    env.close()
    return {**manager, "train_epochs": train_epochs, "train_seconds": train_s, "train_goal_rate": float(np.mean(train_goals)),
            "eval_goal_rate": float(np.mean(goals)), "eval_mean_speed_mps": float(np.mean(speeds)),
            "eval_mean_steps": float(np.mean(steps)), "n_mps": met.get("n_mps", 0),
            "chain_complete": met.get("chain_complete", None)}


def mp_membership(run: str | Path, episodes: int = 6, rounds: int = 3) -> dict:
    """The MP library's per-step membership test (every initiation set at one state) in a finished MP
    run's policy, over the states of ``episodes`` greedy episodes on the run's evaluation setting: one
    :meth:`InitiationClassifier.decision_one` per MP against the library's one pass
    (:class:`~hmp.options.classifier.DecisionStack`), ``rounds`` times each, alternating; whether they
    agree on every state; and the whole acting step (policy + env) while collecting the states."""
    run = Path(run)
    if not (run / "config.json").is_file():
        raise ValueError(f"{run}: not a run directory (no config.json)")
    env = eval_env(json.loads((run / "config.json").read_text()))
    try:
        policy = load_policy(run / "policy", env)
        lib = policy.library
        if lib is None or not len(lib):
            raise ValueError(f"{run}: not an MP run with a library")
        states = []
        t0 = time.perf_counter()
        for ep in range(episodes):
            obs, _ = env.reset(seed=10_000 + ep)
            done = False
            while not done:
                states.append(np.asarray(obs, dtype=np.float64))
                obs, _, term, trunc, _ = env.step(policy.act(obs))
                done = term or trunc
            policy.end_episode()
        acting_s = time.perf_counter() - t0
    finally:
        env.close()

    def each(s):
        f = lib.feature_map.one(s)
        return np.fromiter((o.classifier.decision_one(f) >= 0.0 for o in lib), dtype=bool, count=len(lib))

    per_mp, stacked, same = [], [], True
    for _ in range(rounds):
        t = time.perf_counter()
        a = [each(s) for s in states]
        per_mp.append((time.perf_counter() - t) / len(states) * 1e6)
        t = time.perf_counter()
        b = [lib.inside(s) for s in states]
        stacked.append((time.perf_counter() - t) / len(states) * 1e6)
        same = same and all(np.array_equal(x, y) for x, y in zip(a, b))
    return {"mps": len(lib), "support_vectors": int(sum(o.classifier.n_support for o in lib)),
            "states": len(states), "per_mp_us": per_mp, "stacked_us": stacked, "same": same,
            "acting_ms_per_step": 1e3 * acting_s / len(states)}
