"""Correctness anchor of hmp's TD3 (issue 32): hmp's :class:`~hmp.baselines.FlatTD3` and Stable-Baselines3's
TD3 with matched hyperparameters, trained on the same setting for the same budget, evaluated greedily on
the same fixed-seed episodes; their goal rates must not be separable.

    python experiments/td3_anchor.py [--steps 60000] [--seeds 3] [--episodes 50] [--out anchor.json]

Setting: the test stage's (every subtask present with probability 0.5) of ``hmp/Intersection-v1``, no
curriculum. Matched, both at hmp's TD3 defaults (``hmp.rl.td3.TD3Config``, ``FlatTD3Config``): 400-300
actor and twin critics without BatchNorm and with PyTorch's default init, Adam with the actor at 1e-4 and
the critics at 1e-3 (SB3 has one rate: a subclass sets the actor's), batch 64, gamma 0.99, tau 0.01,
buffer 100,000, uniform random actions for the first 1,000 steps, one update every 4 env steps, policy
delay 2, target noise 0.2 clipped at 0.5, Gaussian exploration noise 0.1; observations scaled by the
same map onto [-1, 1] (hmp scales inside the learner, SB3 gets ``ScaleObservation``'s). Each learner
resets the env with its seed once and then lets it run on, as SB3's vectorised env does.

Prints each learner's goal rate per seed and mean, P(improvement) = P(hmp's goal rate > SB3's) over all
pairs of seeds (ties count half) with a 95% bootstrap interval (scipy.stats.bootstrap, percentile, the
seeds of each learner resampled apart), whether the interval holds 0.5 (not separable), the training
speed of each in env steps/s and their ratio, measured in this run, one thread, and the machine.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

EVAL_SEED0 = 900_000  # evaluation episode i resets with seed EVAL_SEED0 + i, for every learner and seed
PRESENCE = 0.5  # the test stage's setting (experiments/profiles/full.yaml)


def p_improvement(x, y) -> float:
    """P(X > Y) + P(X = Y) / 2 over all pairs of ``x`` and ``y``."""
    x, y = np.asarray(x, float)[:, None], np.asarray(y, float)[None, :]
    return float(np.mean((x > y) + 0.5 * (x == y)))


def p_improvement_ci(x, y, confidence: float = 0.95, seed: int = 0) -> tuple[float, float, float]:
    """:func:`p_improvement` and its percentile bootstrap interval (each sample resampled on its own)."""
    from scipy.stats import bootstrap

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a degenerate resample (all ties) is a valid one here
        res = bootstrap((np.asarray(x, float), np.asarray(y, float)), p_improvement, paired=False, vectorized=False,
                        n_resamples=9999, confidence_level=confidence, method="percentile",
                        rng=np.random.default_rng(seed))
    return p_improvement(x, y), float(res.confidence_interval.low), float(res.confidence_interval.high)


def hmp_config(learning_starts: int):
    from hmp.baselines import FlatTD3Config
    from hmp.rl import TD3Config

    return FlatTD3Config(td3=replace(TD3Config(), learning_starts=learning_starts))


def train_hmp(env, seed: int, steps: int, learning_starts: int):
    """hmp's FlatTD3 for ``steps`` env steps; returns the agent and the training seconds."""
    from hmp.baselines import FlatTD3

    agent = FlatTD3(env.observation_space.low, env.observation_space.high, hmp_config(learning_starts), seed=seed)
    t0 = time.perf_counter()
    obs, _ = env.reset(seed=seed)
    for _ in range(steps):
        a = agent.act(obs, explore=True)
        nxt, r, term, trunc, info = env.step(a)
        agent.observe(obs, a, r, nxt, term, trunc, info)
        obs = nxt
        if term or trunc:
            agent.end_episode()
            obs, _ = env.reset()
    return agent, time.perf_counter() - t0


def train_sb3(env, seed: int, steps: int, learning_starts: int, log_dir: str):
    """Stable-Baselines3's TD3 with the settings of :func:`hmp_config`; returns the model and the seconds."""
    from stable_baselines3 import TD3 as SB3TD3
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.noise import NormalActionNoise

    from hmp.env.wrappers import ScaleObservation

    cfg = hmp_config(learning_starts)
    td3 = cfg.td3

    class SplitRateTD3(SB3TD3):
        """SB3's TD3 with Table I's two learning rates (SB3 sets one on both optimisers before each round)."""

        def _update_learning_rate(self, optimizers) -> None:
            for opt, lr in ((self.actor.optimizer, td3.actor_lr), (self.critic.optimizer, td3.critic_lr)):
                for group in opt.param_groups:
                    group["lr"] = lr

    t0 = time.perf_counter()
    model = SplitRateTD3(
        "MlpPolicy", ScaleObservation(env), learning_rate=td3.critic_lr, buffer_size=td3.buffer_size,
        learning_starts=learning_starts, batch_size=td3.batch_size, tau=td3.tau, gamma=td3.gamma,
        train_freq=(cfg.schedule.train_every_steps, "step"), gradient_steps=cfg.schedule.gradient_steps,
        action_noise=NormalActionNoise(np.zeros(1), td3.exploration_noise * np.ones(1)),
        policy_delay=td3.policy_delay, target_policy_noise=td3.target_noise, target_noise_clip=td3.target_noise_clip,
        policy_kwargs={"net_arch": list(td3.actor_hidden), "optimizer_kwargs": {"eps": 1e-8}},
        seed=seed, device="cpu", verbose=0)
    model.set_logger(configure(log_dir, []))  # SB3's default logger leaves a folder in /tmp
    model.learn(total_timesteps=steps)
    return model, time.perf_counter() - t0


