"""Flat TD3 and flat SAC behind the agent interface: random actions until learning starts (then TD3's noisy
actor, SAC's sampled policy), checkpoints without pickled objects that resume bit for bit, clear errors on
damaged files, a policy artefact that acts as the agent."""

import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from hmp.baselines import CheckpointError, FlatSAC, FlatSACConfig, FlatTD3, FlatTD3Config
from hmp.rl import LearnSchedule, SACConfig, TD3Config

LOW = np.array([-310, -310, -math.pi, 0] * 2, np.float32)
HIGH = np.array([310, 310, math.pi, 12] * 2, np.float32)
SMALL = FlatTD3Config(td3=TD3Config(actor_hidden=(16, 16), critic_hidden=(16, 16), batch_size=8, learning_starts=30),
                      schedule=LearnSchedule(train_every_steps=2))
SMALL_SAC = FlatSACConfig(sac=SACConfig(actor_hidden=(16, 16), critic_hidden=(16, 16), batch_size=8, learning_starts=30),
                          schedule=LearnSchedule(train_every_steps=2))
AGENTS = pytest.mark.parametrize("cls,config", [(FlatTD3, SMALL), (FlatSAC, SMALL_SAC)], ids=["td3", "sac"])
NETS = {"td3": ("actor", "critic", "critic2", "actor_target", "critic_target", "critic2_target"),
        "sac": ("actor", "critic", "critic2", "critic_target", "critic2_target")}


def _stream(n: int, seed: int = 0):
    """``n`` made-up transitions: (obs, reward, next_obs, terminated)."""
    rng = np.random.default_rng(seed)
    obs = rng.uniform(LOW / 2, HIGH / 2, (n + 1, 8)).astype(np.float32)
    return [(obs[i], float(rng.normal()), obs[i + 1], bool(rng.random() < 0.05)) for i in range(n)]


def _feed(agent, stream) -> list[np.ndarray]:
    actions = []
    for o, r, o2, term in stream:
        a = agent.act(o, explore=True)
        agent.observe(o, a, r, o2, term, False, {})
        actions.append(a)
    return actions


def _uniform_first(agent, name: str):
    """The first 30 steps (learning_starts) act uniformly from the learner's RNG, seeded with the agent's seed;
    returns the stream, that RNG's copy (at the draw the next step makes) and the 31st observation."""
    assert agent.name == name
    stream = _stream(40)
    rng = np.random.default_rng(1)
    first = _feed(agent, stream[:30])
    np.testing.assert_array_equal(np.concatenate(first), rng.uniform(-1, 1, 30).astype(np.float32))
    return stream, rng, stream[30][0]


def test_uniform_actions_until_learning_starts_then_the_noisy_actor():
    agent = FlatTD3(LOW, HIGH, SMALL, seed=1)
    stream, rng, o = _uniform_first(agent, "td3")
    greedy = agent.act(o, explore=False)
    noisy = agent.act(o, explore=True)
    np.testing.assert_allclose(noisy, np.clip(greedy + rng.normal(0.0, 0.1, 1), -1, 1).astype(np.float32))
    assert agent.td3.n_updates == 1  # the 30th step stored the 30th row and made the first update
    _feed(agent, stream[30:34])
    assert agent.td3.n_updates == 3 and "critic_loss" in agent.end_episode()


@AGENTS
def test_checkpoint_reads_without_pickle_and_resumes_bit_for_bit(tmp_path, cls, config):
    stream = _stream(120)
    a = cls(LOW, HIGH, config, seed=2)
    _feed(a, stream[:61])  # mid-way between two of TD3's actor steps
    a.save_checkpoint(tmp_path)
    torch.load(tmp_path / cls.CHECKPOINT, weights_only=True)  # both files open without unpickling objects
    with np.load(tmp_path / "buffer.npz", allow_pickle=False) as z:
        assert len(z["obs"]) == 61
    b = cls.load(tmp_path)
    la, lb = getattr(a, cls.LEARNER), getattr(b, cls.LEARNER)
    assert b.steps == a.steps == 61 and lb.n_updates == la.n_updates > 0 and b.config == a.config
    assert _feed(a, stream[61:]) == _feed(b, stream[61:])  # bit-equal arrays, exploration included
    for name in NETS[cls.name]:
        for pa, pb in zip(getattr(la, name).state_dict().values(), getattr(lb, name).state_dict().values()):
            assert torch.equal(pa, pb), name
    assert a.end_episode() == b.end_episode()


@AGENTS
def test_damaged_or_missing_checkpoint_is_a_clear_error(tmp_path, cls, config):
    with pytest.raises(CheckpointError, match="checkpoint not found"):
        cls.load(tmp_path)
    cls(LOW, HIGH, config).save(tmp_path)
    f = tmp_path / cls.CHECKPOINT
    good = f.read_bytes()
    f.write_bytes(good[: len(good) // 3])
    with pytest.raises(CheckpointError, match=f"{cls.CHECKPOINT}: corrupt checkpoint"):
        cls.load(tmp_path)
    f.write_bytes(good)
    (tmp_path / "buffer.npz").write_bytes(b"not a zip")
    with pytest.raises(CheckpointError, match="buffer.npz: corrupt checkpoint"):
        cls.load(tmp_path)


@AGENTS
def test_policy_artefact_acts_as_the_trained_agent(tmp_path, cls, config):
    agent = cls(LOW, HIGH, config, seed=4)
    _feed(agent, _stream(200, seed=4))
    assert getattr(agent, cls.LEARNER).n_updates > 50  # trained: the actor is not its initial one
    meta = agent.save_policy(tmp_path)
    policy = cls.load_policy(tmp_path, meta)
    fresh = cls(LOW, HIGH, config, seed=4)
    for o, _, _, _ in _stream(30, seed=5):
        assert np.array_equal(agent.act(o, explore=False), policy.act(o, explore=False))
    assert not np.array_equal(agent.act(o, explore=False), fresh.act(o, explore=False))
    with pytest.raises(ValueError, match="n_step must be >= 1"):
        replace(config, n_step=0)


def test_sac_acts_uniformly_until_learning_starts_then_samples_its_policy():
    agent = FlatSAC(LOW, HIGH, SMALL_SAC, seed=1)
    stream, rng, o = _uniform_first(agent, "sac")
    with torch.no_grad():
        mean, log_std = agent.sac.actor(agent.sac._obs(o))
    assert np.array_equal(agent.act(o, explore=False), torch.tanh(mean)[0].numpy())  # greedy: tanh(mu)
    sampled = agent.act(o, explore=True)
    eps = rng.standard_normal((1, 1)).astype(np.float32)  # the next draw of the same stream
    np.testing.assert_allclose(sampled, np.tanh(mean.numpy() + np.exp(log_std.numpy()) * eps)[0], rtol=1e-6)
    assert agent.sac.n_updates == 1  # the 30th step stored the 30th row and made the first update
    _feed(agent, stream[30:34])
    assert agent.sac.n_updates == 3 and {"critic_loss", "alpha", "entropy"} <= set(agent.end_episode())
