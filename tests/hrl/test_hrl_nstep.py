"""n-step returns in the MP agent's execution layer (hmp.hrl.replay, issue 41): the fallback's rows are the
flat learners', an MP's rows are cut where its stretch of received steps breaks off, nothing is pending at an
episode's end, and a checkpoint mid-episode with steps pending is refused."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from hmp.hrl import HierarchicalAgent, HierarchicalConfig
from hmp.hrl.quick import toy_config
from hmp.hrl.replay import ExecutionReplay
from hmp.options import PointMassRoadEnv
from hmp.rl import ReplayBuffer


def _obs(i: int) -> np.ndarray:
    return np.full(2, float(i), np.float32)


def test_an_mps_rows_are_cut_where_its_stretch_of_steps_breaks_off():
    fallback = ReplayBuffer(16, 2, 1, seed=0)
    mp = SimpleNamespace(id=7, buffer=ReplayBuffer(16, 2, 1, seed=1))
    replay = ExecutionReplay(3, gamma=0.5)
    for i, r in enumerate([1.0, 2.0, 3.0, 4.0, 5.0]):  # the MP receives steps 0, 1 and 3; step 4 terminates
        replay.store(fallback, [mp] if i in (0, 1, 3) else [], _obs(i), [i / 10], r, _obs(i + 1), i == 4, False)
    fb = fallback.ordered()
    np.testing.assert_allclose(fb.reward, [2.75, 4.5, 6.25, 6.5, 5.0])  # the flat learners' rows (tests/rl/test_nstep.py)
    np.testing.assert_array_equal(fb.k, [3, 3, 3, 2, 1])
    rows = mp.buffer.ordered()
    # steps 0-1 stored at step 2 (1 + .5*2, then 2), bootstrapping from s2; step 3 stored at step 4, from s4
    np.testing.assert_allclose(rows.reward, [2.0, 2.0, 4.0])
    np.testing.assert_array_equal(rows.k, [2, 1, 1])
    np.testing.assert_array_equal(rows.obs[:, 0], [0, 1, 3])
    np.testing.assert_array_equal(rows.next_obs[:, 0], [2, 2, 4])
    assert not rows.terminated.any() and replay.pending() == 0


def _drive(agent, env, seed: int, steps: int | None = None):
    """Explore and learn from ``env.reset(seed)``; the (reward, terminated) of every step."""
    obs, _ = env.reset(seed=seed)
    seen = []
    while steps is None or len(seen) < steps:
        a = agent.act(obs)
        nxt, r, term, trunc, info = env.step(a)
        agent.observe(obs, a, r, nxt, term, trunc, info)
        seen.append((r, term))
        obs = nxt
        if term or trunc:
            break
    return seen


def test_the_mp_agents_fallback_stores_n_step_rows_and_nothing_is_pending_at_the_episodes_end():
    config = dataclasses.replace(toy_config(), n_step=3)
    agent = HierarchicalAgent.from_env(PointMassRoadEnv(), config, seed=0)
    seen = _drive(agent, PointMassRoadEnv(), seed=3)
    assert agent.replay.pending() == 0
    rows = agent.manager.fallback_buffer.ordered()
    g, n = agent.manager.fallback.config.gamma, len(seen)
    assert len(rows.k) == n
    np.testing.assert_array_equal(rows.k, [min(3, n - t) for t in range(n)])
    want = [sum(g ** i * seen[t + i][0] for i in range(min(3, n - t))) for t in range(n)]
    np.testing.assert_allclose(rows.reward, want, rtol=1e-5)
    one_step = HierarchicalAgent.from_env(PointMassRoadEnv(), toy_config(), seed=0)
    _drive(one_step, PointMassRoadEnv(), seed=3)
    assert set(one_step.manager.fallback_buffer.ordered().k) == {1}  # the default: the paper's one-step rows


def test_a_checkpoint_with_steps_pending_is_refused_and_n_step_is_checked(tmp_path):
    agent = HierarchicalAgent.from_env(PointMassRoadEnv(), dataclasses.replace(toy_config(), n_step=3), seed=0)
    _drive(agent, PointMassRoadEnv(), seed=3, steps=2)
    with pytest.raises(ValueError, match="n-step steps are pending mid-episode"):
        agent.save_checkpoint(tmp_path / "ckpt")
    agent.end_episode()  # the caller stopped early: the pending rows are stored, truncated
    assert agent.replay.pending() == 0 and len(agent.manager.fallback_buffer) == 2
    agent.save_checkpoint(tmp_path / "ckpt")
    with pytest.raises(ValueError, match=r"HierarchicalConfig.n_step must be an integer >= 1, got 0"):
        HierarchicalConfig(n_step=0)
