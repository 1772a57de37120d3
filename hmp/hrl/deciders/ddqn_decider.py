"""The paper's decision layer (II.E, eqs. 6-8): a DDQN over the library picks, epsilon-greedily, one of the
MPs available in the state (the others masked out of its argmax); where none is available the fallback
drives. It owns the DDQN (created with the first MP, then grown by one output node per new MP, old weights
kept), its SMDP replay memory (one transition per finished MP run, masks widened as it grows), its learn
schedule and its epsilon (raised again after each new MP, so the new node gets tried), and their save
format. Its settings are :class:`DDQNSettings`, beside ``kind`` in ``decision: {kind: ddqn, ...}``; before
issue 43 they were the agent's ``upper_epsilon``, ``upper_epsilon_after_new_mp`` and ``ddqn_schedule``
(:func:`hmp.hrl.agent_config.upgrade_saved_config` moves them)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hmp.files import load_arrays, load_tensors
from hmp.hrl.deciders.decider import Decider, DecisionView
from hmp.rl import DDQN, EpsilonConfig, LearnSchedule, ReplayBuffer
from hmp.rl.weights import acting_state, load_acting_state

__all__ = ["DDQNDecider", "DDQNSettings"]


@dataclass(frozen=True)
class DDQNSettings:
    """The decision layer's exploration and learning (hmp's; the paper names no schedule): epsilon 1.0 ->
    0.05 over 2000 decisions, and after each new MP at least 0.5 -> 0.05 over the 500 decisions since it was
    added; one gradient step every 8 env steps (the agent's other learners' rate)."""

    epsilon: EpsilonConfig = EpsilonConfig("linear", 1.0, 0.05, 2_000)  # per exploring decision
    epsilon_after_new_mp: EpsilonConfig = EpsilonConfig("linear", 0.5, 0.05, 500)  # per decision since the MP
    schedule: LearnSchedule = LearnSchedule()


class DDQNDecider(Decider):
    """The DDQN decision (module docstring)."""

    kind = "ddqn"
    Settings = DDQNSettings

    def __init__(self, settings: Any, layer: Any, obs_dim: int, obs_low: np.ndarray | None,
                 obs_high: np.ndarray | None, seed: int) -> None:
        super().__init__(settings, layer, obs_dim, obs_low, obs_high, seed)
        self.net_config, self.schedule = layer.manager.ddqn, settings.schedule
        self.obs_dim, self.obs_low, self.obs_high, self.seed = obs_dim, obs_low, obs_high, seed
        self._eps, self._eps_new = settings.epsilon.make(), settings.epsilon_after_new_mp.make()
        self.ddqn: DDQN | None = None
        self.buffer: ReplayBuffer | None = None
        self.n_decisions = 0  # exploring decisions (the epsilon counter)
        self.decisions_at_new_mp: int | None = None

    def _new_ddqn(self, n_actions: int) -> None:
        """The DDQN and its (empty) memory, seeded from the agent's seed: the one place they are built."""
        self.ddqn = DDQN(self.obs_dim, n_actions, self.net_config, self.obs_low, self.obs_high, seed=self.seed + 3)
        self.buffer = self.ddqn.make_buffer(seed=self.seed + 4)

    def adopt(self, previous: Decider) -> None:
        if isinstance(previous, DDQNDecider):
            self.ddqn, self.buffer = previous.ddqn, previous.buffer
            self.n_decisions, self.decisions_at_new_mp = previous.n_decisions, previous.decisions_at_new_mp

    def epsilon(self) -> float:
        eps = self._eps(self.n_decisions)
        if self.decisions_at_new_mp is not None:
            eps = max(eps, self._eps_new(self.n_decisions - self.decisions_at_new_mp))
        return eps

    def choose(self, view: DecisionView, obs: np.ndarray, avail: np.ndarray, explore: bool) -> int | None:
        idx = self._pick(view, obs, avail, self.epsilon() if explore else 0.0)
        if idx is not None and explore:
            self.n_decisions += 1
        return idx

    def _pick(self, view: DecisionView, obs: np.ndarray, avail: np.ndarray, eps: float) -> int | None:
        if not avail.any() or self.ddqn is None:
            return None
        return self.ddqn.act(obs, avail, eps, view.rng)

    def on_option_end(self, s0, index, ret, next_obs, terminated, k, avail) -> None:
        """The SMDP transition ``(s0, o, R, s', terminated, k, mask(s'))`` (no mask after a terminal state)."""
        self.buffer.add(s0, index, ret, next_obs, terminated, k, np.zeros_like(avail) if terminated else avail)

    def on_mp_added(self, n_mps: int) -> None:
        if self.ddqn is None:
            self._new_ddqn(1)
        else:
            self.ddqn.grow(1)
            self.buffer.grow_mask(self.ddqn.n_actions)
        assert self.ddqn.n_actions == n_mps

    def on_library_grown(self) -> None:
        self.decisions_at_new_mp = self.n_decisions

    def learn(self, step: int) -> dict[str, float]:
        ddqn, metrics = self.ddqn, {}
        if self.schedule.due(step) and ddqn is not None and len(self.buffer) >= max(ddqn.config.learning_starts, 1):
            for _ in range(self.schedule.gradient_steps):
                m = ddqn.update(self.buffer.sample(ddqn.config.batch_size))
                metrics.update(ddqn_loss=m["loss"], ddqn_q_mean=m["q_mean"])
        return metrics

    def metrics(self) -> dict[str, Any]:
        return {"ddqn_actions": 0 if self.ddqn is None else self.ddqn.n_actions, "upper_epsilon": self.epsilon()}

    # ------------------------------------------------------------------ save format
    def counters(self) -> dict[str, Any]:
        return {"n_decisions": self.n_decisions, "decisions_at_new_mp": self.decisions_at_new_mp}

    def load_counters(self, counters: dict) -> None:
        self.n_decisions, self.decisions_at_new_mp = int(counters["n_decisions"]), counters["decisions_at_new_mp"]

    def save(self, directory: Path, include_buffers: bool) -> None:
        """``ddqn.pt`` (networks and optimiser) and, with ``include_buffers``, ``upper_buffer.npz``."""
        if self.ddqn is not None:
            torch.save(self.ddqn.state_dict(), directory / "ddqn.pt")
            if include_buffers:
                np.savez(directory / "upper_buffer.npz", **self.buffer.state_dict())

    def load(self, directory: Path) -> None:
        if (directory / "ddqn.pt").exists():
            sd = load_tensors(directory / "ddqn.pt")
            self._new_ddqn(int(sd["n_actions"]))
            self.ddqn.load_state_dict(sd)
            if (directory / "upper_buffer.npz").exists():
                self.buffer.load_state_dict(load_arrays(directory / "upper_buffer.npz"))

    def acting_state(self) -> dict[str, dict]:
        return {} if self.ddqn is None else {"ddqn": acting_state(self.ddqn)}

    def policy_meta(self) -> dict[str, Any]:
        return {"ddqn_actions": None if self.ddqn is None else self.ddqn.n_actions}

    def load_acting_state(self, weights: dict, meta: dict, where: str) -> None:
        if meta["ddqn_actions"] is not None:
            self._new_ddqn(int(meta["ddqn_actions"]))
            load_acting_state(self.ddqn, weights["ddqn"], f"{where}: ddqn")
