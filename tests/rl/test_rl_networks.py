"""Networks, scaling, soft update and schedules against hand-computed values."""

import numpy as np
import pytest
import torch
from torch import nn

from hmp.rl import (
    DDPG,
    Actor,
    BoxScaler,
    Critic,
    EpsilonConfig,
    ExponentialSchedule,
    LinearSchedule,
    QNetwork,
    soft_update,
)


def test_actor_architecture_and_range():
    actor = Actor(8, 1, (400, 300))
    kinds = [type(m) for m in actor.net]
    assert kinds == [nn.Linear, nn.ReLU, nn.BatchNorm1d, nn.Linear, nn.ReLU, nn.BatchNorm1d, nn.Linear]
    assert [actor.net[0].out_features, actor.net[3].out_features, actor.net[6].out_features] == [400, 300, 1]
    out = actor(torch.randn(16, 8) * 100)
    assert out.shape == (16, 1) and out.abs().max() <= 1.0


def test_critic_shape_and_relu():
    critic = Critic(8, 1, (400, 300))
    assert [type(m) for m in critic.net] == [nn.Linear, nn.ReLU, nn.Linear, nn.ReLU, nn.Linear]
    assert critic.net[0].in_features == 9
    assert critic(torch.randn(5, 8), torch.randn(5, 1)).shape == (5,)


def test_layer_norm_critic_normalises_each_hidden_layer_and_learns_on_the_reference_path():
    from hmp.rl import DDPGConfig, ReplayBuffer

    critic = Critic(8, 1, (16, 12), layer_norm=True)
    assert [type(m) for m in critic.net] == [nn.Linear, nn.LayerNorm, nn.ReLU, nn.Linear, nn.LayerNorm, nn.ReLU,
                                             nn.Linear]
    h = critic.net[1](critic.net[0](torch.randn(4, 9) * 50))  # before the ReLU: mean 0, variance 1 per row
    assert torch.allclose(h.mean(1), torch.zeros(4), atol=1e-5)
    assert torch.allclose(h.var(1, unbiased=False), torch.ones(4), atol=1e-3)
    plain, normed = DDPG(8, 1, DDPGConfig(critic_hidden=(16, 12))), DDPG(8, 1, DDPGConfig(critic_hidden=(16, 12),
                                                                                           critic_layer_norm=True))
    assert plain.lean and not normed.lean  # the lean path covers Linear/ReLU/BatchNorm only
    buf = ReplayBuffer(64, 8, 1, seed=0)
    rng = np.random.default_rng(0)
    for _ in range(64):
        buf.add(rng.normal(size=8), rng.uniform(-1, 1, 1), rng.normal(), rng.normal(size=8), False)
    before = normed.critic.net[1].weight.detach().clone()
    normed.update(buf.sample(32))
    assert not torch.equal(before, normed.critic.net[1].weight)  # the LayerNorm's gain is learned


def test_actor_batch_one_in_act_uses_running_stats():
    agent = DDPG(3, 1, seed=0)
    bn = agent.actor.net[2]
    before = bn.running_mean.clone()
    a = agent.act(np.array([0.1, -0.2, 0.3], dtype=np.float32))
    assert a.shape == (1,) and a.dtype == np.float32 and -1 <= a[0] <= 1
    assert torch.equal(bn.running_mean, before)  # eval mode: acting does not touch the statistics
    assert agent.actor.training  # mode restored
    assert agent.act_batch(np.zeros((4, 3))).shape == (4, 1)
    # A batch of one in train mode is what BatchNorm refuses; act() must not do that.
    with pytest.raises(ValueError):
        agent.actor.train()(torch.zeros(1, 3))


def test_forward_running_stats_is_bit_identical_to_eval_mode():
    torch.manual_seed(0)
    actor = Actor(8, 1, (400, 300))
    for _ in range(5):  # move the running statistics away from (0, 1)
        actor.train()(torch.randn(64, 8) * 3 + 1)
    stats = [t.clone() for t in (actor.net[2].running_mean, actor.net[5].running_var)]
    x = torch.randn(17, 8) * 3
    with torch.no_grad():
        fast = actor.forward_running_stats(x)  # actor is in train mode here
        assert actor.training
        reference = actor.eval()(x)
    assert torch.equal(fast, reference)
    assert torch.equal(actor.net[2].running_mean, stats[0]) and torch.equal(actor.net[5].running_var, stats[1])
    with torch.no_grad():  # a batch of one (acting), against eval mode on the same batch of one
        assert torch.equal(actor.forward_running_stats(x[:1]), actor.eval()(x[:1]))


