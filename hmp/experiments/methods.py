"""The methods behind one agent interface (``hmp.agent_interface``): name -> factory. The paper's three
learners (mps, ddpg, qlearning), reference learners of today (td3: ``hmp.baselines.flat_td3``; sac:
``hmp.baselines.flat_sac``, issue 41's candidate) and the reference drivers (blind, privileged, causal and causal-nearest; ``hmp.reference``).

Each agent package is imported when a method is asked for: this module is on ``hmp``'s start-up path
(profiles check method names against it), and the agent packages load torch (``hmp.baselines``,
``hmp.hrl``) or libsumo (``hmp.reference`` reads the env's ground truth)."""

from __future__ import annotations

from hmp.config import config_replace

PAPER_LEARNERS = ("mps", "ddpg", "qlearning")  # the paper's three methods
REFERENCE_LEARNERS = ("td3", "sac")  # learners that are not the paper's, for Table II to set beside them
LEARNERS = PAPER_LEARNERS + REFERENCE_LEARNERS
# reference drivers (hmp.reference): evaluation epochs only, no learning. causal-nearest is the causal rule
# with ``sees: nearest`` (one method per Table II column)
REFERENCES = ("blind", "privileged", "causal", "causal-nearest")
# Table I's actor fitted by DAgger to causal-nearest before the evaluation epochs (hmp.baselines.imitation):
# a bound on what the network and the observation can express, not a learner
BOUNDS = ("imitation",)
METHODS = LEARNERS + REFERENCES + BOUNDS
# one actor-critic each, its settings a FlatDDPGConfig, FlatTD3Config, FlatSACConfig or ImitationConfig
# (hmp.baselines), each agent built as ``cls(obs_low, obs_high, config, seed=seed)``
FLAT_ACTOR_CRITICS = ("ddpg", "td3", "sac", "imitation")


# method -> (its package, its agent class, its settings class, the settings' non-default fields). A new
# method is a line here and a branch in make_agent where its constructor is not a flat actor-critic's.
_AGENTS: dict[str, tuple[str, str, str, dict]] = {
    "mps": ("hmp.hrl", "HierarchicalAgent", "HierarchicalConfig", {}),
    "ddpg": ("hmp.baselines", "FlatDDPG", "FlatDDPGConfig", {}),
    "td3": ("hmp.baselines", "FlatTD3", "FlatTD3Config", {}),
    "sac": ("hmp.baselines", "FlatSAC", "FlatSACConfig", {}),
    "imitation": ("hmp.baselines", "CausalImitation", "ImitationConfig", {}),
    "qlearning": ("hmp.baselines", "TabularQ", "TabularQConfig", {}),
    "blind": ("hmp.reference", "BlindCruise", "BlindCruiseConfig", {}),
    "privileged": ("hmp.reference", "PrivilegedYield", "PrivilegedYieldConfig", {}),
    "causal": ("hmp.reference", "CausalYield", "CausalYieldConfig", {"sees": "all"}),
    "causal-nearest": ("hmp.reference", "CausalYield", "CausalYieldConfig", {"sees": "nearest"}),
}


def _entry(method: str) -> tuple[str, str, str, dict]:
    if method not in _AGENTS:
        raise ValueError(f"unknown method {method!r}; known: {list(METHODS)}")
    return _AGENTS[method]


def _load(package: str, name: str):
    import importlib

    return getattr(importlib.import_module(package), name)


def default_config(method: str):
    """The settings dataclass of ``method``'s agent, at hmp's defaults."""
    package, _, config_name, fields = _entry(method)
    return _load(package, config_name)(**fields)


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
    cls = make_agent_class(method)
    if method in FLAT_ACTOR_CRITICS:
        return cls(env.observation_space.low, env.observation_space.high, config, seed=seed)
    if method == "qlearning":
        return cls(config, seed=seed)
    if method == "blind":
        return cls(config)
    if method in ("privileged", "causal", "causal-nearest"):  # they read the env's ground truth or public view
        return cls(env, config)
    return cls.from_env(env, config, seed=seed)  # mps


def make_agent_class(method: str) -> type:
    """The agent class of ``method`` (its ``load`` reads a checkpoint's agent directory)."""
    package, class_name, _, _ = _entry(method)
    return _load(package, class_name)
