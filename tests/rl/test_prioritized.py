"""Prioritized replay (hmp.rl.prioritized, issue 41) against hand-worked sums, draws and importance weights,
and flat DDPG on it: weighted updates, priorities from the TD errors, a checkpoint that resumes the draws."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hmp.baselines import FlatDDPG, FlatDDPGConfig
from hmp.rl import DDPG, DDPGConfig, LearnSchedule
from hmp.rl.prioritized import PrioritizedConfig, PrioritizedReplayBuffer, SumTree

LINEAR = PrioritizedConfig(enabled=True, alpha=1.0, eps=1e-12)  # priorities = |TD errors|


def test_sum_tree_finds_the_leaf_whose_prefix_interval_holds_the_value():
    tree = SumTree(4)
    tree.set(np.arange(4), np.array([1.0, 2.0, 3.0, 4.0]))
    assert tree.total == 10.0 and tree.size == 4
    np.testing.assert_array_equal(tree.find(np.array([0.0, 0.99, 1.0, 2.99, 3.0, 5.99, 6.0, 9.99])),
                                  [0, 0, 1, 1, 2, 2, 3, 3])
    tree.set(np.array([2, 2]), np.array([0.0, 0.0]))  # a repeated index sets once
    assert tree.total == 7.0 and tree.find(np.array([3.0]))[0] == 3
    assert SumTree(5).size == 8 and SumTree(1).size == 1


def _buffer(n: int, config=LINEAR, capacity=8) -> PrioritizedReplayBuffer:
    buf = PrioritizedReplayBuffer(capacity, 2, 1, config, seed=0)
    for i in range(n):
        buf.add(np.full(2, i, np.float32), [0.0], 0.0, np.zeros(2, np.float32), False)
    return buf


def test_new_rows_get_the_largest_priority_and_draws_follow_the_priorities():
    buf = _buffer(4)
    np.testing.assert_array_equal(buf.tree.leaves()[:4], [1, 1, 1, 1])
    buf.update_priorities(np.arange(4), np.array([1.0, 0.0, 0.0, 3.0]))
    buf.add(np.full(2, 4, np.float32), [0.0], 0.0, np.zeros(2, np.float32), False)
    assert buf.tree.leaves()[4] == pytest.approx(3.0)  # the largest seen so far
    buf.update_priorities(np.array([4]), np.array([0.0]))
    drawn = np.concatenate([buf.sample_prioritized(64, 0.0)[1] for _ in range(50)])
    assert set(drawn.tolist()) <= {0, 3}
    assert np.mean(drawn == 3) == pytest.approx(0.75, abs=0.03)  # 3 : 1; stratified draws sit close to it


def test_importance_weights_are_n_p_to_the_minus_beta_over_the_batch_largest():
    buf = _buffer(2)
    buf.update_priorities(np.arange(2), np.array([1.0, 3.0]))  # P = 1/4, 3/4
    batch, idx, w = buf.sample_prioritized(32, beta=1.0)
    # (2 * 1/4)**-1 = 2 and (2 * 3/4)**-1 = 2/3: divided by the largest, 1 and 1/3
    np.testing.assert_allclose(w, np.where(idx == 0, 1.0, 1.0 / 3.0), rtol=1e-6)
    np.testing.assert_array_equal(batch.obs[:, 0], idx)
    _, idx0, w0 = buf.sample_prioritized(32, beta=0.0)
    assert np.all(w0 == 1.0)
    assert PrioritizedConfig(beta_start=0.4, beta_updates=100).beta(50) == pytest.approx(0.7)
    assert PrioritizedConfig(beta_updates=100).beta(1000) == 1.0


def test_state_dict_round_trip_resumes_the_same_draws():
    buf = _buffer(6)
    buf.update_priorities(np.arange(6), np.array([0.5, 1.0, 2.0, 0.1, 4.0, 0.2]))
    again = PrioritizedReplayBuffer(8, 2, 1, LINEAR, seed=99)
    again.load_state_dict(buf.state_dict())
    assert again.max_priority == buf.max_priority == pytest.approx(4.0)
    for _ in range(3):
        a, b = buf.sample_prioritized(16, 0.5), again.sample_prioritized(16, 0.5)
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(a[2], b[2])


def test_weighted_update_with_unit_weights_is_the_plain_update_and_reports_td_errors():
    a = DDPG(2, 1, DDPGConfig(actor_hidden=(8,), critic_hidden=(8,)), seed=3)
    b, c = a.clone(), a.clone()
    buf = _buffer(8)
    batch = buf.sample(8)
    y = a.compute_targets(batch)
    with torch.no_grad():
        q = a.critic(torch.from_numpy(batch.obs), torch.from_numpy(batch.action))
    m, td = b.update_weighted(batch, np.ones(8, np.float32))
    ref = a.update_reference(batch)
    assert m["critic_loss"] == pytest.approx(ref["critic_loss"], rel=1e-6)
    np.testing.assert_allclose(td, (y - q).abs().numpy(), rtol=1e-6)
    for pa, pb in zip(a.critic.parameters(), b.critic.parameters()):
        torch.testing.assert_close(pa, pb)
    # a zero weight takes a row out of the critic's loss
    w = np.zeros(8, np.float32)
    w[0] = 1.0
    m0, _ = c.update_weighted(batch, w)
    assert m0["critic_loss"] == pytest.approx(float((y - q)[0] ** 2) / 8, rel=1e-4)


def test_flat_ddpg_on_prioritized_replay_learns_and_resumes_identically(tmp_path):
    cfg = FlatDDPGConfig(ddpg=DDPGConfig(actor_hidden=(8,), critic_hidden=(8,), learning_starts=8, batch_size=8),
                         schedule=LearnSchedule(train_every_steps=1),
                         prioritized=PrioritizedConfig(enabled=True, beta_updates=50))
    low, high = -np.ones(2, np.float32), np.ones(2, np.float32)
    rng = np.random.default_rng(0)
    steps = [(rng.uniform(-1, 1, 2).astype(np.float32), rng.uniform(-1, 1, 1).astype(np.float32), float(rng.normal()))
             for _ in range(40)]

    def feed(agent, part):
        for o, a, r in part:
            agent.observe(o, a, r, o * 0.5, False, False, {})

    whole = FlatDDPG(low, high, cfg, seed=2)
    feed(whole, steps)
    assert isinstance(whole.buffer, PrioritizedReplayBuffer) and whole.ddpg.n_updates == 33
    leaves = whole.buffer.tree.leaves()[:40]
    assert len(np.unique(leaves)) > 10  # priorities now follow each row's TD error
    first = FlatDDPG(low, high, cfg, seed=2)
    feed(first, steps[:20])
    first.save(tmp_path)
    resumed = FlatDDPG.load(tmp_path)
    feed(resumed, steps[20:])
    np.testing.assert_array_equal(resumed.buffer.tree.leaves(), whole.buffer.tree.leaves())
    for pa, pb in zip(whole.ddpg.actor.parameters(), resumed.ddpg.actor.parameters()):
        assert torch.equal(pa, pb)
