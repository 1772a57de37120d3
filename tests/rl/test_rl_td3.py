"""TD3: the twin-critic target with clipped smoothing noise by hand, delayed actor and target updates,
Gaussian exploration, checkpoints that resume bit for bit."""

import io
from dataclasses import replace

import numpy as np
import pytest
import torch
from torch import nn

from hmp.rl import TD3, Batch, ReplayBuffer, TD3Config

SMALL = TD3Config(actor_hidden=(16, 16), critic_hidden=(16, 16))


class FixedPolicy(nn.Module):
    """pi'(s) = 0.5 * s_0."""

    def forward(self, obs):
        return 0.5 * obs[:, :1]

    forward_running_stats = forward


class FixedCritic(nn.Module):
    """Q'(s, a) = w1 * s_1 + wa * a."""

    def __init__(self, w1: float, wa: float) -> None:
        super().__init__()
        self.w1, self.wa = w1, wa

    def forward(self, obs, act):
        return self.w1 * obs[:, 1] + self.wa * act[:, 0]


def _batch(next_obs, reward, terminated, k, obs_dim=2):
    n = len(reward)
    return Batch(obs=np.zeros((n, obs_dim), np.float32), action=np.zeros((n, 1), np.float32),
                 reward=np.asarray(reward, np.float32), next_obs=np.asarray(next_obs, np.float32),
                 terminated=np.asarray(terminated, bool), k=np.asarray(k, np.int32), next_mask=None)


def _fixed(agent: TD3) -> TD3:
    agent.actor_target = FixedPolicy()
    agent.critic_target, agent.critic2_target = FixedCritic(1.0, 2.0), FixedCritic(2.0, -1.0)
    return agent


def test_twin_target_takes_the_smaller_critic_at_the_clipped_smoothed_action_by_hand():
    agent = _fixed(TD3(2, 1, replace(SMALL, gamma=0.9, target_noise_clip=0.5)))
    b = _batch(next_obs=[[0.4, 1.0], [0.4, 1.0], [1.6, -1.0], [-1.2, 2.0], [0.0, 3.0]],
               reward=[1.0, 1.0, 0.5, -1.0, 2.0], terminated=[False, False, False, False, True], k=[1, 3, 1, 2, 1])
    noise = torch.tensor([[0.1], [0.9], [0.3], [-2.0], [0.0]])
    # pi'(s') = 0.5 s'_0 = [0.2, 0.2, 0.8, -0.6, 0]; noise clipped to [0.1, 0.5, 0.3, -0.5, 0];
    # a~ = clip(sum, -1, 1) = [0.3, 0.7, 1.0 (1.1 clipped), -1.0 (-1.1 clipped), 0]
    torch.testing.assert_close(agent.smoothed_target_action(torch.tensor(b.next_obs), noise),
                               torch.tensor([[0.3], [0.7], [1.0], [-1.0], [0.0]]))
    # Q1' = s'_1 + 2 a~ = [1.6, 2.4, 1.0, 0.0, 3]; Q2' = 2 s'_1 - a~ = [1.7, 1.3, -3.0, 5.0, 6]
    q_min = [1.6, 1.3, -3.0, 0.0, 3.0]
    expected = [1 + 0.9 * q_min[0], 1 + 0.9**3 * q_min[1], 0.5 + 0.9 * q_min[2], -1 + 0.9**2 * q_min[3], 2.0]
    torch.testing.assert_close(agent.compute_targets(b, noise), torch.tensor(expected))


def test_smoothing_noise_is_drawn_with_the_configured_std_and_clip():
    agent = _fixed(TD3(2, 1, replace(SMALL, target_noise=0.2, target_noise_clip=0.3), seed=4))
    next_obs = torch.zeros((20_000, 2))  # pi'(s') = 0: the smoothed action is the clipped noise itself
    a = agent.smoothed_target_action(next_obs).numpy()[:, 0]
    draws = np.random.default_rng([4, 1]).normal(0.0, 0.2, 20_000)  # target_rng, seeded [seed, 1]
    np.testing.assert_allclose(a, np.clip(draws, -0.3, 0.3).astype(np.float32), rtol=0, atol=1e-7)
    assert a.max() == pytest.approx(0.3) and a.min() == pytest.approx(-0.3)
    no_noise = _fixed(TD3(2, 1, replace(SMALL, target_noise=0.0)))
    assert torch.equal(no_noise.smoothed_target_action(next_obs), torch.zeros((20_000, 1)))


def _params(net: nn.Module) -> list[torch.Tensor]:
    return [p.detach().clone() for p in net.parameters()]


def _changed(before: list[torch.Tensor], net: nn.Module) -> bool:
    return any(not torch.equal(a, b) for a, b in zip(before, net.parameters()))