def test_act_epsilon_one_is_uniform_random_and_zero_is_greedy():
    agent = DDPG(2, 1, seed=0)
    obs = np.zeros(2, dtype=np.float32)
    rng = np.random.default_rng(0)
    draws = np.array([agent.act(obs, epsilon=1.0, rng=rng)[0] for _ in range(2000)])
    assert draws.min() >= -1 and draws.max() <= 1
    assert abs(draws.mean()) < 0.05 and abs(draws.var() - 1 / 3) < 0.03  # U(-1, 1)
    greedy = agent.act_batch(obs[None])[0]
    np.testing.assert_array_equal(agent.act(obs, epsilon=0.0), greedy)


def test_qnetwork_grow_copies_old_rows_exactly():
    torch.manual_seed(0)
    q = QNetwork(4, 3, (16, 8))
    x = torch.randn(10, 4)
    before = q(x).detach()
    w, b = q.head.weight.detach().clone(), q.head.bias.detach().clone()
    q.grow(2)
    assert q.n_actions == 5
    assert torch.equal(q.head.weight[:3], w) and torch.equal(q.head.bias[:3], b)
    assert torch.equal(q(x)[:, :3].detach(), before)
    q.grow(1, copy_from=1)
    assert torch.equal(q.head.weight[5], q.head.weight[1]) and torch.equal(q.head.bias[5], q.head.bias[1])


def test_box_scaler_maps_bounds_and_zero_width():
    sc = BoxScaler(np.array([0.0, -10.0, 5.0]), np.array([100.0, 10.0, 5.0]))
    y = sc(np.array([[0.0, -10.0, 5.0], [100.0, 10.0, 7.0], [25.0, 0.0, -3.0]]))
    assert y.dtype == np.float32
    np.testing.assert_array_equal(y, [[-1, -1, 0], [1, 1, 0], [-0.5, 0, 0]])
    t = sc(torch.tensor([[50.0, 5.0, 1e6]]))
    assert isinstance(t, torch.Tensor)
    torch.testing.assert_close(t, torch.tensor([[0.0, 0.5, 0.0]]))
    np.testing.assert_allclose(sc.inverse(y[:2])[:, :2], [[0, -10], [100, 10]])
    assert np.all(BoxScaler(np.zeros(1), np.ones(1), clip=True)(np.array([3.0])) == 1.0)
    with pytest.raises(ValueError):
        BoxScaler(np.array([-np.inf]), np.array([1.0]))
    with pytest.raises(ValueError):
        BoxScaler(np.array([1.0]), np.array([0.0]))


def test_soft_update_exact_and_blends_bn_stats():
    torch.manual_seed(0)
    src, tgt = Actor(3, 1, (4, 4)), Actor(3, 1, (4, 4))
    src(torch.randn(8, 3))  # give src non-trivial running stats
    old = {k: v.clone() for k, v in tgt.state_dict().items()}
    soft_update(tgt, src, 0.25)
    for name, v in tgt.state_dict().items():
        s = src.state_dict()[name]
        if v.is_floating_point():
            assert torch.equal(v, 0.25 * s + 0.75 * old[name]), name
        else:
            assert torch.equal(v, s), name  # num_batches_tracked copied


def test_schedules():
    lin = LinearSchedule(1.0, 0.05, 100)
    assert [lin(t) for t in (-5, 0, 50, 100, 1000)] == pytest.approx([1.0, 1.0, 0.525, 0.05, 0.05])
    exp = ExponentialSchedule(1.0, 0.1, 0.5)
    assert [exp(t) for t in (0, 1, 2)] == pytest.approx([1.0, 0.55, 0.325])
    assert ExponentialSchedule.from_half_life(1.0, 0.0, 10)(10) == pytest.approx(0.5)
    assert EpsilonConfig(duration=10).make()(5) == pytest.approx(0.525)
    assert EpsilonConfig(kind="constant", start=0.2).make()(10**6) == 0.2
    with pytest.raises(ValueError):
        EpsilonConfig(kind="cosine").make()
