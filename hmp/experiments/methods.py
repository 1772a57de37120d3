"""The three methods behind one agent interface (``hmp.hrl.interface``): name -> factory."""

from __future__ import annotations

from .profile import METHODS


def make_agent(method: str, env, seed: int):
    """A fresh agent for ``env`` (an ``IntersectionEnv``), seeded."""
    low, high = env.observation_space.low, env.observation_space.high
    if method == "ddpg":
        from hmp.baselines import FlatDDPG

        return FlatDDPG(low, high, seed=seed)
    if method == "qlearning":
        from hmp.baselines import TabularQ

        return TabularQ(seed=seed)
    if method == "mps":
        from hmp.hrl import HierarchicalAgent

        return HierarchicalAgent.from_env(env, seed=seed)
    raise ValueError(f"unknown method {method!r}; known: {list(METHODS)}")

