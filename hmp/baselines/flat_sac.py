"""Flat SAC (Haarnoja et al., 2018): issue 41's exploration-and-stability candidate, a reference learner
beside the paper's, not one of them. One :class:`hmp.rl.SAC` trained continuously through every stage with
one replay buffer, as flat DDPG and flat TD3 are.

Exploration: uniform random actions in [-1, 1] until the buffer holds ``sac.learning_starts`` transitions
(CleanRL's ``learning_starts``), then a draw from the squashed Gaussian policy; there is no epsilon, the
temperature ``alpha`` sets how widely it explores. Greedy acting (evaluation, probes) takes ``tanh(mu(s))``.

A checkpoint is ``flat_sac.pt`` and ``buffer.npz`` (:class:`~hmp.baselines.common.LearnerCheckpoint`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hmp.agent_interface import Agent
from hmp.rl import LearnSchedule
from hmp.rl.nstep import NStepWriter
from hmp.rl.sac import SAC, SACConfig

from .common import ActorPolicyArtefact, LearnerCheckpoint


@dataclass(frozen=True)
class FlatSACConfig:
    sac: SACConfig = field(default_factory=SACConfig)  # Table I sizes and rates, SAC's own settings (hmp.rl.sac)
    # as flat DDPG and TD3: one update every 4 env steps (SAC and CleanRL: every step), 0.25 a step
    schedule: LearnSchedule = LearnSchedule(train_every_steps=4, gradient_steps=1)
    n_step: int = 1  # as flat DDPG: one-step targets

    def __post_init__(self) -> None:
        if self.n_step < 1:
            raise ValueError("FlatSACConfig.n_step must be >= 1")


class FlatSAC(LearnerCheckpoint, ActorPolicyArtefact, Agent):
    """The agent interface (``hmp.agent_interface.Agent``) around one :class:`hmp.rl.SAC`."""

    LEARNER, CONFIG = "sac", FlatSACConfig  # the policy artefact: this learner's actor (ActorPolicyArtefact)
    CHECKPOINT = "flat_sac.pt"  # and buffer.npz (LearnerCheckpoint)

    name = "sac"

    def __init__(self, obs_low: np.ndarray, obs_high: np.ndarray, config: FlatSACConfig = FlatSACConfig(),
                 seed: int = 0) -> None:
        self.config, self.seed = config, int(seed)
        self.obs_low, self.obs_high = np.asarray(obs_low, np.float32), np.asarray(obs_high, np.float32)
        self.sac = SAC(len(self.obs_low), 1, config.sac, obs_low=self.obs_low, obs_high=self.obs_high, seed=self.seed)
        self.buffer = self.sac.make_buffer(seed=self.seed + 1)
        self.writer = NStepWriter(self.buffer, config.n_step, config.sac.gamma)
        self.steps = 0
        self._last: dict[str, float] = {}

    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        if not explore:
            return self.sac.act(obs)
        if len(self.buffer) < self.config.sac.learning_starts:
            return self.sac.rng.uniform(-1.0, 1.0, self.sac.act_dim).astype(np.float32)
        return self.sac.sample_action(obs)

    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        """Store and learn; returns the last update's ``critic_loss``, ``q_mean``, ``actor_loss``, ``alpha``
        and ``entropy`` when this step updated the networks, else ``{}``."""
        self.writer.add(obs, action, reward, next_obs, terminated, truncated)
        self.steps += 1
        if self.config.schedule.due(self.steps):
            m = self.sac.train_from(self.buffer, self.config.schedule.gradient_steps)
            if m:
                self._last = m
                return m
        return {}

    def end_episode(self) -> dict[str, float]:
        return {"alpha": self.sac.alpha, **self._last}

    def metrics(self) -> dict:
        return {"n_mps": 0, "current_mp": -1, "mps_used": []}


__all__ = ["FlatSAC", "FlatSACConfig"]
