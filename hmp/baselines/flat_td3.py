"""Flat TD3 (Fujimoto et al., 2018): a reference learner beside the paper's, not one of them. One
:class:`hmp.rl.TD3` trained continuously through every stage with one replay buffer, as flat DDPG is
(:mod:`hmp.baselines.flat_ddpg`), so that Table II can set a learner of today beside the paper's.

Exploration: uniform random actions in [-1, 1] until the buffer holds ``td3.learning_starts``
transitions (TD3's ``start_timesteps``, SB3's ``learning_starts``), then the actor's action plus
Gaussian noise of std ``td3.exploration_noise``, clipped to [-1, 1].

A checkpoint is two files, neither of which holds a pickled object: ``flat_td3.pt`` and ``buffer.npz``
(:class:`~hmp.baselines.flat_agent.FlatLearnerAgent`); the runner writes a checkpoint directory before it
renames it into place.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hmp.rl import TD3, LearnSchedule, TD3Config

from .flat_agent import FlatLearnerAgent


@dataclass(frozen=True)
class FlatTD3Config:
    td3: TD3Config = field(default_factory=TD3Config)  # Table I sizes and rates, TD3's own settings (hmp.rl.td3)
    # as flat DDPG: one update every 4 env steps (TD3 and SB3: every step), so both flat learners make 0.25
    # critic updates per env step
    schedule: LearnSchedule = LearnSchedule(train_every_steps=4, gradient_steps=1)
    n_step: int = 1  # as flat DDPG: one-step targets; issue 41: n-step returns (hmp.rl.nstep)

    def __post_init__(self) -> None:
        if self.n_step < 1:
            raise ValueError("FlatTD3Config.n_step must be >= 1")


class FlatTD3(FlatLearnerAgent):
    """The agent interface (``hmp.agent_interface.Agent``) around one :class:`hmp.rl.TD3`
    (:class:`~hmp.baselines.flat_agent.FlatLearnerAgent`)."""

    name = "td3"
    LEARNER, LEARNER_CLASS, CONFIG = "td3", TD3, FlatTD3Config  # the learner in self.td3, set by config.td3
    CHECKPOINT = "flat_td3.pt"  # and buffer.npz

    def __init__(self, obs_low: np.ndarray, obs_high: np.ndarray, config: FlatTD3Config = FlatTD3Config(),
                 seed: int = 0) -> None:
        super().__init__(obs_low, obs_high, config, seed)

    def _explore(self, obs: np.ndarray) -> np.ndarray:
        return self.td3.act(obs, noise_std=self.config.td3.exploration_noise)

    def end_episode(self) -> dict[str, float]:
        return {"exploration_noise": self.config.td3.exploration_noise, **self._last}


__all__ = ["FlatTD3", "FlatTD3Config"]
