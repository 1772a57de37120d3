"""Flat DDPG baseline (paper III.D(1)): the architecture of one motion primitive (Table I actor/critic),
trained continuously through every stage with one replay buffer and no memory mechanism."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hmp.agent_interface import Agent
from hmp.config import config_from_dict, config_to_dict
from hmp.files import atomic_savez, one_line
from hmp.rl import DDPG, DDPG_EPSILON, DDPGConfig, EpsilonConfig, LearnSchedule
from hmp.rl.buffer import ReplayBuffer, concat_batches
from hmp.rl.exploration import EZGreedy, EZGreedyConfig, ParamNoise, ParamNoiseConfig
from hmp.rl.nstep import NStepWriter
from hmp.rl.prioritized import PrioritizedConfig, PrioritizedReplayBuffer
from hmp.rl.weights import atomic_torch_save

from . import demonstrations
from .common import ActorPolicyArtefact, CheckpointError, load_replay_memory, load_torch, upgrade_flat_config


@dataclass(frozen=True)
class FlatDDPGConfig:
    ddpg: DDPGConfig = field(default_factory=DDPGConfig)  # Table I
    epsilon: EpsilonConfig = DDPG_EPSILON  # per env step, epsilon-greedy (paper II.E(2))
    # not in the paper: one update every 4 env steps (bounded cost), 0.25 updates per env step
    schedule: LearnSchedule = LearnSchedule(train_every_steps=4, gradient_steps=1)
    n_step: int = 1  # not in the paper (one-step targets, eq. 2); issue 41: n-step returns (hmp.rl.nstep)
    # not in the paper (uniform replay); issue 41: prioritized replay when enabled (hmp.rl.prioritized)
    prioritized: PrioritizedConfig = field(default_factory=PrioritizedConfig)
    # not in the paper (one-step epsilon-greedy); issue 41: exploring actions held for a zeta-drawn number of
    # steps when enabled (hmp.rl.exploration.EZGreedy)
    ez: EZGreedyConfig = field(default_factory=EZGreedyConfig)
    # not in the paper; issue 41: epsilon-greedy over a perturbed actor, one perturbation an episode, its
    # scale adapted (Plappert et al., 2018; hmp.rl.exploration.ParamNoise)
    param_noise: ParamNoiseConfig = field(default_factory=ParamNoiseConfig)
    # not in the paper (eqs. 9-13 as they are); issue 41: the learner stores reward * reward_scale (the
    # episode's return and every metric stay the env's), a stability lever for DDPG (Henderson et al., 2018)
    reward_scale: float = 1.0
    # not in the paper (no demonstrations); issue 41's labelled hybrid: the causal rule's episodes in a buffer
    # of their own, mixed into every update, with a Q-filtered cloning term where set (hmp.baselines.demonstrations)
    demo: demonstrations.DemoConfig = field(default_factory=demonstrations.DemoConfig)

    def __post_init__(self) -> None:
        if self.n_step < 1:
            raise ValueError("FlatDDPGConfig.n_step must be >= 1")
        if not self.reward_scale > 0:
            raise ValueError("FlatDDPGConfig.reward_scale must be > 0")
        if self.ez.enabled and self.param_noise.enabled:
            raise ValueError("FlatDDPGConfig: ez and param_noise are two explorations; enable one")


class FlatDDPG(ActorPolicyArtefact, Agent):
    """The agent interface (``hmp.agent_interface.Agent``) around one :class:`hmp.rl.DDPG`."""

    LEARNER, CONFIG = "ddpg", FlatDDPGConfig  # the policy artefact: this learner's actor (ActorPolicyArtefact)

    name = "ddpg"

    def __init__(self, obs_low: np.ndarray, obs_high: np.ndarray, config: FlatDDPGConfig = FlatDDPGConfig(),
                 seed: int = 0) -> None:
        self.config, self.seed = config, seed
        self.ddpg = DDPG(len(obs_low), 1, config.ddpg, obs_low=obs_low, obs_high=obs_high, seed=seed)
        self.buffer = (PrioritizedReplayBuffer(config.ddpg.buffer_size, len(obs_low), 1, config.prioritized, seed=seed + 1)
                       if config.prioritized.enabled else self.ddpg.make_buffer(seed=seed + 1))
        self.writer = NStepWriter(self.buffer, config.n_step, config.ddpg.gamma)
        self.epsilon = config.epsilon.make()
        self.ez = EZGreedy(config.ez, 1) if config.ez.enabled else None
        self.param_noise = ParamNoise(config.param_noise, seed + 3) if config.param_noise.enabled else None
        self.obs_low, self.obs_high = np.asarray(obs_low, np.float32), np.asarray(obs_high, np.float32)
        self.steps = 0
        self._last: dict[str, float] = {}
        if config.demo.enabled and config.prioritized.enabled:
            raise ValueError("FlatDDPGConfig.demo needs uniform replay (prioritized.enabled: false)")
        self.demos = ReplayBuffer(config.demo.capacity, len(obs_low), 1, seed=seed + 2) if config.demo.enabled else None
        self.demo_writer = NStepWriter(self.demos, config.n_step, config.ddpg.gamma) if self.demos is not None else None
        self.demo_stages: list[dict] = []  # each learning stage's collection (demonstrations.collect's summary)

    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        eps = self.epsilon(self.steps) if explore else 0.0
        if explore and self.ez is not None:  # the same exploration RNG as DDPG.act's
            return self.ez.act(self.ddpg, obs, eps, self.ddpg.rng)
        if explore and self.param_noise is not None:
            return self.param_noise.act(self.ddpg, obs, eps, self.ddpg.rng)
        return self.ddpg.act(obs, epsilon=eps)

    def prepare_stage(self, env, stage_index: int) -> dict | None:
        """With demonstrations (``config.demo``): the causal rule drives the stage's episodes into the
        demonstration buffer, once per learning stage (a resumed run has them in its checkpoint). Returns the
        collection's summary, or ``None`` when there was nothing to do."""
        if self.demos is None or any(d["stage_index"] == stage_index for d in self.demo_stages):
            return None
        def store(obs, action, reward, next_obs, terminated, truncated):
            self.demo_writer.add(obs, action, self._stored_reward(reward), next_obs, terminated, truncated)

        summary = demonstrations.collect(env, self.config.demo, self.seed, stage_index, store)
        self.demo_stages.append(summary)
        return summary

    def _stored_reward(self, reward: float) -> float:
        """What the replay memories store: ``reward * reward_scale`` (at 1.0 the env's reward, bit for bit)."""
        return reward * self.config.reward_scale if self.config.reward_scale != 1.0 else reward

    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        """Store and learn; returns the last update's ``critic_loss``, ``actor_loss``, ``q_mean`` when this
        step updated the networks, else ``{}``."""
        self.writer.add(obs, action, self._stored_reward(reward), next_obs, terminated, truncated)
        self.steps += 1
        if self.param_noise is not None:
            self._adapt_param_noise()
        if self.config.schedule.due(self.steps):
            m = self._learn()
            if m:
                self._last = m
                return m
        return {}

    def _adapt_param_noise(self) -> None:
        """Every ``param_noise.adapt_every_steps`` steps, once the buffer holds a batch of states: the
        noise's adaptation on states drawn (by the noise's own generator) from the replay memory."""
        c = self.config.param_noise
        if self.steps % c.adapt_every_steps or len(self.buffer) < c.batch_size:
            return
        idx = self.param_noise.rng.integers(0, len(self.buffer), size=c.batch_size)
        self.param_noise.adapt(self.ddpg, self.buffer.obs[idx])

    def _learn(self) -> dict[str, float] | None:
        """``schedule.gradient_steps`` updates once the buffer holds ``learning_starts`` rows: uniform batches
        (:meth:`DDPG.train_from`) or, with prioritized replay, drawn by priority and weighted."""
        if self.demos is not None:
            return self._learn_with_demonstrations()
        if not self.config.prioritized.enabled:
            return self.ddpg.train_from(self.buffer, self.config.schedule.gradient_steps)
        if len(self.buffer) < max(self.config.ddpg.learning_starts, 1):
            return None
        m = None
        for _ in range(self.config.schedule.gradient_steps):
            batch, idx, w = self.buffer.sample_prioritized(self.config.ddpg.batch_size,
                                                           self.config.prioritized.beta(self.ddpg.n_updates))
            m, td = self.ddpg.update_weighted(batch, w)
            self.buffer.update_priorities(idx, td)
        return m

    def _learn_with_demonstrations(self) -> dict[str, float] | None:
        """Each update: the agent's batch plus ``demo.batch_size`` demonstration rows (critic and policy
        gradient on both), and, with ``demo.cloning_weight``, the Q-filtered cloning term on the demonstration
        rows (``DDPG.own_action_targets``). As :meth:`_learn`, once the agent's own buffer holds
        ``learning_starts`` rows."""
        c = self.config
        if len(self.buffer) < max(c.ddpg.learning_starts, 1) or len(self.demos) == 0:
            return None
        m = None
        for _ in range(c.schedule.gradient_steps):
            demo = self.demos.sample(c.demo.batch_size)
            batch = concat_batches(self.buffer.sample(c.ddpg.batch_size), demo)
            cloning = self.ddpg.own_action_targets(demo) if c.demo.cloning_weight > 0 else None
            m = self.ddpg.update_with_cloning(batch, cloning, c.demo.cloning_weight)
        return m

    def end_episode(self) -> dict[str, float]:
        if self.ez is not None:  # no hold spans two episodes (nor a checkpoint, written between them)
            self.ez.reset()
        if self.param_noise is not None:  # a new perturbation each episode; none in a checkpoint
            self.param_noise.reset()
            return {"epsilon": self.epsilon(self.steps), "param_noise_std": self.param_noise.std, **self._last}
        return {"epsilon": self.epsilon(self.steps), **self._last}

    CHECKPOINT_FORMAT = 2  # 2: networks in flat_ddpg.pt (tensors and plain data), replay memory in buffer.npz

    def save(self, directory: str | Path) -> None:
        """``flat_ddpg.pt``: tensors, lists and numbers only (``torch.load(weights_only=True)`` reads it);
        ``buffer.npz``: the replay memory (and any steps the n-step writer holds back) as NumPy arrays. Both written atomically."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        atomic_savez(d / "buffer.npz", {**self.buffer.state_dict(), **self.writer.state_dict()})
        if self.demos is not None:
            atomic_savez(d / "demos.npz", {**self.demos.state_dict(), **self.demo_writer.state_dict()})
        atomic_torch_save({"format": self.CHECKPOINT_FORMAT, "config": config_to_dict(self.config), "seed": self.seed,
                           "obs_low": self.obs_low.tolist(), "obs_high": self.obs_high.tolist(),
                           "ddpg": self.ddpg.state_dict(), "steps": self.steps,
                           "demo_stages": self.demo_stages,
                           "param_noise": None if self.param_noise is None else self.param_noise.state_dict()},
                          d / "flat_ddpg.pt")

    @classmethod
    def load(cls, directory: str | Path) -> "FlatDDPG":
        path = Path(directory) / "flat_ddpg.pt"
        state = load_torch(path)
        try:
            if state.get("format") != cls.CHECKPOINT_FORMAT:
                raise ValueError(f"format {state.get('format')!r}, expected {cls.CHECKPOINT_FORMAT}")
            agent = cls(np.asarray(state["obs_low"], np.float32), np.asarray(state["obs_high"], np.float32),
                        config_from_dict(cls.CONFIG, upgrade_flat_config(state["config"])), int(state["seed"]))
            agent.ddpg.load_state_dict(state["ddpg"])
            agent.steps = int(state["steps"])
            agent.demo_stages = list(state.get("demo_stages", []))
            if agent.param_noise is not None:
                agent.param_noise.load_state_dict(state["param_noise"])
        except (AttributeError, KeyError, TypeError, ValueError, RuntimeError) as exc:
            raise CheckpointError(f"{path}: corrupt checkpoint ({one_line(exc)})") from None
        load_replay_memory(Path(directory) / "buffer.npz", agent.buffer, agent.writer)
        if agent.demos is not None:
            load_replay_memory(Path(directory) / "demos.npz", agent.demos, agent.demo_writer)
        return agent


__all__ = ["FlatDDPG", "FlatDDPGConfig"]
