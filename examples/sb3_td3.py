"""Stable-Baselines3 TD3 on hmp's stage 0 (the empty road), with observations scaled to [-1, 1], evaluated
by SB3's ``EvalCallback`` on an env of its own.

    python examples/sb3_td3.py [--steps 50000] [--episodes 20] [--evals 5] [--seed 0]   # or: make sb3-example

Trains TD3 (SB3's defaults, 400-300 networks, Gaussian action noise 0.1) on
``gym.make("hmp/Intersection-v1", presence=0.0, normalize_obs=True)`` for ``--steps`` env steps. An
``EvalCallback`` drives ``--episodes`` greedy episodes on a second env of the same kind ``--evals`` times
during training (the last at the end when ``--evals`` divides ``--steps``) and reports its success rate
(``info["is_success"]``, the goal flag), mean return and episode length; the script prints each
evaluation and the wall time. The evaluation env is the process's second SUMO simulation, so it runs
through TraCI (``sumo_backend="traci"``, chosen here, so no warning; the training env keeps libsumo).
Without ``normalize_obs`` the network sees SUMO world coordinates (up to about 300 m) unscaled.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import gymnasium as gym
import numpy as np
import torch

import hmp  # noqa: F401  (registers hmp/Intersection-v1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50_000, help="training env steps (default 50,000)")
    ap.add_argument("--episodes", type=int, default=20, help="greedy episodes per evaluation (default 20)")
    ap.add_argument("--evals", type=int, default=5, help="evaluations during training (default 5)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--raw-obs", action="store_true", help="leave the observations unscaled (for comparison)")
    ap.add_argument("--tensorboard", metavar="DIR", default=None, help="SB3's tensorboard_log folder")
    args = ap.parse_args()
    if args.steps < 1 or args.episodes < 1 or not 1 <= args.evals <= args.steps:
        ap.error("--steps and --episodes must be at least 1, --evals between 1 and --steps")

    from stable_baselines3 import TD3
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.noise import NormalActionNoise

    torch.set_num_threads(1)  # small networks: one thread is faster on a shared machine (DESIGN §8)
    scaled = not args.raw_obs
    env = gym.make("hmp/Intersection-v1", presence=0.0, normalize_obs=scaled)
    eval_env = Monitor(gym.make("hmp/Intersection-v1", presence=0.0, normalize_obs=scaled, sumo_backend="traci"))
    eval_env.reset(seed=10_000)  # the evaluation episodes' seeds follow from this one
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="hmp-sb3-eval-") as log_dir:  # with a log_path the callback
        callback = EvalCallback(eval_env, n_eval_episodes=args.episodes,  # keeps every evaluation's flags
                                eval_freq=args.steps // args.evals, deterministic=True, log_path=log_dir, verbose=0)
        model = TD3("MlpPolicy", env, action_noise=NormalActionNoise(np.zeros(1), 0.1 * np.ones(1)),
                    seed=args.seed, device="cpu", verbose=0, tensorboard_log=args.tensorboard)
        model.learn(total_timesteps=args.steps, callback=callback)
    env.close()
    eval_env.close()
    wall_s = time.perf_counter() - t0
    obs_kind = "raw observations" if args.raw_obs else "normalize_obs=True"
    print(f"SB3 TD3, stage 0 (empty road), {obs_kind}, seed {args.seed}, {args.steps:,} env steps; "
          f"EvalCallback on its own env (TraCI), {args.episodes} greedy episodes every {callback.eval_freq:,} steps:")
    for steps, flags, lengths in zip(callback.evaluations_timesteps, callback.evaluations_successes,
                                     callback.evaluations_length):
        print(f"  at {steps:,} steps: goal in {int(np.sum(flags))} of {len(flags)} (success rate "
              f"{np.mean(flags):.2f}), mean episode {np.mean(lengths):.0f} steps")
    print(f"wall time {wall_s:.0f} s")


if __name__ == "__main__":
    main()
