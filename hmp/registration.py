"""The Gymnasium ids that ``import hmp`` registers (as ``import highway_env`` registers highway-env's).

:data:`ENVS` maps each id to the keyword arguments its env is made with; adding an id is one line.
Every id is made by :func:`hmp.env.wrappers.make_intersection_env`, which also takes
``normalize_obs=True`` (observations scaled to [-1, 1] as hmp's own agents scale them) and any
:class:`hmp.env.IntersectionEnv` argument (``scenario``, ``presence``, ``config``, ...), e.g.
``gym.make("hmp/Intersection-v1", presence=0.0, normalize_obs=True)``.

Registering imports gymnasium only: no torch, no SUMO (the env and libsumo load at ``gym.make``).
"""

from __future__ import annotations

from hmp.paths import REPO_ROOT

ENTRY_POINT = "hmp.env.wrappers:make_intersection_env"
SCENARIO_DIR = REPO_ROOT / "experiments" / "scenarios"  # for ids whose kwargs name a scenario file

ENVS: dict[str, dict] = {
    # scenario v1 (the default): conflicts timed to the host's arrival (docs/scenario.md)
    "hmp/Intersection-v1": {"scenario": str(SCENARIO_DIR / "intersection-v1.yaml")},
    # scenario v0: vehicles set off at fixed host positions (the archived first sweep's, experiments/results/v0/)
    "hmp/Intersection-v0": {"scenario": str(SCENARIO_DIR / "intersection.yaml")},
}
DEFAULT_ENV_ID = "hmp/Intersection-v1"  # of every command and profile


def register_envs() -> None:
    """Register every id of :data:`ENVS` that gymnasium does not know yet (calling it again is harmless)."""
    import gymnasium as gym

    for env_id, kwargs in ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=ENTRY_POINT, kwargs=dict(kwargs), max_episode_steps=None)


__all__ = ["DEFAULT_ENV_ID", "ENTRY_POINT", "ENVS", "SCENARIO_DIR", "register_envs"]
