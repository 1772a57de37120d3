"""DDPG: eq. 2 target by hand, update, checkpoints, clone."""

from dataclasses import replace

import numpy as np
import pytest
import torch
from torch import nn

from hmp.rl import DDPG, Batch, DDPGConfig, ReplayBuffer
from hmp.rl.ddpg import CloningTargets

SMALL = DDPGConfig(actor_hidden=(16, 16), critic_hidden=(16, 16))


class FixedPolicy(nn.Module):
    """pi'(s) = 0.5 * s_0."""

    def forward(self, obs):
        return 0.5 * obs[:, :1]

    forward_running_stats = forward  # what DDPG calls on its target actor (no BatchNorm here)


class FixedCritic(nn.Module):
    """Q'(s, a) = s_1 + 2 a."""

    def forward(self, obs, act):
        return obs[:, 1] + 2.0 * act[:, 0]


def _batch(next_obs, reward, terminated, k, obs_dim=2):
    n = len(reward)
    return Batch(
        obs=np.zeros((n, obs_dim), np.float32),
        action=np.zeros((n, 1), np.float32),
        reward=np.asarray(reward, np.float32),
        next_obs=np.asarray(next_obs, np.float32),
        terminated=np.asarray(terminated, bool),
        k=np.asarray(k, np.int32),
        next_mask=None,
    )


def test_target_gamma_k_and_terminated_by_hand():
    agent = DDPG(2, 1, replace(SMALL, gamma=0.9))
    agent.actor_target, agent.critic_target = FixedPolicy(), FixedCritic()
    b = _batch(next_obs=[[2.0, 1.0], [2.0, 1.0], [-4.0, 3.0], [1.0, 1.0]],
               reward=[1.0, 1.0, -2.0, 0.5], terminated=[False, False, False, True], k=[1, 3, 2, 5])
    # Q'(s', pi'(s')) = s'_1 + 2 * 0.5 * s'_0 = s'_0 + s'_1 -> [3, 3, -1, 2]
    expected = [1 + 0.9 * 3, 1 + 0.9**3 * 3, -2 + 0.9**2 * -1, 0.5]
    torch.testing.assert_close(agent.compute_targets(b), torch.tensor(expected))


def test_target_uses_scaled_next_obs():
    agent = DDPG(2, 1, SMALL, obs_low=np.array([0.0, -1.0]), obs_high=np.array([10.0, 1.0]))
    agent.actor_target, agent.critic_target = FixedPolicy(), FixedCritic()
    b = _batch(next_obs=[[7.5, 0.5]], reward=[0.0], terminated=[False], k=[1])
    # scaled s' = [7.5 / 5 - 1, 0.5] = [0.5, 0.5] -> Q' = 0.5 + 0.5 = 1.0
    torch.testing.assert_close(agent.compute_targets(b), torch.tensor([0.99]))


def _filled_buffer(seed=0, n=256, obs_dim=3):
    rng = np.random.default_rng(seed)
    buf = ReplayBuffer(n, obs_dim, 1, seed=seed)
    buf.add_batch(rng.normal(size=(n, obs_dim)), rng.uniform(-1, 1, (n, 1)), rng.normal(size=n),
                  rng.normal(size=(n, obs_dim)), rng.random(n) < 0.1, rng.integers(1, 4, n))
    return buf


def test_critic_fits_fixed_targets_and_targets_follow_by_tau():
    # tau = 0: targets never move (exactly), so the critic regresses onto fixed y (eq. 3).
    agent = DDPG(3, 1, DDPGConfig(actor_hidden=(32, 32), critic_hidden=(64, 64), tau=0.0), seed=1)
    batch = _filled_buffer().sample(64)
    tgt_before = [p.clone() for p in agent.critic_target.parameters()]
    losses = [agent.update(batch)["critic_loss"] for _ in range(300)]
    assert losses[-1] < 0.2 * losses[0]
    assert all(torch.equal(a, b) for a, b in zip(tgt_before, agent.critic_target.parameters()))
    assert agent.n_updates == 300
    assert all(not p.requires_grad for p in agent.critic_target.parameters())
    assert all(p.requires_grad for p in agent.critic.parameters())

    agent.config = DDPGConfig(actor_hidden=(32, 32), critic_hidden=(64, 64), tau=0.01)
    m = agent.update(batch)
    assert set(m) == {"critic_loss", "actor_loss", "q_mean"} and all(np.isfinite(list(m.values())))
    assert all(not torch.equal(a, b) for a, b in zip(tgt_before, agent.critic_target.parameters()))


