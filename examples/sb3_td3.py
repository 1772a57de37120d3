"""Stable-Baselines3 TD3 on hmp's stage 0 (the empty road), with observations scaled to [-1, 1].

    python examples/sb3_td3.py [--steps 50000] [--episodes 20] [--seed 0]     # or: make sb3-example

Trains TD3 (SB3's defaults, 400-300 networks, Gaussian action noise 0.1) on
``gym.make("hmp/Intersection-v1", presence=0.0, normalize_obs=True)`` for ``--steps`` env steps, then
drives ``--episodes`` greedy episodes and prints in how many the host reached the goal (read from
``info["is_success"]``, the key SB3's own success rates use), their mean speed and the wall time.
Without ``normalize_obs`` the network sees SUMO world coordinates (up to about 300 m) unscaled.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch

import hmp  # noqa: F401  (registers hmp/Intersection-v1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50_000, help="training env steps (default 50,000)")
    ap.add_argument("--episodes", type=int, default=20, help="greedy evaluation episodes (default 20)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--raw-obs", action="store_true", help="leave the observations unscaled (for comparison)")
    ap.add_argument("--tensorboard", metavar="DIR", default=None, help="SB3's tensorboard_log folder")
    args = ap.parse_args()
    if args.steps < 1 or args.episodes < 1:
        ap.error("--steps and --episodes must be at least 1")

    from stable_baselines3 import TD3
    from stable_baselines3.common.noise import NormalActionNoise

    torch.set_num_threads(1)  # small networks: one thread is faster on a shared machine (DESIGN §8)
    env = gym.make("hmp/Intersection-v1", presence=0.0, normalize_obs=not args.raw_obs)
    t0 = time.perf_counter()
    model = TD3("MlpPolicy", env, action_noise=NormalActionNoise(np.zeros(1), 0.1 * np.ones(1)), seed=args.seed,
                device="cpu", verbose=0, tensorboard_log=args.tensorboard)
    model.learn(total_timesteps=args.steps)
    train_s = time.perf_counter() - t0

    goals, speeds = 0, []
    for ep in range(args.episodes):  # the same env: libsumo runs one simulation per process
        obs, info = env.reset(seed=10_000 + ep)
        v = []
        while True:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            v.append(info["speed_mps"])
            if terminated or truncated:
                break
        goals += bool(info["is_success"])
        speeds.append(float(np.mean(v)))
    env.close()
    wall_s = time.perf_counter() - t0
    obs_kind = "raw observations" if args.raw_obs else "normalize_obs=True"
    print(f"SB3 TD3, stage 0 (empty road), {obs_kind}, seed {args.seed}, {args.steps:,} env steps: "
          f"goal in {goals} of {args.episodes} greedy episodes, mean speed {np.mean(speeds):.2f} m/s")
    print(f"wall time {wall_s:.0f} s ({train_s:.0f} s training)")


if __name__ == "__main__":
    main()
