"""Flat DDPG baseline (paper III.D(1)): the architecture of one motion primitive (Table I actor/critic),
trained continuously through every stage with one replay buffer and no memory mechanism."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hmp.rl import DDPG, DDPG_EPSILON, DDPGConfig, EpsilonConfig

from .common import atomic_torch_save, load_torch


@dataclass(frozen=True)
class FlatDDPGConfig:
    ddpg: DDPGConfig = field(default_factory=DDPGConfig)  # Table I
    epsilon: EpsilonConfig = DDPG_EPSILON  # per env step, epsilon-greedy (paper II.E(2))
    train_every_steps: int = 4  # not in the paper: one update round every 4 env steps (bounded cost)
    gradient_steps: int = 1  # updates per round: 0.25 updates per env step


class FlatDDPG:
    """The agent interface (see ``hmp.hrl.interface``) around one :class:`hmp.rl.DDPG`."""

    method = "ddpg"

    def __init__(self, obs_low: np.ndarray, obs_high: np.ndarray, config: FlatDDPGConfig = FlatDDPGConfig(),
                 seed: int = 0) -> None:
        self.config, self.seed = config, seed
        self.ddpg = DDPG(len(obs_low), 1, config.ddpg, obs_low=obs_low, obs_high=obs_high, seed=seed)
        self.buffer = self.ddpg.make_buffer(seed=seed + 1)
        self.epsilon = config.epsilon.make()
        self.steps = 0
        self.learning = True
        self._last: dict[str, float] = {}

    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        eps = self.epsilon(self.steps) if explore else 0.0
        return self.ddpg.act(obs, epsilon=eps)

    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        if not self.learning:
            return {}
        self.buffer.add(obs, action, reward, next_obs, terminated)
        self.steps += 1
        if self.steps % self.config.train_every_steps == 0:
            m = self.ddpg.train_from(self.buffer, self.config.gradient_steps)
            if m:
                self._last = m
        return self._last

    def end_episode(self) -> dict[str, float]:
        return {"epsilon": self.epsilon(self.steps), **self._last}

    def set_learning(self, learning: bool) -> None:
        self.learning = learning

    def episode_info(self) -> dict:
        return {"n_mps": 0, "mps_used": ""}

    def current_mp(self) -> int:
        return -1

    def save(self, directory: str | Path) -> None:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        atomic_torch_save({"ddpg": self.ddpg.state_dict(), "buffer": self.buffer.state_dict(), "steps": self.steps},
                          d / "flat_ddpg.pt")

    def load(self, directory: str | Path) -> None:
        state = load_torch(Path(directory) / "flat_ddpg.pt")
        self.ddpg.load_state_dict(state["ddpg"])
        self.buffer.load_state_dict(state["buffer"])
        self.steps = int(state["steps"])


__all__ = ["FlatDDPG", "FlatDDPGConfig"]
