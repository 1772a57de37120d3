"""Flat SAC (Haarnoja et al., 2018): issue 41's exploration-and-stability candidate, a reference learner
beside the paper's, not one of them. One :class:`hmp.rl.SAC` trained continuously through every stage with
one replay buffer, as flat DDPG and flat TD3 are.

Exploration: uniform random actions in [-1, 1] until the buffer holds ``sac.learning_starts`` transitions
(CleanRL's ``learning_starts``), then a draw from the squashed Gaussian policy; there is no epsilon, the
temperature ``alpha`` sets how widely it explores. Greedy acting (evaluation, probes) takes ``tanh(mu(s))``.

A checkpoint is ``flat_sac.pt`` and ``buffer.npz`` (:class:`~hmp.baselines.flat_agent.FlatLearnerAgent`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hmp.rl import LearnSchedule
from hmp.rl.sac import SAC, SACConfig

from .flat_agent import FlatLearnerAgent


@dataclass(frozen=True)
class FlatSACConfig:
    sac: SACConfig = field(default_factory=SACConfig)  # Table I sizes and rates, SAC's own settings (hmp.rl.sac)
    # as flat DDPG and TD3: one update every 4 env steps (SAC and CleanRL: every step), 0.25 a step
    schedule: LearnSchedule = LearnSchedule(train_every_steps=4, gradient_steps=1)
    n_step: int = 1  # as flat DDPG: one-step targets

    def __post_init__(self) -> None:
        if self.n_step < 1:
            raise ValueError("FlatSACConfig.n_step must be >= 1")


class FlatSAC(FlatLearnerAgent):
    """The agent interface (``hmp.agent_interface.Agent``) around one :class:`hmp.rl.SAC`
    (:class:`~hmp.baselines.flat_agent.FlatLearnerAgent`)."""

    name = "sac"
    LEARNER, LEARNER_CLASS, CONFIG = "sac", SAC, FlatSACConfig  # the learner in self.sac, set by config.sac
    CHECKPOINT = "flat_sac.pt"  # and buffer.npz

    def __init__(self, obs_low: np.ndarray, obs_high: np.ndarray, config: FlatSACConfig = FlatSACConfig(),
                 seed: int = 0) -> None:
        super().__init__(obs_low, obs_high, config, seed)

    def _explore(self, obs: np.ndarray) -> np.ndarray:
        return self.sac.sample_action(obs)

    def end_episode(self) -> dict[str, float]:
        return {"alpha": self.sac.alpha, **self._last}


__all__ = ["FlatSAC", "FlatSACConfig"]
