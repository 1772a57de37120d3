"""SAC (hmp.rl.sac) against known answers: the squashed Gaussian's log-density against SciPy's normal
density through the change of variables, the soft target on critics with known outputs, the temperature
moving the way its loss says, a one-step bandit's optimum found, and a checkpoint that resumes bit for bit."""

import io
import math

import numpy as np
import pytest
import torch
from scipy.stats import norm

from hmp.rl import SAC, SACConfig, TensorBatch
from hmp.rl.sac import TANH_EPS, GaussianActor, squashed_log_prob

SMALL = SACConfig(actor_hidden=(32, 32), critic_hidden=(32, 32), batch_size=32, learning_starts=1)


def _batch(rng, n=32, obs_dim=3, terminated=None, k=None, reward=None):
    t = lambda x, dt=torch.float32: torch.as_tensor(np.asarray(x), dtype=dt)  # noqa: E731
    return TensorBatch(obs=t(rng.uniform(-1, 1, (n, obs_dim))), action=t(rng.uniform(-1, 1, (n, 1))),
                       reward=t(rng.normal(size=n) if reward is None else reward),
                       next_obs=t(rng.uniform(-1, 1, (n, obs_dim))),
                       terminated=t(np.zeros(n) if terminated is None else terminated),
                       k=t(np.ones(n) if k is None else k), next_mask=None)


def test_the_squashed_log_density_is_the_gaussians_through_tanh():
    mean, std = 0.3, 0.7
    a = np.array([-0.95, -0.5, 0.0, 0.4, 0.9])
    u = np.arctanh(a)
    # p_A(a) = p_U(atanh a) / |d tanh/du| = N(atanh a; mean, std) / (1 - a**2)
    expected = norm.logpdf(u, mean, std) - np.log(1 - a ** 2 + TANH_EPS)
    got = squashed_log_prob(torch.tensor(u, dtype=torch.float64)[:, None], torch.full((5, 1), mean, dtype=torch.float64),
                            torch.full((5, 1), math.log(std), dtype=torch.float64))
    np.testing.assert_allclose(got.numpy(), expected, rtol=1e-12)
    # the density integrates to one over (-1, 1) (trapezoid on a fine grid; TANH_EPS costs < 1e-4 of it)
    grid = np.linspace(-1 + 1e-9, 1 - 1e-9, 400_001)
    dens = np.exp(squashed_log_prob(torch.tensor(np.arctanh(grid))[:, None], torch.full((len(grid), 1), mean, dtype=torch.float64),
                                    torch.full((len(grid), 1), math.log(std), dtype=torch.float64)).numpy())
    assert np.trapezoid(dens, grid) == pytest.approx(1.0, abs=1e-3)


def test_the_policys_log_std_stays_in_its_bounds_and_zero_noise_is_the_greedy_action():
    actor = GaussianActor(3, 1, (8,), log_std_min=-5.0, log_std_max=2.0)
    with torch.no_grad():
        actor.net[-1].bias.copy_(torch.tensor([0.2, 1e4]))  # raw log sigma far above its bound
        _, hi = actor(torch.zeros(4, 3))
        actor.net[-1].bias.copy_(torch.tensor([0.2, -1e4]))
        _, lo = actor(torch.zeros(4, 3))
        assert torch.allclose(hi, torch.tensor(2.0)) and torch.allclose(lo, torch.tensor(-5.0))
        x = torch.randn(4, 3, generator=torch.Generator().manual_seed(0))
        a, _ = actor.sample(x, torch.zeros(4, 1))
        assert torch.equal(a, actor.greedy(x))


def _constant_critic(net, value: float) -> None:
    with torch.no_grad():
        net.net[-1].weight.zero_()
        net.net[-1].bias.fill_(value)


