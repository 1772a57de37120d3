"""The one agent interface every hmp method implements (MPs, flat DDPG, flat TD3, tabular Q-learning,
the reference drivers), and the episode loop that drives it.

It is a top-level module, beside :mod:`hmp.config` and :mod:`hmp.files`, because every agent package
(:mod:`hmp.hrl`, :mod:`hmp.baselines`, :mod:`hmp.reference`) and :mod:`hmp.experiments` implement or
drive it, and none of them may import another agent package for it: not :mod:`hmp.hrl` (the
hierarchical agent, which imports torch), nor :mod:`hmp.rl` (the learners' torch building blocks, which
the torch-free reference drivers must not load). It imports only NumPy.

An experiment loop drives any :class:`Agent` the same way (see :func:`run_episode`)::

    obs, info = env.reset(seed=...)
    while True:
        action = agent.act(obs, explore=True)           # np.ndarray (1,) float32 in [-1, 1]
        next_obs, r, terminated, truncated, info = env.step(action)
        agent.observe(obs, action, r, next_obs, terminated, truncated, info)   # store + learn
        obs = next_obs
        if terminated or truncated:
            break
    episode_metrics = agent.end_episode()

Contract:

* ``act(obs, explore)``: the action for ``obs``. ``explore=True`` uses the agent's exploration
  (epsilon-greedy, documented per agent); ``explore=False`` is greedy. ``act`` may keep internal state
  (the running option of a hierarchical agent) and works without ``observe`` (evaluation: act greedily,
  never call ``observe``, the agent does not learn).
* ``observe(obs, action, reward, next_obs, terminated, truncated, info)``: the transition that followed
  the last ``act``; the agent stores it and learns. ``terminated`` / ``truncated`` are gymnasium's
  (a time-out is not a terminal state). ``info`` is the env's info dict (only documented keys are
  read, e.g. ``goal``; never an oracle subtask label for decisions). Returns a (possibly empty) dict
  of scalar metrics of this step: on a step that updated networks, their losses and Q values (keys
  with ``loss``, ``td_error``, ``q_mean``, ``q_value``; a run's TensorBoard log samples them).
* ``end_episode()``: must be called after every episode, learning or not; returns the episode's
  metrics (JSON-able: numbers, strings, lists) and resets per-episode state. Calling it twice is safe.
* ``save(directory)`` writes everything needed to act identically (and, where the agent says so, to
  resume learning) into ``directory``; ``load(directory)`` is a classmethod returning the agent.
* ``metrics()``: the agent's current state for recording (JSON-able), e.g. ``n_mps``, ``current_mp``
  (``-1`` for none/fallback), ``mps_used`` (this episode).
* ``set_stage(name)``: the protocol's stage label, for metadata only (never a decision input).
* ``prepare_stage(env, stage_index)``: called by the runner when a run enters a learning stage (after
  ``set_stage``, with the env set to the stage), again when a resumed run re-enters it; an agent that
  learns from demonstrations (flat DDPG's ``demo``) gathers them there, once. Returns a JSON-able summary
  or ``None``; the default does nothing.
* ``save_checkpoint(directory)``: :meth:`save` plus what resuming needs (replay memories); the experiment
  runner checkpoints with it, so a resumed run continues exactly where the checkpoint was taken.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Agent", "run_episode"]


class Agent(ABC):
    """Abstract agent (module docstring). Subclasses set ``name``."""

    name: str = "agent"

    @abstractmethod
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Action ``(act_dim,)`` float32 for ``obs``."""

    @abstractmethod
    def observe(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
        truncated: bool,
        info: dict[str, Any],
    ) -> dict[str, float]:
        """Store the transition and learn; returns step metrics."""

    @abstractmethod
    def end_episode(self) -> dict[str, Any]:
        """Close the episode; returns its metrics."""

    @abstractmethod
    def save(self, directory: str | Path) -> None:
        """Write the agent to ``directory`` (created if needed)."""

    @classmethod
    @abstractmethod
    def load(cls, directory: str | Path) -> Agent:
        """Read an agent written by :meth:`save`."""

    def metrics(self) -> dict[str, Any]:
        """Current state for recording (JSON-able). The default is an agent without motion primitives':
        none built, none running, none used."""
        return {"n_mps": 0, "current_mp": -1, "mps_used": []}

    def set_stage(self, stage: str) -> None:
        """Told at every stage change of the protocol (a label only: agents must not use it to decide)."""

    def prepare_stage(self, env, stage_index: int) -> dict | None:
        """At the start of a learning stage (module docstring); nothing by default."""
        return None

    def save_checkpoint(self, directory: str | Path) -> None:
        """Like :meth:`save`, plus whatever resuming learning needs (replay memories); ``load`` reads both."""
        self.save(directory)


def run_episode(env, agent: Agent, *, explore: bool = True, learn: bool = True, seed: int | None = None,
                max_steps: int | None = None) -> dict[str, Any]:
    """Run one episode of ``agent`` in a gymnasium ``env``; returns the episode's metrics.

    ``learn=False`` never calls ``observe`` (evaluation). The result merges the env-side numbers
    (``return``, ``steps``, ``goal``, ``collision``, ``truncated``, ``progress_m``) with
    :meth:`Agent.end_episode`.
    """
    obs, info = env.reset(seed=seed)
    ret, steps, terminated, truncated = 0.0, 0, False, False
    while True:
        action = agent.act(obs, explore=explore)
        next_obs, reward, terminated, truncated, info = env.step(action)
        if learn:
            agent.observe(obs, action, reward, next_obs, terminated, truncated, info)
        ret += float(reward)
        steps += 1
        obs = next_obs
        if terminated or truncated or (max_steps is not None and steps >= max_steps):
            break
    out = {
        "return": ret,
        "steps": steps,
        "goal": bool(info.get("goal", False)),
        "collision": bool(info.get("collision", False)),
        "truncated": bool(truncated),
        "progress_m": float(info.get("progress_m", float("nan"))),
    }
    out.update(agent.end_episode())
    return out
