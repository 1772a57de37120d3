"""Epsilon-greedy exploration over a continuous action (paper II.E(2)), apart from any learner: DDPG's
:meth:`~hmp.rl.ddpg.DDPG.act` and the MP agent's every driver, whichever base learner it is
(:mod:`hmp.rl.learners`), explore with it."""

from __future__ import annotations

import numpy as np

__all__ = ["epsilon_greedy"]


def epsilon_greedy(learner, obs: np.ndarray, epsilon: float, rng: np.random.Generator) -> np.ndarray:
    """``(act_dim,)`` float32: with probability ``epsilon`` an action drawn uniformly from [-1, 1]^act_dim,
    else ``learner.act_batch(obs)[0]`` (the actor's ``pi(s)``). One ``rng.random()`` draw when
    ``epsilon > 0``, plus ``act_dim`` uniforms when exploring."""
    if epsilon > 0.0 and rng.random() < epsilon:
        return rng.uniform(-1.0, 1.0, size=learner.act_dim).astype(np.float32)
    return learner.act_batch(obs)[0]