def _filled_buffer(obs_dim=2, n=256, seed=0) -> ReplayBuffer:
    rng = np.random.default_rng(seed)
    buf = ReplayBuffer(n, obs_dim, 1, seed=seed)
    buf.add_batch(rng.normal(size=(n, obs_dim)), rng.uniform(-1, 1, (n, 1)), rng.normal(size=n),
                  rng.normal(size=(n, obs_dim)), rng.random(n) < 0.1, 1)
    return buf


def test_actor_and_every_target_step_only_on_every_policy_delay_th_critic_update():
    agent = TD3(2, 1, replace(SMALL, policy_delay=3), seed=1)
    buf = _filled_buffer()
    nets = {name: getattr(agent, name) for name in
            ("actor", "critic", "critic2", "actor_target", "critic_target", "critic2_target")}
    steps: dict[str, list[int]] = {name: [] for name in nets}
    actor_loss_at = []
    for i in range(1, 8):
        before = {name: _params(net) for name, net in nets.items()}
        m = agent.update(buf.sample(SMALL.batch_size))
        for name, net in nets.items():
            if _changed(before[name], net):
                steps[name].append(i)
        if "actor_loss" in m:
            actor_loss_at.append(i)
    assert agent.n_updates == 7
    assert steps["critic"] == steps["critic2"] == list(range(1, 8))
    assert steps["actor"] == steps["actor_target"] == steps["critic_target"] == steps["critic2_target"] == [3, 6]
    assert actor_loss_at == [3, 6]


def test_targets_move_by_tau_towards_the_online_networks_on_an_actor_step():
    agent = TD3(2, 1, replace(SMALL, policy_delay=1, tau=0.25), seed=2)
    old = _params(agent.critic2_target)
    agent.update(_filled_buffer().sample(SMALL.batch_size))
    for t_old, t_new, src in zip(old, agent.critic2_target.parameters(), agent.critic2.parameters()):
        torch.testing.assert_close(t_new, 0.75 * t_old + 0.25 * src.detach())


def test_exploration_is_the_greedy_action_plus_clipped_gaussian_noise():
    agent = TD3(3, 1, SMALL, seed=5)
    obs = np.array([0.1, -0.2, 0.3], np.float32)
    greedy = agent.act(obs)
    assert np.array_equal(greedy, agent.act_batch(obs[None])[0])
    rng = np.random.default_rng(9)
    noisy = agent.act(obs, noise_std=0.1, rng=np.random.default_rng(9))
    np.testing.assert_allclose(noisy, np.clip(greedy + rng.normal(0.0, 0.1, 1), -1, 1).astype(np.float32))
    assert np.all(np.abs(agent.act(obs, noise_std=100.0)) <= 1.0)


def test_state_dict_round_trip_resumes_bit_for_bit():
    cfg = replace(SMALL, policy_delay=2)
    a = TD3(2, 1, cfg, obs_low=np.array([-2.0, -2.0]), obs_high=np.array([2.0, 2.0]), seed=3)
    buf_a = _filled_buffer(seed=3)
    for _ in range(5):  # odd: the copy resumes between a critic-only and an actor step
        a.update(buf_a.sample(cfg.batch_size))
    blob = io.BytesIO()
    torch.save({"learner": a.state_dict(), "buffer_rng": buf_a.rng.bit_generator.state}, blob)
    blob.seek(0)
    saved = torch.load(blob, weights_only=True)  # no pickled objects in a checkpoint
    b = TD3(2, 1, cfg, seed=99)  # other init and RNGs: everything must come from the checkpoint
    b.load_state_dict(saved["learner"])
    buf_b = _filled_buffer(seed=3)
    buf_b.rng.bit_generator.state = saved["buffer_rng"]
    for _ in range(6):
        ma, mb = a.update(buf_a.sample(cfg.batch_size)), b.update(buf_b.sample(cfg.batch_size))
        assert ma == mb
    for name in ("actor", "critic", "critic2", "actor_target", "critic_target", "critic2_target"):
        for pa, pb in zip(getattr(a, name).state_dict().values(), getattr(b, name).state_dict().values()):
            assert torch.equal(pa, pb), name
    obs = np.array([0.5, -1.0], np.float32)
    assert np.array_equal(a.act(obs, 0.1), b.act(obs, 0.1))  # the exploration RNG too


def test_seed_makes_the_twin_critics_different_and_runs_identical():
    a, b = TD3(2, 1, SMALL, seed=7), TD3(2, 1, SMALL, seed=7)
    assert all(torch.equal(x, y) for x, y in zip(a.critic2.parameters(), b.critic2.parameters()))
    assert not torch.equal(next(a.critic.parameters()), next(a.critic2.parameters()))
    assert not any(isinstance(m, nn.BatchNorm1d) for m in a.actor.modules())  # TD3's plain actor
    with pytest.raises(ValueError, match="policy_delay"):
        TD3Config(policy_delay=0)