def test_the_soft_target_on_critics_of_known_outputs():
    sac = SAC(3, 1, SACConfig(**{**SMALL.__dict__, "alpha": 0.5, "autotune": False, "gamma": 0.9}), seed=0)
    _constant_critic(sac.critic_target, 2.0)
    _constant_critic(sac.critic2_target, -1.0)  # the smaller of the twins, -1, enters the target
    rng = np.random.default_rng(1)
    b = _batch(rng, n=6, terminated=[0, 0, 0, 1, 1, 0], k=[1, 2, 3, 1, 2, 1])
    eps = torch.zeros(6, 1)  # a' = tanh(mu(s')): its log-density from SciPy
    y = sac.compute_targets(b, eps)
    with torch.no_grad():
        mean, log_std = sac.actor(b.next_obs)
    logp = norm.logpdf(mean.numpy()[:, 0], mean.numpy()[:, 0], np.exp(log_std.numpy()[:, 0])) \
        - np.log(1 - np.tanh(mean.numpy()[:, 0]) ** 2 + TANH_EPS)
    k, done = b.k.numpy(), b.terminated.numpy()
    expected = b.reward.numpy() + 0.9 ** k * (1 - done) * (-1.0 - 0.5 * logp)
    np.testing.assert_allclose(y.numpy(), expected, rtol=1e-5, atol=1e-5)
    assert np.array_equal(y.numpy()[3:5], b.reward.numpy()[3:5])  # terminal rows: the reward alone


@pytest.mark.parametrize("target_entropy,grows", [(5.0, True), (-20.0, False)])
def test_the_temperature_follows_the_entropy_target(target_entropy, grows):
    """An entropy target above anything a policy on (-1, 1) reaches (log 2) drives alpha up; one far below
    any policy's drives it down; a fixed temperature does not move."""
    sac = SAC(3, 1, SACConfig(**{**SMALL.__dict__, "target_entropy": target_entropy}), seed=2)
    rng = np.random.default_rng(2)
    alphas = [sac.update(_batch(rng))["alpha"] for _ in range(30)]
    assert (alphas[-1] > 0.2 * 1.02) if grows else (alphas[-1] < 0.2 / 1.02)
    assert np.all(np.diff(alphas) > 0) if grows else np.all(np.diff(alphas) < 0)
    fixed = SAC(3, 1, SACConfig(**{**SMALL.__dict__, "autotune": False}), seed=2)
    assert [fixed.update(_batch(rng))["alpha"] for _ in range(3)] == [pytest.approx(0.2)] * 3


def test_a_one_step_bandit_is_solved():
    """Reward ``-(a - 0.5)**2`` whatever the state, every episode one step: the greedy action goes to 0.5
    (a small fixed temperature moves the squashed mode by well under the tolerance)."""
    torch.set_num_threads(1)
    sac = SAC(3, 1, SACConfig(**{**SMALL.__dict__, "alpha": 0.01, "autotune": False, "actor_lr": 1e-3}), seed=3)
    buf = sac.make_buffer(seed=4)
    rng = np.random.default_rng(3)
    for _ in range(1500):
        o = rng.uniform(-1, 1, 3).astype(np.float32)
        a = sac.act(o, explore=True)
        buf.add(o, a, float(-(a[0] - 0.5) ** 2), o, True)
        sac.train_from(buf)
    greedy = sac.act_batch(rng.uniform(-1, 1, (50, 3)))
    assert np.abs(greedy - 0.5).max() < 0.1, greedy.ravel()[:5]


def test_a_checkpoint_resumes_bit_for_bit_and_a_clone_with_a_seed_draws_anew():
    rng = np.random.default_rng(5)
    batches = [_batch(rng) for _ in range(12)]
    a = SAC(3, 1, SMALL, seed=6)
    for b in batches[:5]:
        a.update(b)
    buf = io.BytesIO()
    torch.save(a.state_dict(), buf)  # as a checkpoint file holds it (and no tensor shared with `a`'s optimisers)
    buf.seek(0)
    state = torch.load(buf, weights_only=True)
    b_ = SAC(3, 1, SMALL, seed=99)  # another seed: everything it needs comes from the state
    b_.load_state_dict(state)
    for b in batches[5:]:
        assert a.update(b) == b_.update(b)
    for name in SAC._MODULES[:5]:
        for x, y in zip(getattr(a, name).state_dict().values(), getattr(b_, name).state_dict().values()):
            assert torch.equal(x, y), name
    assert torch.equal(a.log_alpha, b_.log_alpha) and a.n_updates == b_.n_updates == 12
    o = np.zeros(3, np.float32)
    assert np.array_equal(a.act(o, explore=True), b_.act(o, explore=True))
    same, other = a.clone(), a.clone(seed=7)
    draws = [c.act(o, explore=True) for c in (a, same, other)]
    assert np.array_equal(draws[0], draws[1]) and not np.array_equal(draws[0], draws[2])
    with pytest.raises(ValueError, match="saved dims"):
        SAC(4, 1, SMALL).load_state_dict(state)
