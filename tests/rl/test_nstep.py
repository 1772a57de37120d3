"""n-step returns (hmp.rl.nstep, issue 41) against hand-worked rows, and the flat learners that take them:
a checkpoint taken mid-episode resumes to the same rows, and the default (n = 1) stores what it stored before."""

from __future__ import annotations

import numpy as np
import pytest

from hmp.baselines import FlatDDPG, FlatDDPGConfig, FlatTD3, FlatTD3Config
from hmp.rl import DDPGConfig, ReplayBuffer, TD3Config
from hmp.rl.nstep import NStepWriter

REWARDS = [1.0, 2.0, 3.0, 4.0, 5.0]


def _obs(i: int) -> np.ndarray:
    return np.full(2, float(i), np.float32)


def _episode(writer: NStepWriter, terminated_at_end: bool) -> None:
    """Five steps s_i -> s_{i+1} with reward i+1 and action i/10; the last ends the episode."""
    for i, r in enumerate(REWARDS):
        last = i == len(REWARDS) - 1
        writer.add(_obs(i), [i / 10], r, _obs(i + 1), last and terminated_at_end, last and not terminated_at_end)


@pytest.mark.parametrize("terminated", [True, False], ids=["terminated", "truncated"])
def test_three_step_rows_match_hand_worked_returns(terminated):
    buf = ReplayBuffer(16, 2, 1, seed=0)
    writer = NStepWriter(buf, 3, gamma=0.5)
    _episode(writer, terminated)
    rows = buf.ordered()
    # t=0: 1 + .5*2 + .25*3; t=1: 2 + .5*3 + .25*4; t=2: 3 + .5*4 + .25*5; then the episode's end cuts k
    np.testing.assert_allclose(rows.reward, [2.75, 4.5, 6.25, 6.5, 5.0])
    np.testing.assert_array_equal(rows.k, [3, 3, 3, 2, 1])
    np.testing.assert_array_equal(rows.obs[:, 0], [0, 1, 2, 3, 4])
    np.testing.assert_array_equal(rows.next_obs[:, 0], [3, 4, 5, 5, 5])
    np.testing.assert_allclose(rows.action[:, 0], [0.0, 0.1, 0.2, 0.3, 0.4], rtol=1e-6)
    # only a collision or the goal stops the bootstrap; a time-out's rows still bootstrap
    np.testing.assert_array_equal(rows.terminated, [False, False, terminated, terminated, terminated])
    assert len(writer) == 0


def test_rows_wait_until_n_steps_are_known():
    buf = ReplayBuffer(16, 2, 1, seed=0)
    writer = NStepWriter(buf, 3, gamma=0.9)
    writer.add(_obs(0), [0.0], 1.0, _obs(1), False, False)
    writer.add(_obs(1), [0.0], 1.0, _obs(2), False, False)
    assert len(buf) == 0 and len(writer) == 2
    writer.add(_obs(2), [0.0], 1.0, _obs(3), False, False)
    assert len(buf) == 1 and buf.ordered().reward[0] == pytest.approx(1 + 0.9 + 0.81)


def test_one_step_writes_straight_through():
    direct, through = ReplayBuffer(16, 2, 1, seed=0), ReplayBuffer(16, 2, 1, seed=0)
    writer = NStepWriter(through, 1, gamma=0.5)
    for i, r in enumerate(REWARDS):
        direct.add(_obs(i), [i / 10], r, _obs(i + 1), i == 4)
        writer.add(_obs(i), [i / 10], r, _obs(i + 1), i == 4, False)
    for a, b in zip(direct.ordered(), through.ordered()):
        np.testing.assert_array_equal(a, b)


def test_n_below_one_is_refused():
    with pytest.raises(ValueError, match="n_step"):
        NStepWriter(ReplayBuffer(4, 2, 1), 0, 0.9)
    with pytest.raises(ValueError, match="n_step"):
        FlatDDPGConfig(n_step=0)
    with pytest.raises(ValueError, match="n_step"):
        FlatTD3Config(n_step=0)


SMALL_DDPG = FlatDDPGConfig(ddpg=DDPGConfig(actor_hidden=(8,), critic_hidden=(8,), learning_starts=4, batch_size=4),
                            n_step=3)
SMALL_TD3 = FlatTD3Config(td3=TD3Config(actor_hidden=(8,), critic_hidden=(8,), learning_starts=4, batch_size=4), n_step=3)


@pytest.mark.parametrize("cls,config", [(FlatDDPG, SMALL_DDPG), (FlatTD3, SMALL_TD3)], ids=["ddpg", "td3"])
def test_flat_learner_resumed_mid_episode_stores_the_same_rows(cls, config, tmp_path):
    low, high = -np.ones(2, np.float32), np.ones(2, np.float32)
    rng = np.random.default_rng(3)
    steps = [(rng.uniform(-1, 1, 2).astype(np.float32), rng.uniform(-1, 1, 1).astype(np.float32), float(rng.normal()))
             for _ in range(13)]

    def feed(agent, part):
        for i, (o, a, r) in part:
            agent.observe(o, a, r, o + 0.1, False, i == 12, {})

    whole = cls(low, high, config, seed=1)
    feed(whole, enumerate(steps))
    first = cls(low, high, config, seed=1)
    feed(first, list(enumerate(steps))[:8])
    assert len(first.writer) == 2  # two steps held back when the checkpoint is taken
    first.save(tmp_path)
    resumed = cls.load(tmp_path)
    assert len(resumed.writer) == 2
    feed(resumed, list(enumerate(steps))[8:])
    for a, b in zip(whole.buffer.ordered(), resumed.buffer.ordered()):
        np.testing.assert_array_equal(a, b)
    assert sorted(set(whole.buffer.ordered().k.tolist())) == [1, 2, 3]


def test_a_writer_restored_mid_stretch_flushes_the_rows_the_original_flushes():
    """flush() bootstraps from the last next_obs added; it is part of the state, so a restored writer cuts
    the same returns (hand-worked: gamma 0.5, rewards 1 and 2 pending, cut at s_2)."""
    original, restored = ReplayBuffer(8, 2, 1, seed=0), ReplayBuffer(8, 2, 1, seed=0)
    w = NStepWriter(original, 3, gamma=0.5)
    for i in range(2):
        w.add(_obs(i), [i / 10], REWARDS[i], _obs(i + 1), False, False)
    state = w.state_dict()
    assert state["nstep_last_next_obs"].tolist() == [[2.0, 2.0]]
    again = NStepWriter(restored, 3, gamma=0.5)
    again.load_state_dict(state)
    w.flush()
    again.flush()
    for a, b in zip(original.ordered(), restored.ordered()):
        np.testing.assert_array_equal(a, b)
    rows = restored.ordered()
    assert rows.reward.tolist() == [1.0 + 0.5 * 2.0, 2.0] and rows.next_obs.tolist() == [[2.0, 2.0]] * 2
    assert rows.k.tolist() == [2, 1] and not rows.terminated.any()
    assert NStepWriter(original, 3, 0.5).state_dict()["nstep_last_next_obs"].shape == (0, 2)  # nothing pending
