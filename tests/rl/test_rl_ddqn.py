"""DDQN: double-Q SMDP target with masks by hand, acting with masks, growing, checkpoints."""

import numpy as np
import pytest
import torch
from torch import nn

from hmp.rl import DDQN, Batch, DDQNConfig, ReplayBuffer

SMALL = DDQNConfig(hidden=(32, 32), lr=1e-3, gamma=0.9, tau=0.01)

Q_ONLINE = [[1.0, 5.0, 3.0], [2.0, 0.0, 4.0], [9.0, 8.0, 7.0]]
Q_TARGET = [[10.0, 20.0, 30.0], [40.0, 50.0, 60.0], [70.0, 80.0, 90.0]]


class Table(nn.Module):
    """Q(s, .) = table[int(s_0)]."""

    def __init__(self, table):
        super().__init__()
        self.table = torch.tensor(table)

    @property
    def n_actions(self):
        return self.table.shape[1]

    def forward(self, obs):
        return self.table[obs[:, 0].long()]


def _table_agent(gamma=0.9):
    agent = DDQN(1, 3, DDQNConfig(hidden=(8,), gamma=gamma))
    agent.q_net, agent.q_target = Table(Q_ONLINE), Table(Q_TARGET)
    return agent


def _batch(next_state, reward, terminated, k, next_mask):
    n = len(reward)
    return Batch(
        obs=np.zeros((n, 1), np.float32),
        action=np.zeros(n, np.int64),
        reward=np.asarray(reward, np.float32),
        next_obs=np.asarray(next_state, np.float32).reshape(n, 1),
        terminated=np.asarray(terminated, bool),
        k=np.asarray(k, np.int32),
        next_mask=None if next_mask is None else np.asarray(next_mask, bool),
    )


def test_double_q_target_with_masks_and_gamma_k_by_hand():
    b = _batch(
        next_state=[0, 0, 1, 2, 1],
        reward=[1.0, 0.0, -1.0, 0.5, 0.0],
        terminated=[False, False, True, False, False],
        k=[1, 3, 2, 2, 1],
        next_mask=[[1, 1, 1], [1, 0, 1], [1, 1, 0], [0, 0, 0], [0, 1, 0]],
    )
    expected = [
        1.0 + 0.9 * 20.0,  # online argmax o'=1 (5), evaluated by the target: 20 (max target would be 30)
        0.0 + 0.9**3 * 30.0,  # o'=1 masked out: argmax over {0, 2} of (1, 3) -> 2
        -1.0,  # terminated: no bootstrap
        0.5 + 0.9**2 * 70.0,  # empty mask -> all options: online argmax 0 (9) -> 70
        0.0 + 0.9 * 50.0,  # only o'=1 available, although online Q(s', 1) = 0 is its lowest
    ]
    torch.testing.assert_close(_table_agent().compute_targets(b), torch.tensor(expected))


def test_target_without_mask_means_all_available():
    b = _batch([0, 1, 2], [0.0, 0.0, 0.0], [False] * 3, [1, 1, 1], None)
    torch.testing.assert_close(_table_agent(gamma=0.5).compute_targets(b), torch.tensor([10.0, 30.0, 35.0]))
    bad = _batch([0], [0.0], [False], [1], [[True, False]])
    with pytest.raises(ValueError, match="grow_mask"):
        _table_agent().compute_targets(bad)


def test_act_respects_mask_and_epsilon():
    agent = _table_agent()
    s1 = np.array([1.0], np.float32)  # Q_online = [2, 0, 4]
    assert agent.act(s1) == 2
    assert agent.act(s1, mask=np.array([True, True, False])) == 0
    assert agent.act(s1, mask=np.array([False, True, False])) == 1
    np.testing.assert_array_equal(agent.q_values(s1), [2.0, 0.0, 4.0])
    rng = np.random.default_rng(0)
    picks = [agent.act(s1, mask=np.array([True, False, True]), epsilon=1.0, rng=rng) for _ in range(400)]
    assert set(picks) == {0, 2} and 150 < picks.count(0) < 250
    with pytest.raises(ValueError):
        agent.act(s1, mask=np.zeros(3, bool))
    with pytest.raises(ValueError):
        agent.act(s1, mask=np.ones(2, bool))


