"""Flat TD3 (Fujimoto et al., 2018): a reference learner beside the paper's, not one of them. One
:class:`hmp.rl.TD3` trained continuously through every stage with one replay buffer, as flat DDPG is
(:mod:`hmp.baselines.flat_ddpg`), so that Table II can set a learner of today beside the paper's.

Exploration: uniform random actions in [-1, 1] until the buffer holds ``td3.learning_starts``
transitions (TD3's ``start_timesteps``, SB3's ``learning_starts``), then the actor's action plus
Gaussian noise of std ``td3.exploration_noise``, clipped to [-1, 1].

A checkpoint is two files, neither of which holds a pickled object: ``flat_td3.pt`` and ``buffer.npz``
(:class:`~hmp.baselines.common.LearnerCheckpoint`); the runner writes a checkpoint directory before it
renames it into place.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hmp.agent_interface import Agent
from hmp.rl import TD3, LearnSchedule, TD3Config
from hmp.rl.nstep import NStepWriter

from .common import ActorPolicyArtefact, LearnerCheckpoint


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


class FlatTD3(LearnerCheckpoint, ActorPolicyArtefact, Agent):
    """The agent interface (``hmp.agent_interface.Agent``) around one :class:`hmp.rl.TD3`."""

    LEARNER, CONFIG = "td3", FlatTD3Config  # the policy artefact: this learner's actor (ActorPolicyArtefact)

    name = "td3"
    CHECKPOINT = "flat_td3.pt"  # and buffer.npz (LearnerCheckpoint)

    def __init__(self, obs_low: np.ndarray, obs_high: np.ndarray, config: FlatTD3Config = FlatTD3Config(),
                 seed: int = 0) -> None:
        self.config, self.seed = config, int(seed)
        self.obs_low, self.obs_high = np.asarray(obs_low, np.float32), np.asarray(obs_high, np.float32)
        self.td3 = TD3(len(self.obs_low), 1, config.td3, obs_low=self.obs_low, obs_high=self.obs_high, seed=self.seed)
        self.buffer = self.td3.make_buffer(seed=self.seed + 1)
        self.writer = NStepWriter(self.buffer, config.n_step, config.td3.gamma)
        self.steps = 0
        self._last: dict[str, float] = {}

    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        if not explore:
            return self.td3.act(obs)
        if len(self.buffer) < self.config.td3.learning_starts:
            return self.td3.rng.uniform(-1.0, 1.0, self.td3.act_dim).astype(np.float32)
        return self.td3.act(obs, noise_std=self.config.td3.exploration_noise)

    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        """Store and learn; returns the last update's ``critic_loss``, ``q_mean`` (and ``actor_loss`` on a
        delayed actor step) when this step updated the networks, else ``{}``."""
        self.writer.add(obs, action, reward, next_obs, terminated, truncated)
        self.steps += 1
        if self.config.schedule.due(self.steps):
            m = self.td3.train_from(self.buffer, self.config.schedule.gradient_steps)
            if m:
                self._last.update(m)
                return m
        return {}

    def end_episode(self) -> dict[str, float]:
        return {"exploration_noise": self.config.td3.exploration_noise, **self._last}

    def metrics(self) -> dict:
        return {"n_mps": 0, "current_mp": -1, "mps_used": []}


__all__ = ["FlatTD3", "FlatTD3Config"]
