"""Micro-benchmarks of the learners (called by ``hmp bench``; not tests).

Thread count is the caller's job: call ``torch.set_num_threads(1)`` first to measure what a worker
process sees (DESIGN.md §8).
"""

from __future__ import annotations

import time

import numpy as np

from hmp.rl.buffer import ReplayBuffer
from hmp.rl.ddpg import DDPG, DDPGConfig
from hmp.rl.ddqn import DDQN, DDQNConfig
from hmp.rl.td3 import TD3, TD3Config

__all__ = ["ddpg_update_step", "td3_update_step", "time_ddpg_update", "time_ddqn_update"]


def _fill(buf: ReplayBuffer, rng: np.random.Generator, n_actions: int | None = None) -> None:
    n = buf.capacity
    action = (
        rng.integers(0, n_actions, n) if buf.discrete else rng.uniform(-1, 1, (n, buf.action_dim))
    )
    buf.add_batch(
        rng.normal(size=(n, buf.obs_dim)), action, rng.normal(size=n),
        rng.normal(size=(n, buf.obs_dim)), rng.random(n) < 0.05, 1,
        None if buf.mask_dim == 0 else rng.random((n, buf.mask_dim)) < 0.7,
    )


def ddpg_update_step(obs_dim: int = 8, config: DDPGConfig = DDPGConfig(), seed: int = 0, learner=DDPG,
                     lean: bool = True):
    """A callable doing one DDPG training step (sample a batch of ``config.batch_size`` from a filled 10k
    buffer + :meth:`DDPG.update`); defaults = Table I nets (400-300). ``learner``: the class (DDPG or TD3);
    ``lean=False``: the pinned autograd reference of the update (``DDPG.update_reference``)."""
    rng = np.random.default_rng(seed)
    agent = learner(obs_dim, 1, config, seed=seed)
    agent.lean = agent.lean and lean
    buf = ReplayBuffer(10_000, obs_dim, 1, seed=seed)
    _fill(buf, rng)

    def step() -> None:
        agent.update(buf.sample(config.batch_size))

    return step


def td3_update_step(obs_dim: int = 8, config: TD3Config = TD3Config(), seed: int = 0, lean: bool = True):
    """:func:`ddpg_update_step` for TD3 (both critics on every call, the actor and targets on every
    ``policy_delay``-th)."""
    return ddpg_update_step(obs_dim, config, seed, learner=TD3, lean=lean)


def time_ddpg_update(n: int = 200, obs_dim: int = 8, config: DDPGConfig = DDPGConfig(), warmup: int = 10) -> float:
    """Milliseconds per :func:`ddpg_update_step`, averaged over ``n`` steps after ``warmup``."""
    step = ddpg_update_step(obs_dim, config)
    for _ in range(warmup):
        step()
    t0 = time.perf_counter()
    for _ in range(n):
        step()
    return (time.perf_counter() - t0) * 1e3 / n


def time_ddqn_update(n: int = 200, obs_dim: int = 8, n_actions: int = 5, config: DDQNConfig = DDQNConfig(),
                     warmup: int = 10) -> float:
    """Milliseconds per DDQN training step (sample + masked double-Q update), like :func:`time_ddpg_update`."""
    rng = np.random.default_rng(0)
    agent = DDQN(obs_dim, n_actions, config, seed=0)
    buf = ReplayBuffer(10_000, obs_dim, discrete=True, mask_dim=n_actions, seed=0)
    _fill(buf, rng, n_actions)
    for _ in range(warmup):
        agent.update(buf.sample(config.batch_size))
    t0 = time.perf_counter()
    for _ in range(n):
        agent.update(buf.sample(config.batch_size))
    return (time.perf_counter() - t0) * 1e3 / n
