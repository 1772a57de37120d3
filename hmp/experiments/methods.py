"""The methods behind one agent interface (``hmp.agent_interface``): name -> factory. The paper's three
learners (mps, ddpg, qlearning), a reference learner of today (td3: ``hmp.baselines.flat_td3``) and the
reference drivers (blind, privileged, causal and causal-nearest; ``hmp.reference``).

Each agent package is imported when a method is asked for: this module is on ``hmp``'s start-up path
(profiles check method names against it), and the agent packages load torch (``hmp.baselines``,
``hmp.hrl``) or libsumo (``hmp.reference`` reads the env's ground truth)."""

from __future__ import annotations

from hmp.config import config_replace

PAPER_LEARNERS = ("mps", "ddpg", "qlearning")  # the paper's three methods
REFERENCE_LEARNERS = ("td3",)  # learners that are not the paper's, for Table II to set beside them
LEARNERS = PAPER_LEARNERS + REFERENCE_LEARNERS
# reference drivers (hmp.reference): evaluation epochs only, no learning. causal-nearest is the causal rule
# with ``sees: nearest`` (one method per Table II column)
REFERENCES = ("blind", "privileged", "causal", "causal-nearest")
# Table I's actor fitted by DAgger to causal-nearest before the evaluation epochs (hmp.baselines.imitation):
# a bound on what the network and the observation can express, not a learner
BOUNDS = ("imitation",)
METHODS = LEARNERS + REFERENCES + BOUNDS
# one actor-critic each, its settings a FlatDDPGConfig or FlatTD3Config (hmp.baselines)
FLAT_ACTOR_CRITICS = ("ddpg", "td3", "imitation")


def default_config(method: str):
    """The settings dataclass of ``method``'s agent, at hmp's defaults."""
    if method == "ddpg":
        from hmp.baselines import FlatDDPGConfig

        return FlatDDPGConfig()
    if method == "td3":
        from hmp.baselines import FlatTD3Config

        return FlatTD3Config()
    if method == "imitation":
        from hmp.baselines import ImitationConfig

        return ImitationConfig()
    if method == "qlearning":
        from hmp.baselines import TabularQConfig

        return TabularQConfig()
    if method == "mps":
        from hmp.hrl import HierarchicalConfig

        return HierarchicalConfig()
    if method == "blind":
        from hmp.reference import BlindCruiseConfig

        return BlindCruiseConfig()
    if method == "privileged":
        from hmp.reference import PrivilegedYieldConfig

        return PrivilegedYieldConfig()
    if method in ("causal", "causal-nearest"):
        from hmp.reference import CausalYieldConfig

        return CausalYieldConfig(sees="nearest" if method == "causal-nearest" else "all")
    raise ValueError(f"unknown method {method!r}; known: {list(METHODS)}")


def agent_config(method: str, overrides: dict | None = None):
    """``method``'s defaults with a profile's ``agents: {method: {...}}`` overrides put in
    (:func:`hmp.config.config_replace`: nested keys change only what they name). The overrides may be in
    an earlier version's form (a committed run's recorded profile, an older YAML file): the MP agent's are
    translated by :func:`hmp.hrl.agent_config.upgrade_saved_config`, the flat learners' by
    :func:`hmp.baselines.common.upgrade_flat_config`. Raises ``ValueError`` for an unknown method or key, or
    a value the config rejects."""
    if method == "mps" and overrides:
        from hmp.hrl.agent_config import upgrade_saved_config

        overrides = upgrade_saved_config(overrides, method)
    if method in FLAT_ACTOR_CRITICS and overrides:
        from hmp.baselines.common import upgrade_flat_config

        overrides = upgrade_flat_config(overrides, method)
    try:
        return config_replace(default_config(method), overrides, method)
    except TypeError as exc:  # e.g. a mapping where a number belongs
        raise ValueError(f"{method}: {exc}") from None


def make_agent(method: str, env, seed: int, config=None):
    """A fresh agent for ``env`` (an ``IntersectionEnv``), seeded, with ``config``, ``method``'s settings
    dataclass (a profile's ``Profile.agent_config(method)``, built when it was loaded); None: the defaults."""
    config = default_config(method) if config is None else config
    low, high = env.observation_space.low, env.observation_space.high
    if method == "ddpg":
        from hmp.baselines import FlatDDPG

        return FlatDDPG(low, high, config, seed=seed)
    if method == "td3":
        from hmp.baselines import FlatTD3

        return FlatTD3(low, high, config, seed=seed)
    if method == "imitation":
        from hmp.baselines import CausalImitation

        return CausalImitation(low, high, config, seed=seed)
    if method == "qlearning":
        from hmp.baselines import TabularQ

        return TabularQ(config, seed=seed)
    if method == "blind":
        from hmp.reference import BlindCruise

        return BlindCruise(config)
    if method == "privileged":
        from hmp.reference import PrivilegedYield

        return PrivilegedYield(env, config)
    if method in ("causal", "causal-nearest"):
        from hmp.reference import CausalYield

        return CausalYield(env, config)
    from hmp.hrl import HierarchicalAgent

    return HierarchicalAgent.from_env(env, config, seed=seed)


def make_agent_class(method: str) -> type:
    """The agent class of ``method`` (its ``load`` reads a checkpoint's agent directory)."""
    if method == "ddpg":
        from hmp.baselines import FlatDDPG

        return FlatDDPG
    if method == "td3":
        from hmp.baselines import FlatTD3

        return FlatTD3
    if method == "imitation":
        from hmp.baselines import CausalImitation

        return CausalImitation
    if method == "qlearning":
        from hmp.baselines import TabularQ

        return TabularQ
    if method == "mps":
        from hmp.hrl import HierarchicalAgent

        return HierarchicalAgent
    if method == "blind":
        from hmp.reference import BlindCruise

        return BlindCruise
    if method == "privileged":
        from hmp.reference import PrivilegedYield

        return PrivilegedYield
    if method in ("causal", "causal-nearest"):
        from hmp.reference import CausalYield

        return CausalYield
    raise ValueError(f"unknown method {method!r}; known: {list(METHODS)}")
