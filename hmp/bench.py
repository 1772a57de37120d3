"""Benchmarks that print their figure and name the machine (quoted in the README with the command)."""

from __future__ import annotations

import os
import platform
import time


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()}"


def env_throughput(steps: int = 50_000, seed: int = 0, presence: float = 1.0) -> dict:
    """Env steps/s with uniform random actions, all subtasks present, resets included, one process."""
    import numpy as np

    from hmp.env import IntersectionEnv

    env = IntersectionEnv(presence=presence)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (steps, 1)).astype(np.float32)
    env.reset(seed=seed)
    episodes = 0
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
            episodes += 1
    dt = time.perf_counter() - t0
    env.close()
    return {"steps": steps, "episodes": episodes, "seconds": dt, "steps_per_s": steps / dt}


def learning_step(steps: int = 2000, warmup: int = 1200, seed: int = 0) -> dict:
    """Steps/s of one env step + one DDPG update (Table I nets, batch 64, one update per env step), beside
    (a) the bare DDPG update on the same networks and (b) Stable-Baselines3's DDPG with the same network
    sizes, batch size and update ratio on the same env, all in this process on one thread."""
    import torch

    torch.set_num_threads(1)
    from dataclasses import replace

    from hmp.baselines import FlatDDPG, FlatDDPGConfig
    from hmp.env import IntersectionEnv
    from hmp.rl import DDPGConfig
    from hmp.rl.bench import time_ddpg_update

    out: dict = {}
    out["bare_update_ms"] = time_ddpg_update(n=steps // 2)
    env = IntersectionEnv(presence=1.0)
    cfg = FlatDDPGConfig(ddpg=replace(DDPGConfig(), learning_starts=warmup // 2), train_every_steps=1, gradient_steps=1)
    agent = FlatDDPG(env.observation_space.low, env.observation_space.high, cfg, seed=seed)

    def run(n):
        obs, _ = env.reset(seed=seed)
        for _ in range(n):
            a = agent.act(obs, explore=True)
            nxt, r, term, trunc, info = env.step(a)
            agent.observe(obs, a, r, nxt, term, trunc, info)
            obs = nxt if not (term or trunc) else env.reset()[0]

    run(warmup)
    t0 = time.perf_counter()
    run(steps)
    out["hmp_step_ms"] = (time.perf_counter() - t0) * 1e3 / steps
    try:
        from stable_baselines3 import DDPG as SB3DDPG

        model = SB3DDPG("MlpPolicy", env, learning_starts=warmup // 2, batch_size=64, train_freq=1, gradient_steps=1,
                        buffer_size=100_000, policy_kwargs={"net_arch": [400, 300]}, seed=seed, device="cpu", verbose=0)
        model.learn(total_timesteps=warmup)
        t0 = time.perf_counter()
        model.learn(total_timesteps=steps, reset_num_timesteps=False)
        out["sb3_step_ms"] = (time.perf_counter() - t0) * 1e3 / steps
    except ImportError:
        out["sb3_step_ms"] = float("nan")
    env.close()
    out["bare_updates_per_s"] = 1e3 / out["bare_update_ms"]
    out["hmp_steps_per_s"] = 1e3 / out["hmp_step_ms"]
    out["sb3_steps_per_s"] = 1e3 / out["sb3_step_ms"]

    return out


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
    import numpy as np
    import torch

    torch.set_num_threads(1)
    from hmp.env import IntersectionEnv
    from hmp.experiments.methods import make_agent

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
