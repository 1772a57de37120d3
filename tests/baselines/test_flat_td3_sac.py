"""Flat TD3 behind the agent interface: random actions until learning starts, checkpoints without pickled
objects that resume bit for bit, clear errors on damaged files, a policy artefact that acts as the agent."""

import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from hmp.baselines import CheckpointError, FlatTD3, FlatTD3Config
from hmp.rl import LearnSchedule, TD3Config

LOW = np.array([-310, -310, -math.pi, 0] * 2, np.float32)
HIGH = np.array([310, 310, math.pi, 12] * 2, np.float32)
SMALL = FlatTD3Config(td3=TD3Config(actor_hidden=(16, 16), critic_hidden=(16, 16), batch_size=8, learning_starts=30),
                      schedule=LearnSchedule(train_every_steps=2))


def _stream(n: int, seed: int = 0):
    """``n`` made-up transitions: (obs, reward, next_obs, terminated)."""
    rng = np.random.default_rng(seed)
    obs = rng.uniform(LOW / 2, HIGH / 2, (n + 1, 8)).astype(np.float32)
    return [(obs[i], float(rng.normal()), obs[i + 1], bool(rng.random() < 0.05)) for i in range(n)]


def _feed(agent: FlatTD3, stream) -> list[np.ndarray]:
    actions = []
    for o, r, o2, term in stream:
        a = agent.act(o, explore=True)
        agent.observe(o, a, r, o2, term, False, {})
        actions.append(a)
    return actions


def test_uniform_actions_until_learning_starts_then_the_noisy_actor():
    agent = FlatTD3(LOW, HIGH, SMALL, seed=1)
    assert agent.name == "td3"
    stream = _stream(40)
    rng = np.random.default_rng(1)  # the learner's exploration RNG is seeded with the agent's seed
    first = _feed(agent, stream[:30])
    np.testing.assert_array_equal(np.concatenate(first), rng.uniform(-1, 1, 30).astype(np.float32))
    o = stream[30][0]
    greedy = agent.act(o, explore=False)
    noisy = agent.act(o, explore=True)
    np.testing.assert_allclose(noisy, np.clip(greedy + rng.normal(0.0, 0.1, 1), -1, 1).astype(np.float32))
    assert agent.td3.n_updates == 1  # the 30th step stored the 30th row and made the first update
    _feed(agent, stream[30:34])
    assert agent.td3.n_updates == 3 and "critic_loss" in agent.end_episode()


def test_checkpoint_reads_without_pickle_and_resumes_bit_for_bit(tmp_path):
    stream = _stream(120)
    a = FlatTD3(LOW, HIGH, SMALL, seed=2)
    _feed(a, stream[:61])  # mid-way between two actor steps
    a.save_checkpoint(tmp_path)
    torch.load(tmp_path / "flat_td3.pt", weights_only=True)  # both files open without unpickling objects
    with np.load(tmp_path / "buffer.npz", allow_pickle=False) as z:
        assert len(z["obs"]) == 61
    b = FlatTD3.load(tmp_path)
    assert b.steps == a.steps == 61 and b.td3.n_updates == a.td3.n_updates and b.config == a.config
    assert _feed(a, stream[61:]) == _feed(b, stream[61:])  # bit-equal arrays, exploration included
    for name in ("actor", "critic", "critic2", "actor_target", "critic_target", "critic2_target"):
        for pa, pb in zip(getattr(a.td3, name).state_dict().values(), getattr(b.td3, name).state_dict().values()):
            assert torch.equal(pa, pb), name
    assert a.end_episode() == b.end_episode()


def test_damaged_or_missing_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(CheckpointError, match="checkpoint not found"):
        FlatTD3.load(tmp_path)
    FlatTD3(LOW, HIGH, SMALL).save(tmp_path)
    f = tmp_path / "flat_td3.pt"
    good = f.read_bytes()
    f.write_bytes(good[: len(good) // 3])
    with pytest.raises(CheckpointError, match="flat_td3.pt: corrupt checkpoint"):
        FlatTD3.load(tmp_path)
    f.write_bytes(good)
    (tmp_path / "buffer.npz").write_bytes(b"not a zip")
    with pytest.raises(CheckpointError, match="buffer.npz: corrupt checkpoint"):
        FlatTD3.load(tmp_path)


def test_policy_artefact_acts_as_the_trained_agent(tmp_path):
    agent = FlatTD3(LOW, HIGH, SMALL, seed=4)
    _feed(agent, _stream(200, seed=4))
    assert agent.td3.n_updates > 50  # trained: the actor is not its initial one
    meta = agent.save_policy(tmp_path)
    policy = FlatTD3.load_policy(tmp_path, meta)
    fresh = FlatTD3(LOW, HIGH, SMALL, seed=4)
    for o, _, _, _ in _stream(30, seed=5):
        assert np.array_equal(agent.act(o, explore=False), policy.act(o, explore=False))
    assert not np.array_equal(agent.act(o, explore=False), fresh.act(o, explore=False))
    with pytest.raises(ValueError, match="n_step must be >= 1"):
        replace(SMALL, n_step=0)