class _PeakedCritic(nn.Module):
    """Q(s, a) = -(a - 0.5)^2: the best action is 0.5 in every state."""

    def __init__(self):
        super().__init__()
        self.unused = nn.Parameter(torch.zeros(1))

    def forward(self, obs, act):
        return -((act[:, 0] - 0.5) ** 2) + 0.0 * self.unused


def test_actor_ascends_q():
    agent = DDPG(3, 1, DDPGConfig(actor_hidden=(32, 32), critic_hidden=(8, 8), actor_lr=1e-3), seed=2)
    agent.critic, agent.critic_target = _PeakedCritic(), _PeakedCritic()
    agent.critic_optimizer = torch.optim.Adam(agent.critic.parameters(), lr=0.0)
    batch = _filled_buffer().sample(64)
    actor_losses = [agent.update(batch)["actor_loss"] for _ in range(300)]
    assert actor_losses[-1] < 0.05 * actor_losses[0]
    # In eval mode (running BatchNorm statistics), as act() uses it:
    np.testing.assert_allclose(agent.act_batch(batch.obs), 0.5, atol=0.05)


def test_state_dict_round_trip_resumes_identically(tmp_path):
    buf = _filled_buffer()
    a = DDPG(3, 1, SMALL, obs_low=-np.ones(3) * 5, obs_high=np.ones(3) * 5, seed=0)
    for _ in range(5):
        a.update(buf.sample(64))
    torch.save(a.state_dict(), tmp_path / "ddpg.pt")
    b = DDPG(3, 1, SMALL, seed=99)
    b.load_state_dict(torch.load(tmp_path / "ddpg.pt", weights_only=True))
    obs = np.random.default_rng(0).normal(size=(8, 3)).astype(np.float32)
    np.testing.assert_array_equal(a.act_batch(obs), b.act_batch(obs))
    assert b.n_updates == 5 and a.act(obs[0], epsilon=0.5)[0] == b.act(obs[0], epsilon=0.5)[0]
    batch = buf.sample(64)
    assert a.update(batch) == b.update(batch)  # optimiser moments restored too
    for x, y in zip(a.actor.state_dict().values(), b.actor.state_dict().values()):
        assert torch.equal(x, y)
    with pytest.raises(ValueError):
        DDPG(4, 1, SMALL).load_state_dict(a.state_dict())


def test_clone_is_independent():
    buf = _filled_buffer()
    a = DDPG(3, 1, SMALL, seed=0)
    a.update(buf.sample(64))
    c = a.clone(seed=5)
    obs = np.zeros((2, 3), np.float32)
    np.testing.assert_array_equal(a.act_batch(obs), c.act_batch(obs))
    for _ in range(3):
        c.update(buf.sample(64))
    assert not np.array_equal(a.act_batch(obs), c.act_batch(obs))
    assert a.n_updates == 1 and c.n_updates == 4
    assert c.actor_optimizer.param_groups[0]["params"][0] is next(c.actor.parameters())


def test_seed_makes_networks_identical_and_leaves_global_rng():
    state = torch.random.get_rng_state()
    a, b = DDPG(3, 1, SMALL, seed=7), DDPG(3, 1, SMALL, seed=7)
    assert torch.equal(torch.random.get_rng_state(), state)
    for x, y in zip(a.actor.parameters(), b.actor.parameters()):
        assert torch.equal(x, y)
    c = DDPG(3, 1, SMALL, seed=8)
    assert not torch.equal(next(a.actor.parameters()), next(c.actor.parameters()))


