"""What flat TD3 and flat SAC share (:class:`FlatLearnerAgent`): one off-policy learner trained continuously
through every stage from one replay buffer (n-step rows when asked), uniform random actions until the buffer
holds ``learning_starts`` rows, its checkpoint and its policy artefact. Flat DDPG keeps its own loop
(epsilon-greedy, prioritized replay, ez-greedy) and checkpoint format, which every committed run saved."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from hmp.agent_interface import Agent
from hmp.config import config_from_dict, config_to_dict
from hmp.files import atomic_savez, one_line
from hmp.rl.nstep import NStepWriter
from hmp.rl.weights import atomic_torch_save

from .common import ActorPolicyArtefact, CheckpointError, load_replay_memory, load_torch, upgrade_flat_config


class FlatLearnerAgent(ActorPolicyArtefact, Agent):
    """The agent interface around one learner of class ``LEARNER_CLASS``, kept in the attribute named
    ``LEARNER`` and configured by ``config.<LEARNER>``; ``config`` also has ``schedule`` and ``n_step``. A
    subclass sets ``name``, ``LEARNER``, ``LEARNER_CLASS``, ``CONFIG`` and ``CHECKPOINT``, and says how it
    explores once learning has started (:meth:`_explore`) and what an episode reports (``end_episode``).

    A checkpoint is two files, neither of which holds a pickled object. ``CHECKPOINT`` holds the settings,
    seed, observation bounds, the learner's ``state_dict()`` under the key ``LEARNER``, the step counter and
    the last update's metrics (``torch.load(weights_only=True)``); ``buffer.npz`` the replay memory and
    whatever the n-step writer holds back (``np.load(allow_pickle=False)``). Each is written atomically."""

    BUFFER = "buffer.npz"
    LEARNER: str
    LEARNER_CLASS: type
    CHECKPOINT: str

    def __init__(self, obs_low: np.ndarray, obs_high: np.ndarray, config, seed: int = 0) -> None:
        self.config, self.seed = config, int(seed)
        self.obs_low, self.obs_high = np.asarray(obs_low, np.float32), np.asarray(obs_high, np.float32)
        learner = self.LEARNER_CLASS(len(self.obs_low), 1, self._learner_config, obs_low=self.obs_low,
                                     obs_high=self.obs_high, seed=self.seed)
        setattr(self, self.LEARNER, learner)
        self.buffer = learner.make_buffer(seed=self.seed + 1)
        self.writer = NStepWriter(self.buffer, config.n_step, self._learner_config.gamma)
        self.steps = 0
        self._last: dict[str, float] = {}

    @property
    def _learner_config(self):
        return getattr(self.config, self.LEARNER)

    @property
    def _learner(self):
        return getattr(self, self.LEARNER)

    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        if not explore:
            return self._learner.act(obs)
        if len(self.buffer) < self._learner_config.learning_starts:
            return self._learner.rng.uniform(-1.0, 1.0, self._learner.act_dim).astype(np.float32)
        return self._explore(obs)

    def _explore(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        """Store and learn; returns the last update's metrics when this step updated the networks (each key
        kept in ``_last`` until an update reports it again), else ``{}``."""
        self.writer.add(obs, action, reward, next_obs, terminated, truncated)
        self.steps += 1
        if self.config.schedule.due(self.steps):
            m = self._learner.train_from(self.buffer, self.config.schedule.gradient_steps)
            if m:
                self._last.update(m)
                return m
        return {}

    # --- checkpoints: no pickled objects (class docstring) ----------------------------------------------
    def save(self, directory: str | Path) -> None:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        atomic_torch_save({"config": config_to_dict(self.config), "seed": self.seed,
                           "obs_low": torch.from_numpy(self.obs_low.copy()),
                           "obs_high": torch.from_numpy(self.obs_high.copy()),
                           self.LEARNER: self._learner.state_dict(), "steps": self.steps,
                           "last": dict(self._last)}, d / self.CHECKPOINT)
        atomic_savez(d / self.BUFFER, {**self.buffer.state_dict(), **self.writer.state_dict()})

    @classmethod
    def load(cls, directory: str | Path):
        d = Path(directory)
        path = d / cls.CHECKPOINT
        for p in (path, d / cls.BUFFER):
            if not p.is_file():
                raise CheckpointError(f"{p}: checkpoint not found")
        state = load_torch(path)  # tensors and plain data only (hmp.files)
        try:
            agent = cls(state["obs_low"].numpy(), state["obs_high"].numpy(),
                        config_from_dict(cls.CONFIG, upgrade_flat_config(state["config"])), int(state["seed"]))
            agent._learner.load_state_dict(state[cls.LEARNER])
            agent.steps, agent._last = int(state["steps"]), dict(state["last"])
        except Exception as exc:  # missing keys, wrong sizes
            raise CheckpointError(f"{path}: corrupt checkpoint ({one_line(exc)})") from None
        load_replay_memory(d / cls.BUFFER, agent.buffer, agent.writer)
        return agent


__all__ = ["FlatLearnerAgent"]
