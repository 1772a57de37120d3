"""The three methods behind one agent interface (``hmp.hrl.interface``): name -> factory."""

from __future__ import annotations

METHODS = ("mps", "ddpg", "qlearning")


def default_config(method: str):
    """The settings dataclass of ``method``'s agent, at hmp's defaults."""
    if method == "ddpg":
        from hmp.baselines import FlatDDPGConfig

        return FlatDDPGConfig()
    if method == "qlearning":
        from hmp.baselines import TabularQConfig

        return TabularQConfig()
    if method == "mps":
        from hmp.hrl import HierarchicalConfig

        return HierarchicalConfig()
    raise ValueError(f"unknown method {method!r}; known: {list(METHODS)}")


def agent_config(method: str, overrides: dict | None = None):
    """``method``'s defaults with a profile's ``agents: {method: {...}}`` overrides put in
    (:func:`hmp.config.config_replace`: nested keys change only what they name). Raises
    ``ValueError`` for an unknown method or key, or a value the config rejects."""
    from hmp.config import config_replace

    try:
        return config_replace(default_config(method), overrides, method)
    except TypeError as exc:  # e.g. a mapping where a number belongs
        raise ValueError(f"{method}: {exc}") from None


def make_agent(method: str, env, seed: int, overrides: dict | None = None):
    """A fresh agent for ``env`` (an ``IntersectionEnv``), seeded, with its default settings changed by
    ``overrides`` (a profile's ``agents`` entry for ``method``; see :func:`agent_config`)."""
    config = agent_config(method, overrides)
    low, high = env.observation_space.low, env.observation_space.high
    if method == "ddpg":
        from hmp.baselines import FlatDDPG

        return FlatDDPG(low, high, config, seed=seed)
    if method == "qlearning":
        from hmp.baselines import TabularQ

        return TabularQ(config, seed=seed)
    from hmp.hrl import HierarchicalAgent

    return HierarchicalAgent.from_env(env, config, seed=seed)