def test_update_actor_against_ascends_the_other_learners_critic_and_changes_nothing_else():
    """The MP experiment mp_critic="fallback": a policy step on another learner's critic. The actor goes
    to that critic's best action; its own critic, the other learner's networks and their grads stay."""
    mp = DDPG(3, 1, DDPGConfig(actor_hidden=(32, 32), critic_hidden=(8, 8), actor_lr=1e-3), seed=2)
    other = DDPG(3, 1, DDPGConfig(actor_hidden=(8, 8), critic_hidden=(8, 8)), seed=5)
    other.critic = _PeakedCritic()
    other._critic_params = list(other.critic.parameters())
    own_critic = [p.clone() for p in mp.critic.parameters()]
    other_state = {k: v.clone() for k, v in other.actor.state_dict().items()}
    actor_target = [p.clone() for p in mp.actor_target.parameters()]
    batch = _filled_buffer().sample(64)
    losses = [mp.update_actor_against(batch, other)["actor_loss"] for _ in range(300)]
    assert losses[-1] < 0.05 * losses[0] and mp.n_updates == 300
    np.testing.assert_allclose(mp.act_batch(batch.obs), 0.5, atol=0.05)
    assert all(torch.equal(a, b) for a, b in zip(own_critic, mp.critic.parameters()))
    assert all(torch.equal(v, other.actor.state_dict()[k]) for k, v in other_state.items())
    assert all(p.requires_grad and p.grad is None for p in other.critic.parameters())
    assert not all(torch.equal(a, b) for a, b in zip(actor_target, mp.actor_target.parameters()))


class _SignCritic(nn.Module):
    """Q(s, a) = sign(s_0) * a: a larger action is better where s_0 > 0, worse where s_0 < 0."""

    def forward(self, obs, act):
        return torch.sign(obs[:, 0]) * act[:, 0]


def _constant_teacher(action: float, obs_dim: int = 3) -> DDPG:
    teacher = DDPG(obs_dim, 1, SMALL, seed=9)
    with torch.no_grad():
        teacher.actor.net[-1].weight.zero_()
        teacher.actor.net[-1].bias.fill_(float(np.arctanh(action)))
    return teacher


def _states(n: int = 64, obs_dim: int = 3, seed: int = 0) -> Batch:
    obs = np.random.default_rng(seed).uniform(-1, 1, (n, obs_dim)).astype(np.float32)
    return Batch(obs=obs, action=np.zeros((n, 1), np.float32), reward=np.zeros(n, np.float32), next_obs=obs,
                 terminated=np.zeros(n, bool), k=np.ones(n, np.int32), next_mask=None)


def test_cloning_targets_are_the_states_where_the_critic_prefers_the_teacher():
    """Q = sign(s_0) * a and a teacher that always says 0.9, above the fresh actor's ~0: the teacher is the
    better by more than a margin of 0 exactly where s_0 > 0; by a margin above |Q|'s range, nowhere."""
    learner = DDPG(3, 1, SMALL, seed=1)
    learner.critic = _SignCritic()
    batch = _states()
    targets = learner.cloning_targets(batch, _constant_teacher(0.9), margin=0.0)
    np.testing.assert_array_equal(targets.better.numpy(), batch.obs[:, 0] > 0)
    np.testing.assert_allclose(targets.action.numpy(), 0.9, atol=1e-6)
    assert learner.cloning_targets(batch, _constant_teacher(0.9), margin=5.0) is None
    learner.critic = lambda obs, act: torch.zeros(len(act))  # every action valued the same: no gain
    assert learner.cloning_targets(batch, _constant_teacher(0.9), margin=0.0) is None


def test_update_with_cloning_pulls_the_actor_to_the_teacher_on_the_better_states_only():
    """update_with_cloning's term (issue 30): with a large weight the actor goes to the teacher's 0.9 on the
    states marked better, and stays away from it on the others; without cloning it does not go there."""
    runs = {}
    for weight in (None, 50.0):
        learner = DDPG(3, 1, replace(SMALL, actor_lr=1e-3), seed=1)
        batch = _filled_buffer().sample(64)
        obs = learner._scale(torch.from_numpy(batch.obs))
        better = torch.from_numpy(batch.obs[:, 0] > 0)
        targets = CloningTargets(obs, torch.full((64, 1), 0.9), better)
        for _ in range(300):
            m = learner.update_with_cloning(batch, None if weight is None else targets, weight or 0.0)
        runs[weight] = (learner.act_batch(batch.obs), better.numpy(), m)
    actions, better, m = runs[50.0]
    np.testing.assert_allclose(actions[better], 0.9, atol=0.05)
    assert np.abs(actions[~better] - 0.9).max() > 0.1 and np.abs(runs[None][0][better] - 0.9).max() > 0.1
    assert m["cloned_share"] == pytest.approx(better.mean()) and m["cloning_loss"] < 0.01
    assert "cloned_share" not in runs[None][2]


