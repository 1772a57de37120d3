"""Critic-guided reuse (issue 30; generalised policy improvement, Barreto et al., NeurIPS 2017): where nothing
runs, the candidates are the fallback and every available MP, and the one whose greedy action the fallback's
critic values highest drives, so an MP drives only where the critic values it above the fallback (by
``margin`` if set: the argmax over candidates favours those the critic overvalues; a tie is the fallback's).
It explores epsilon-greedily over the candidates with the decision layer's schedule.

It keeps the paper's DDQN beside it, filled and grown but never read nor trained (its updates took 13% of a
critic-reuse pilot's wall time, py-spy, 2026-12-18, and with no steps the agent acts exactly as with them):
the runs and policies made with it carry one, and this decider saves and loads them as they are."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hmp.hrl.deciders.decider import FALLBACK, DecisionView
from hmp.hrl.deciders.ddqn_decider import DDQNDecider, DDQNSettings

__all__ = ["CriticDecider", "CriticSettings"]


@dataclass(frozen=True)
class CriticSettings(DDQNSettings):
    """The DDQN decision's exploration and schedule (the DDQN it keeps beside it), and the margin."""

    # How much an MP's greedy action must beat the fallback's own in the fallback's critic before the MP
    # drives (0: the plain argmax; screened on trained critic-reuse agents up to 1.0: no probe moved,
    # experiments/results/pilots/README.md)
    margin: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.margin, (int, float)) and math.isfinite(self.margin) and self.margin >= 0):
            raise ValueError(f"decision.margin must be a finite number >= 0, got {self.margin!r}")


class CriticDecider(DDQNDecider):
    """The critic's choice among the fallback and the available MPs (module docstring)."""

    kind = "critic"
    Settings = CriticSettings
    reads_critic = True

    def _pick(self, view: DecisionView, obs: np.ndarray, avail: np.ndarray, eps: float) -> int | None:
        if not avail.any():
            return None
        candidates = [FALLBACK, *(int(j) for j in np.flatnonzero(avail))]
        if eps > 0.0 and view.rng.random() < eps:
            return candidates[int(view.rng.integers(len(candidates)))]
        values = view.values(obs, candidates)
        values[1:] -= self.settings.margin  # an MP must beat the fallback by the margin; a tie is the fallback's
        return candidates[int(np.argmax(values))]

    def learn(self, step: int) -> dict[str, float]:
        return {}
