"""The base learners (issue 43): what the MP agent's execution layer (its fallback and every MP's policy)
is built of, chosen by a tagged setting.

* :class:`BaseLearner` - the interface the execution layer uses: acting (:meth:`act_batch`, :meth:`q_values`),
  learning (:meth:`make_buffer`, :meth:`train_from`, :meth:`update`), copying (:meth:`clone`) and saving
  (:meth:`state_dict`, :meth:`load_state_dict`), with ``config``, ``critic`` and ``n_updates``.
  :class:`~hmp.rl.ddpg.DDPG` (the paper's, the default) and :class:`~hmp.rl.td3.TD3` implement it.
* :class:`Learner` - the tagged setting, ``{kind: ddpg, ...DDPGConfig}`` or ``{kind: td3, ...TD3Config}``
  (a mapping without ``kind``, every saved config before issue 43, is DDPG's); :func:`make_learner` builds
  one, :func:`learner_setting` reads one back from a built learner.
* :func:`~hmp.rl.exploration.epsilon_greedy` - the MP agent's exploration, whatever the learner: with
  probability ``epsilon`` a uniform action in [-1, 1], else the policy's (paper II.E(2)). Exploration belongs
  to the agent's schedules, not to the learner: an MP agent on TD3 explores as on DDPG, and learns by TD3's
  update (twin critics, target smoothing, delayed actor steps).

A new base learner is a class with this interface and its config dataclass, and a line in :data:`LEARNERS`.
The flat baselines keep their own config layouts (``FlatDDPGConfig.ddpg``, ``FlatTD3Config.td3``), which
every committed run saved; each builds one of these classes.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from hmp.config import Tagged, config_to_dict
from hmp.rl.ddpg import DDPG, DDPGConfig
from hmp.rl.exploration import epsilon_greedy
from hmp.rl.td3 import TD3, TD3Config

__all__ = ["BaseLearner", "LEARNERS", "Learner", "epsilon_greedy", "learner_setting", "make_learner"]

# kind -> (class, its config dataclass)
LEARNERS: dict[str, tuple[type, type]] = {"ddpg": (DDPG, DDPGConfig), "td3": (TD3, TD3Config)}


class BaseLearner(Protocol):
    """What the execution layer calls on a learner (module docstring)."""

    config: Any
    act_dim: int
    n_updates: int

    def act_batch(self, obs: np.ndarray) -> np.ndarray: ...

    def q_values(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray: ...

    def make_buffer(self, seed: int | None = None): ...

    def train_from(self, buffer, n_updates: int = 1) -> dict[str, float] | None: ...

    def update(self, batch) -> dict[str, float]: ...

    def clone(self, seed: int | None = None) -> BaseLearner: ...

    def state_dict(self) -> dict: ...

    def load_state_dict(self, d: dict) -> None: ...


class Learner(Tagged):
    """A base learner's tagged settings, ``{"kind": ..., **its config's fields}`` (:class:`hmp.config.Tagged`);
    a mapping without ``kind`` is DDPG's."""

    where, default = "learner", "ddpg"

    def __init__(self, value: Any = "ddpg", where: str = "") -> None:
        if isinstance(value, (DDPGConfig, TD3Config)):  # a built config: its kind and fields
            kind = next(k for k, (_, c) in LEARNERS.items() if type(value) is c)
            value = {"kind": kind, **config_to_dict(value)}
        super().__init__(value, where)

    @classmethod
    def settings_classes(cls) -> dict[str, type]:
        return {kind: config for kind, (_, config) in LEARNERS.items()}


def make_learner(setting: Learner, obs_dim: int, act_dim: int, obs_low: np.ndarray | None, obs_high: np.ndarray | None,
                 seed: int) -> BaseLearner:
    """The learner ``setting`` names, built with its settings."""
    cls, _ = LEARNERS[setting.kind]
    return cls(obs_dim, act_dim, setting.settings, obs_low, obs_high, seed=seed)


def learner_setting(learner: BaseLearner) -> Learner:
    """The tagged setting a built learner was made from (its kind and its config)."""
    return Learner(learner.config)