def evaluate(env, act, episodes: int) -> float:
    """Goal rate of the greedy policy ``act(raw_obs) -> action`` over the fixed-seed episodes."""
    goals = 0
    for i in range(episodes):
        obs, _ = env.reset(seed=EVAL_SEED0 + i)
        while True:
            obs, _, term, trunc, info = env.step(act(obs))
            if term or trunc:
                break
        goals += int(info["goal"])
    return goals / episodes


def run(steps: int, seeds: int, episodes: int, learning_starts: int, max_steps: int, log_dir: str) -> dict:
    torch.set_num_threads(1)  # DESIGN §8: what a worker sees
    from hmp.env import EnvConfig, IntersectionEnv, scenario_of
    from hmp.env.wrappers import ScaleObservation

    # libsumo runs one simulation per process: every learner trains and is evaluated on this env in turn
    env = IntersectionEnv(scenario=scenario_of("hmp/Intersection-v1"), presence=PRESENCE,
                          config=EnvConfig(max_steps=max_steps))
    scale = ScaleObservation(env).scaler
    rows = []
    try:
        for seed in range(seeds):  # interleaved, so a slow spell of the machine hits both
            agent, hmp_s = train_hmp(env, seed, steps, learning_starts)
            rows.append({"learner": "hmp", "seed": seed, "train_s": hmp_s,
                         "goal": evaluate(env, lambda o: agent.act(o, explore=False), episodes)})
            model, sb3_s = train_sb3(env, seed, steps, learning_starts, log_dir)
            rows.append({"learner": "sb3", "seed": seed, "train_s": sb3_s,
                         "goal": evaluate(env, lambda o: model.predict(scale.numpy(o), deterministic=True)[0],
                                          episodes)})
    finally:
        env.close()
    hmp_goal = [r["goal"] for r in rows if r["learner"] == "hmp"]
    sb3_goal = [r["goal"] for r in rows if r["learner"] == "sb3"]
    p, lo, hi = p_improvement_ci(hmp_goal, sb3_goal)
    hmp_sps = steps * seeds / sum(r["train_s"] for r in rows if r["learner"] == "hmp")
    sb3_sps = steps * seeds / sum(r["train_s"] for r in rows if r["learner"] == "sb3")
    return {"steps": steps, "seeds": seeds, "episodes": episodes, "learning_starts": learning_starts,
            "max_steps": max_steps, "presence": PRESENCE, "rows": rows, "hmp_goal_mean": float(np.mean(hmp_goal)),
            "sb3_goal_mean": float(np.mean(sb3_goal)), "p_improvement": p, "ci_low": lo, "ci_high": hi,
            "separable": not (lo <= 0.5 <= hi), "hmp_steps_per_s": hmp_sps, "sb3_steps_per_s": sb3_sps,
            "speed_ratio": hmp_sps / sb3_sps}


def report(r: dict, machine: str) -> str:
    lines = [f"TD3 anchor: hmp FlatTD3 vs Stable-Baselines3 TD3, matched settings, {r['steps']:,} env steps each on "
             f"the test setting (presence {r['presence']}), {r['seeds']} seeds, greedy goal rate over "
             f"{r['episodes']} fixed-seed episodes"]
    for learner in ("hmp", "sb3"):
        per = [x for x in r["rows"] if x["learner"] == learner]
        lines.append(f"  {learner:>3}: goal {100 * r[f'{learner}_goal_mean']:5.1f}% mean; per seed "
                     + ", ".join(f"{x['seed']}: {100 * x['goal']:.0f}%" for x in per))
    verdict = "SEPARABLE: find out why before TD3 enters Table II" if r["separable"] else "not separable"
    lines.append(f"  P(hmp > SB3) = {r['p_improvement']:.2f} [95% bootstrap {r['ci_low']:.2f}, {r['ci_high']:.2f}]: "
                 f"{verdict}")
    lines.append(f"  training speed: hmp {r['hmp_steps_per_s']:.0f} env steps/s, SB3 {r['sb3_steps_per_s']:.0f} env "
                 f"steps/s -> hmp is {r['speed_ratio']:.2f}x (same run, one thread)")
    lines.append(f"machine: {machine}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=60_000, help="training env steps per learner and seed")
    ap.add_argument("--seeds", type=int, default=3, help="seeds per learner (0 .. N-1)")
    ap.add_argument("--episodes", type=int, default=50, help="greedy evaluation episodes per trained learner")
    ap.add_argument("--learning-starts", type=int, default=1_000, help="random steps before learning (both)")
    ap.add_argument("--max-steps", type=int, default=1_000, help="episode cap (the protocol's: 1000)")
    ap.add_argument("--out", type=Path, default=None, help="also write the numbers to this JSON file")
    args = ap.parse_args(argv)
    for name in ("steps", "seeds", "episodes", "max_steps"):
        if getattr(args, name) < 1:
            print(f"error: --{name.replace('_', '-')} must be at least 1", file=sys.stderr)
            return 2
    if args.learning_starts < 0:
        print("error: --learning-starts must be >= 0", file=sys.stderr)
        return 2
    import tempfile

    from hmp.experiments.numerics import machine_line

    with tempfile.TemporaryDirectory(prefix="hmp-td3-anchor-") as log_dir:
        r = run(args.steps, args.seeds, args.episodes, args.learning_starts, args.max_steps, log_dir)
    r["machine"] = machine_line()
    given = list(sys.argv[1:] if argv is None else argv)
    if args.out is not None and "--out" in given:  # the file's name only: no path of this machine in the record
        given[given.index("--out") + 1] = args.out.name
    r["command"] = "python experiments/td3_anchor.py " + " ".join(given)
    print(report(r, r["machine"]))
    if args.out is not None:
        args.out.write_text(json.dumps(r, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
