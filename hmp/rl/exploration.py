"""Epsilon-greedy exploration over a continuous action (paper II.E(2)), apart from any learner: DDPG's
:meth:`~hmp.rl.ddpg.DDPG.act` and the MP agent's every driver, whichever base learner it is
(:mod:`hmp.rl.learners`), explore with it. And :class:`EZGreedy`, its temporally extended form (flat DDPG's
``ez`` setting, issue 41)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["EZGreedy", "EZGreedyConfig", "epsilon_greedy"]


def epsilon_greedy(learner, obs: np.ndarray, epsilon: float, rng: np.random.Generator) -> np.ndarray:
    """``(act_dim,)`` float32: with probability ``epsilon`` an action drawn uniformly from [-1, 1]^act_dim,
    else ``learner.act_batch(obs)[0]`` (the actor's ``pi(s)``). One ``rng.random()`` draw when
    ``epsilon > 0``, plus ``act_dim`` uniforms when exploring."""
    if epsilon > 0.0 and rng.random() < epsilon:
        return rng.uniform(-1.0, 1.0, size=learner.act_dim).astype(np.float32)
    return learner.act_batch(obs)[0]


@dataclass(frozen=True)
class EZGreedyConfig:
    """Temporally extended epsilon-greedy, "ez-greedy" (Dabney, Ostrovski and Barreto, ICLR 2021): with
    probability epsilon an exploring action is drawn uniformly, as in epsilon-greedy, and then held for ``n``
    steps, ``n`` drawn from a zeta distribution ``p(n) ~ n**-mu`` on ``1..max_steps``. Off by default (the
    paper's epsilon-greedy, II.E(2)); issue 41's exploration lever."""

    enabled: bool = False
    mu: float = 2.0  # Dabney et al.'s exponent
    max_steps: int = 10  # the longest hold: 1 s of 0.1 s steps (Dabney et al. cap it too, at 10,000 frames)

    def __post_init__(self) -> None:
        if self.mu <= 0:
            raise ValueError("EZGreedyConfig.mu must be > 0")
        if self.max_steps < 1:
            raise ValueError("EZGreedyConfig.max_steps must be >= 1")

    def durations(self) -> np.ndarray:
        """``p(n)`` for ``n = 1..max_steps``."""
        w = np.arange(1, self.max_steps + 1, dtype=np.float64) ** -self.mu
        return w / w.sum()


class EZGreedy:
    """ez-greedy's state within an episode: the held action and how many more steps it is held. Between an
    exploring draw and its last step the learner is not consulted; :meth:`reset` (at every episode's end)
    drops a hold, so nothing of it spans episodes and a checkpoint between episodes needs none of it."""

    def __init__(self, config: EZGreedyConfig, act_dim: int) -> None:
        self.config, self.act_dim = config, int(act_dim)
        self._p = config.durations()
        self.held: np.ndarray | None = None
        self.left = 0

    def act(self, learner, obs: np.ndarray, epsilon: float, rng: np.random.Generator) -> np.ndarray:
        """``(act_dim,)`` float32: the held action while a hold lasts; else, as :func:`epsilon_greedy`, one
        ``rng.random()`` draw and with probability ``epsilon`` a new hold (its duration, then ``act_dim``
        uniforms, from ``rng``), or the policy's action."""
        if self.left > 0:
            self.left -= 1
            return self.held.copy()
        if epsilon > 0.0 and rng.random() < epsilon:
            n = 1 + int(rng.choice(len(self._p), p=self._p))
            self.held = rng.uniform(-1.0, 1.0, size=self.act_dim).astype(np.float32)
            self.left = n - 1
            return self.held.copy()
        return learner.act_batch(obs)[0]

    def reset(self) -> None:
        self.held, self.left = None, 0