def _both_actions(obs_dim: int = 3, n_states: int = 32, action: float = 0.8) -> Batch:
    """Each of ``n_states`` states twice, once with ``action`` and once with ``-action``."""
    states = _states(n_states, obs_dim)
    obs = np.concatenate([states.obs, states.obs])
    actions = np.concatenate([np.full((n_states, 1), action), np.full((n_states, 1), -action)]).astype(np.float32)
    n = len(obs)
    return Batch(obs=obs, action=actions, reward=np.zeros(n, np.float32), next_obs=obs,
                 terminated=np.zeros(n, bool), k=np.ones(n, np.int32), next_mask=None)


def _sign_critic_owner() -> DDPG:
    """A critic owner with Q(s, a) = sign(s_0) * a and a greedy action 0: A(s, a) = sign(s_0) * a."""
    owner = _constant_teacher(0.0)
    owner.critic = _SignCritic()
    return owner


def test_awr_weights_are_exponentiated_normalised_advantages_capped_at_max_weight():
    """A = sign(s_0) * (+-0.8), whose SD over the batch is 0.8: A / sd = +-1, so with beta 0.25 the weights
    are exp(4) (capped at 20) and exp(-4); a batch whose advantages are all equal weighs 1 everywhere."""
    batch, owner = _both_actions(), _sign_critic_owner()
    obs, act = torch.from_numpy(batch.obs), torch.from_numpy(batch.action)
    good = (np.sign(batch.obs[:, 0]) * batch.action[:, 0]) > 0
    w = owner.advantage_weights(obs, act, beta=0.25, max_weight=20.0).numpy()
    np.testing.assert_allclose(w[good], 20.0, rtol=1e-6)
    np.testing.assert_allclose(w[~good], np.exp(-4.0), rtol=1e-5)
    w = owner.advantage_weights(obs, act, beta=0.25, max_weight=100.0).numpy()
    np.testing.assert_allclose(w[good], np.exp(4.0), rtol=1e-5)
    owner.critic = lambda obs, act: torch.zeros(len(act), 1)  # every action valued the same: sd 0, floored
    np.testing.assert_array_equal(owner.advantage_weights(obs, act, 1.0, 20.0).numpy(), 1.0)


def test_fit_advantage_weighted_goes_to_the_weighted_mean_of_the_actions():
    """Every state has the action 0.8 and -0.8, and A = sign(s_0) * a: with beta 1 the weights are e and 1/e,
    so the regression's answer is sign(s_0) * 0.8 * (e - 1/e) / (e + 1/e) = sign(s_0) * 0.8 * tanh(1) (plain
    cloning would give 0, the better action alone 0.8). The critic owner's networks and this learner's
    critic do not change; the actor's target follows the actor."""
    learner, owner = DDPG(3, 1, replace(SMALL, actor_hidden=(32, 32), actor_lr=1e-3), seed=1), _sign_critic_owner()
    own_critic = [p.clone() for p in learner.critic.parameters()]
    owner_actor = {k: v.clone() for k, v in owner.actor.state_dict().items()}
    target_before = [p.clone() for p in learner.actor_target.parameters()]
    batch = _both_actions()
    steps = [learner.fit_advantage_weighted(batch, owner, beta=1.0, max_weight=20.0) for _ in range(1500)]
    away_from_0 = np.abs(batch.obs[:, 0]) > 0.2
    expected = np.sign(batch.obs[:, 0]) * 0.8 * np.tanh(1.0)
    np.testing.assert_allclose(learner.act_batch(batch.obs)[away_from_0, 0], expected[away_from_0], atol=0.05)
    assert steps[-1]["awr_mean_weight"] == pytest.approx(np.cosh(1.0), rel=1e-5)  # (e + 1/e) / 2
    assert steps[-1]["awr_loss"] < steps[0]["awr_loss"] and learner.n_updates == 1500
    assert all(torch.equal(a, b) for a, b in zip(own_critic, learner.critic.parameters()))
    assert all(torch.equal(v, owner.actor.state_dict()[k]) for k, v in owner_actor.items())
    assert not all(torch.equal(a, b) for a, b in zip(target_before, learner.actor_target.parameters()))
