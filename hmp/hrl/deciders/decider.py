"""The decision layer's interface (issue 43): who drives from a state where nothing runs.

A :class:`Decider` is one strategy of the hierarchical agent's upper layer. The agent calls it at these
points, and nowhere else:

* :meth:`~Decider.choose` where nothing runs: a library index, :data:`FALLBACK`, or ``None`` (nothing to
  choose: the fallback drives);
* :meth:`~Decider.should_yield` on every step of a running MP: whether it yields to a better candidate
  (``interrupt_margin``; a decider may override it);
* :meth:`~Decider.on_option_end` where an MP's run ends (its SMDP transition), :meth:`~Decider.on_mp_added`
  where the MP manager adds an MP, :meth:`~Decider.on_library_grown` at the end of an episode that added
  one to a library that had some;
* :meth:`~Decider.learn` on every learning step (its own schedule);
* its part of the save formats: :meth:`~Decider.counters` (JSON, in the checkpoint's and the policy
  artefact's ``counters``), :meth:`~Decider.save`/:meth:`~Decider.load` (its files in a checkpoint),
  :meth:`~Decider.acting_state`/:meth:`~Decider.load_acting_state` (what greedy acting needs, in the
  policy artefact).

It sees the agent through a :class:`DecisionView` only: the library, the fallback and the agent's
exploration RNG. A new decider is one file with a subclass (its ``kind`` and its ``Settings`` dataclass)
and one line in :data:`hmp.hrl.deciders.DECIDERS`; a profile chooses it with ``decision: {kind: ...}``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

__all__ = ["FALLBACK", "Decider", "DecisionView", "NoSettings"]

FALLBACK = -1  # the agent's "option index" of the fallback


@dataclass(frozen=True)
class NoSettings:
    """The settings of a decider that has none of its own."""


class DecisionView:
    """What a decider sees of the agent: the MP library, the fallback (its policy and critic) and the
    agent's exploration RNG (decisions draw from the one stream the layers share)."""

    def __init__(self, manager: Any, rng: np.random.Generator) -> None:
        self._manager = manager
        self.rng = rng

    @property
    def library(self):
        return self._manager.library

    @property
    def fallback(self):
        return self._manager.fallback

    def values(self, obs: np.ndarray, candidates: list[int]) -> np.ndarray:
        """The fallback critic's value of each candidate's greedy action at ``obs`` (``FALLBACK`` or a
        library index), ``(len(candidates),)``."""
        fallback, library = self.fallback, self.library
        policies = [fallback if c == FALLBACK else library[c].policy for c in candidates]
        actions = np.concatenate([p.act_batch(obs) for p in policies])
        return fallback.q_values(obs, actions)


class Decider(ABC):
    """One decision strategy (module docstring). ``settings``: its ``Settings`` instance; ``layer``: the
    agent's :class:`~hmp.hrl.agent_config.HierarchicalConfig` (``interrupt_margin``, the settings every
    decider shares); the rest as for the agent."""

    kind: ClassVar[str]
    Settings: ClassVar[type] = NoSettings
    reads_critic: ClassVar[bool] = False  # whether choose() reads the fallback's critic

    def __init__(self, settings: Any, layer: Any, obs_dim: int, obs_low: np.ndarray | None,
                 obs_high: np.ndarray | None, seed: int) -> None:
        self.settings = settings
        self.interrupt_margin = layer.interrupt_margin

    @abstractmethod
    def choose(self, view: DecisionView, obs: np.ndarray, avail: np.ndarray, explore: bool) -> int | None:
        """Who drives from ``obs`` (``avail``: the MPs that may start there), or None: the fallback."""

    def should_yield(self, view: DecisionView, obs: np.ndarray, running: int, avail: np.ndarray) -> bool:
        """Whether the running MP ``running`` yields at ``obs``: with ``interrupt_margin`` M, where some
        other candidate (the fallback, or an MP available there) beats its greedy action by more than M in
        the fallback's critic; never without."""
        margin = self.interrupt_margin
        if margin is None:
            return False
        candidates = [running, FALLBACK, *(int(j) for j in np.flatnonzero(avail) if int(j) != running)]
        values = view.values(obs, candidates)
        return bool(values[1:].max() > values[0] + margin)

    @property
    def acts_on_the_critic(self) -> bool:
        """Whether greedy acting reads the fallback's critic, so that a policy artefact must carry it."""
        return self.reads_critic or self.interrupt_margin is not None

    def adopt(self, previous: Decider) -> None:
        """Take over what ``previous`` (the decider of the agent's earlier config) learnt, where it can."""

    def on_option_end(self, s0: np.ndarray, index: int, ret: float, next_obs: np.ndarray, terminated: bool,
                      k: int, avail: np.ndarray) -> None:
        """MP ``index`` ran ``k`` steps from ``s0`` with discounted return ``ret`` to ``next_obs``."""

    def on_mp_added(self, n_mps: int) -> None:
        """The MP manager added an MP: the library now holds ``n_mps``."""

    def on_library_grown(self) -> None:
        """An episode ended that added an MP to a library that had some."""

    def learn(self, step: int) -> dict[str, float]:
        """Gradient steps where due at env step ``step``; their metrics."""
        return {}

    def epsilon(self) -> float:
        """The decision's current exploration rate (for the metrics)."""
        return 0.0

    def metrics(self) -> dict[str, Any]:
        return {"upper_epsilon": self.epsilon()}

    # ------------------------------------------------------------------ its part of the save formats
    def counters(self) -> dict[str, Any]:
        """JSON-able counters (saved in the checkpoint's and the policy artefact's ``counters``)."""
        return {}

    def load_counters(self, counters: dict) -> None:
        """Restore :meth:`counters` from a saved ``counters`` mapping (it holds the agent's too)."""

    def save(self, directory: Path, include_buffers: bool) -> None:
        """Write its networks (and, with ``include_buffers``, its memories) into a checkpoint directory."""

    def load(self, directory: Path) -> None:
        """Read what :meth:`save` wrote (files absent: nothing was saved)."""

    def acting_state(self) -> dict[str, dict]:
        """The weights greedy acting needs, by name, for the policy artefact's ``actors.pt``."""
        return {}

    def policy_meta(self) -> dict[str, Any]:
        """Its entries in the policy artefact's ``mp_policy.json`` (and its manifest's summary)."""
        return {}

    def load_acting_state(self, weights: dict, meta: dict, where: str) -> None:
        """Restore :meth:`acting_state` and :meth:`policy_meta` from a policy artefact."""
