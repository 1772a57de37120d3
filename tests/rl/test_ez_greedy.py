"""ez-greedy (hmp.rl.exploration.EZGreedy, Dabney et al. 2021) against known answers: the holds' lengths
follow the truncated zeta distribution, a hold repeats one uniform action and consults no policy, epsilon 0
draws nothing, and flat DDPG with it off acts exactly as before while with it on a hold ends with the episode."""

from dataclasses import replace

import numpy as np
import pytest

from hmp.baselines import FlatDDPG, FlatDDPGConfig
from hmp.rl import DDPGConfig
from hmp.rl.exploration import EZGreedy, EZGreedyConfig


class _Policy:
    """A learner stand-in whose action says how often it was asked."""

    act_dim = 1

    def __init__(self) -> None:
        self.calls = 0

    def act_batch(self, obs):
        self.calls += 1
        return np.full((1, 1), 0.5 + 1e-3 * self.calls, np.float32)


def test_zeta_durations_are_the_normalised_power_law():
    p = EZGreedyConfig(mu=2.0, max_steps=4).durations()
    np.testing.assert_allclose(p, np.array([1, 1 / 4, 1 / 9, 1 / 16]) / (1 + 1 / 4 + 1 / 9 + 1 / 16))
    with pytest.raises(ValueError, match="max_steps"):
        EZGreedyConfig(max_steps=0)
    with pytest.raises(ValueError, match="mu"):
        EZGreedyConfig(mu=0.0)


def test_always_exploring_gives_holds_of_zeta_lengths_of_one_uniform_action_each():
    cfg = EZGreedyConfig(enabled=True, mu=2.0, max_steps=5)
    ez, policy, rng = EZGreedy(cfg, 1), _Policy(), np.random.default_rng(0)
    actions = np.array([ez.act(policy, None, 1.0, rng)[0] for _ in range(60_000)])
    assert policy.calls == 0  # exploring every time: the policy is never consulted
    assert np.all((actions >= -1) & (actions <= 1))
    starts = np.flatnonzero(np.r_[True, actions[1:] != actions[:-1]])  # uniform draws never repeat exactly
    lengths = np.diff(np.r_[starts, len(actions)])[:-1]  # the last hold may be cut off by the loop's end
    freq = np.bincount(lengths, minlength=6)[1:] / len(lengths)
    np.testing.assert_allclose(freq, cfg.durations(), atol=0.01)
    # the held values are the uniform draws: their mean and spread
    assert abs(actions[starts].mean()) < 0.02 and abs(actions[starts].std() - 1 / np.sqrt(3)) < 0.02


def test_no_exploration_draws_nothing_and_a_reset_ends_a_hold():
    ez, policy, rng = EZGreedy(EZGreedyConfig(enabled=True, max_steps=10, mu=0.01), 1), _Policy(), np.random.default_rng(1)
    state = rng.bit_generator.state
    assert ez.act(policy, None, 0.0, rng)[0] == np.float32(0.501) and rng.bit_generator.state == state
    held = ez.act(policy, None, 1.0, rng)[0]  # mu near 0: holds of up to 10 steps, nearly uniform
    while ez.left:
        assert ez.act(policy, None, 0.0, rng)[0] == held  # held even where epsilon is now 0
    ez.act(policy, None, 1.0, rng)
    ez.reset()
    assert ez.act(policy, None, 0.0, rng)[0] == np.float32(0.502)  # the policy again, right after a reset


SMALL = FlatDDPGConfig(ddpg=DDPGConfig(actor_hidden=(8,), critic_hidden=(8,), learning_starts=10_000))
LOW, HIGH = -np.ones(8, np.float32), np.ones(8, np.float32)


def test_flat_ddpg_off_is_epsilon_greedy_and_on_holds_within_an_episode_only():
    rng = np.random.default_rng(2)
    obs = rng.uniform(-1, 1, (200, 8)).astype(np.float32)
    off, ref = FlatDDPG(LOW, HIGH, SMALL, seed=3), FlatDDPG(LOW, HIGH, SMALL, seed=3)
    assert off.ez is None  # the default: DDPG.act's draws, bit for bit
    for o in obs:
        eps = ref.epsilon(ref.steps)
        assert np.array_equal(off.act(o, explore=True), ref.ddpg.act(o, epsilon=eps))
    on = FlatDDPG(LOW, HIGH, replace(SMALL, ez=EZGreedyConfig(enabled=True, max_steps=10, mu=0.01)), seed=3)
    acts = [on.act(o, explore=True)[0] for o in obs[:50]]  # epsilon starts at 1: holds from the first step
    assert len(set(acts)) < 25  # held: far fewer distinct actions than steps
    on.ez.held, on.ez.left = np.array([0.9], np.float32), 5
    assert on.act(obs[0], explore=False)[0] != np.float32(0.9)  # greedy acting ignores a hold
    on.end_episode()
    assert on.ez.left == 0 and on.ez.held is None