def _buffer(n_actions, n=256, obs_dim=4, seed=0):
    rng = np.random.default_rng(seed)
    buf = ReplayBuffer(n, obs_dim, discrete=True, mask_dim=n_actions, seed=seed)
    buf.add_batch(rng.normal(size=(n, obs_dim)), rng.integers(0, n_actions, n), rng.normal(size=n),
                  rng.normal(size=(n, obs_dim)), rng.random(n) < 0.1, rng.integers(1, 5, n),
                  rng.random((n, n_actions)) < 0.7)
    return buf


def test_grow_keeps_old_q_values_exactly_and_trains_new_action():
    agent = DDQN(4, 3, SMALL, seed=0)
    buf = _buffer(3)
    for _ in range(20):  # so that Adam has moments to carry over
        agent.update(buf.sample(64))
    x = torch.from_numpy(np.random.default_rng(1).normal(size=(32, 4)).astype(np.float32))
    with torch.no_grad():
        online, target = agent.q_net(x), agent.q_target(x)
    assert agent.add_action() == 3
    assert agent.n_actions == 4 and agent.q_target.n_actions == 4
    with torch.no_grad():
        online2, target2 = agent.q_net(x), agent.q_target(x)
    assert torch.equal(online2[:, :3], online) and torch.equal(target2[:, :3], target)
    # The new node's weights start equal in both nets (their bodies differ, so their values do not).
    assert torch.equal(agent.q_net.head.weight[3], agent.q_target.head.weight[3])
    assert torch.equal(agent.q_net.head.bias[3], agent.q_target.head.bias[3])
    head = agent.q_net.head.weight
    assert any(p is head for p in agent.optimizer.param_groups[0]["params"])
    assert agent.optimizer.state[head]["exp_avg"].shape == (4, 32)
    assert torch.all(agent.optimizer.state[head]["exp_avg"][3] == 0)

    # Train the new option: s -> reward 5, terminal, always option 3.
    buf.grow_mask(4)
    new_row = agent.q_net.head.weight[3].detach().clone()
    rows = buf.sample(64)
    batch = rows._replace(action=np.full(64, 3), reward=np.full(64, 5.0, np.float32),
                          terminated=np.ones(64, bool))
    for _ in range(300):
        agent.update(batch)
    assert not torch.equal(agent.q_net.head.weight[3], new_row)
    q_new = agent.q_values_batch(batch.obs)[:, 3]
    assert abs(q_new.mean() - 5.0) < 0.25 and q_new.min() > 3.0  # from ~0.1 at birth
    agent.update(buf.sample(64))  # the grown buffer's masks fit the grown DDQN


def test_grow_with_copy_from_and_seeded():
    a, b = DDQN(4, 2, SMALL, seed=3), DDQN(4, 2, SMALL, seed=3)
    a.grow(2)
    b.grow(2)
    assert torch.equal(a.q_net.head.weight, b.q_net.head.weight)  # growth is seeded too
    c = DDQN(4, 2, SMALL, seed=3)
    c.grow(1, copy_from=0)
    x = torch.randn(5, 4)
    with torch.no_grad():
        q = c.q_net(x)
    assert torch.equal(q[:, 2], q[:, 0])


def test_state_dict_restores_n_actions_and_resumes(tmp_path):
    buf = _buffer(5)
    a = DDQN(4, 3, SMALL, obs_low=-np.ones(4), obs_high=np.ones(4), seed=0)
    a.update(_buffer(3).sample(64))
    a.grow(2)
    for _ in range(5):
        a.update(buf.sample(64))
    torch.save(a.state_dict(), tmp_path / "ddqn.pt")
    b = DDQN(4, 3, SMALL, seed=42)
    b.load_state_dict(torch.load(tmp_path / "ddqn.pt", weights_only=True))
    assert b.n_actions == 5 and b.n_updates == 6 and b.scaler is not None
    obs = np.random.default_rng(0).normal(size=(6, 4)).astype(np.float32)
    np.testing.assert_array_equal(a.q_values_batch(obs), b.q_values_batch(obs))
    batch = buf.sample(64)
    assert a.update(batch) == b.update(batch)
    np.testing.assert_array_equal(a.q_values_batch(obs), b.q_values_batch(obs))
    assert a.act(obs[0], epsilon=0.5) == b.act(obs[0], epsilon=0.5)
