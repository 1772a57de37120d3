"""Run an env checker (Gymnasium's or Stable-Baselines3's) on fixed seeds (a module with a unique name:
tests/ has no packages).

Both checkers reset without a seed and sample actions from an unseeded action space, so on their own
their episodes differ from run to run and a test could pass or fail by chance (issue 27). Seeding the env
and its spaces first makes every reset and action the checker draws follow from that seed."""

from __future__ import annotations

CHECK_SEEDS = (0, 1, 2)


def check_on_seeds(check, env, seeds=CHECK_SEEDS, **kwargs) -> None:
    """``check(env, **kwargs)`` once per seed, each after ``env.reset(seed=seed)`` and seeding the spaces."""
    for seed in seeds:
        env.reset(seed=seed)
        env.action_space.seed(seed)
        env.observation_space.seed(seed)
        check(env, **kwargs)
