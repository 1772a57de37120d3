"""The lean update path (hmp.rl.lean, issue 42) against the pinned autograd reference: every tensor equal,
bit for bit, after many updates (networks, targets, BatchNorm buffers, Adam state), and the same metrics."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from hmp.rl import lean
from hmp.rl.ddpg import DDPG, DDPGConfig
from hmp.rl.td3 import TD3, TD3Config

OBS_LOW, OBS_HIGH = -np.full(8, 5.0), np.full(8, 5.0)


def _buffer(agent, seed=0, n=2_000):
    rng = np.random.default_rng(seed)
    buf = agent.make_buffer(seed=seed)
    buf.add_batch(rng.normal(0, 3, (n, 8)), rng.uniform(-1, 1, (n, 1)), rng.normal(size=n), rng.normal(0, 3, (n, 8)),
                  rng.random(n) < 0.1, rng.integers(1, 4, n))
    return buf


def _tensors(agent) -> dict[str, torch.Tensor]:
    """Every tensor of a learner's state: networks and targets (parameters and buffers) and optimisers."""
    out = {}
    for name in ("actor", "actor_target", "critic", "critic_target", "critic2", "critic2_target"):
        if hasattr(agent, name):
            for k, v in getattr(agent, name).state_dict().items():
                out[f"{name}.{k}"] = v
    for name in ("actor_optimizer", "critic_optimizer"):
        for i, st in getattr(agent, name).state_dict()["state"].items():
            for k, v in st.items():
                out[f"{name}.{i}.{k}"] = v
    return out


def assert_same_state(a, b) -> int:
    ta, tb = _tensors(a), _tensors(b)
    assert ta.keys() == tb.keys()
    bad = [k for k in ta if not (ta[k].dtype == tb[k].dtype and torch.equal(ta[k], tb[k]))]
    assert not bad, f"{len(bad)} of {len(ta)} tensors differ: {bad[:6]}"
    return len(ta)


def _pair(cls, config, seed=3):
    ref = cls(8, 1, config, obs_low=OBS_LOW, obs_high=OBS_HIGH, seed=seed)
    ref.lean = False
    new = cls(8, 1, config, obs_low=OBS_LOW, obs_high=OBS_HIGH, seed=seed)
    assert new.lean
    return ref, new


def _run_pair(ref, new, n, batch_size, seed=0):
    buf = _buffer(ref, seed)
    rows = np.random.default_rng(seed + 1)
    for _ in range(n):
        batch = buf._get(rows.integers(0, len(buf), batch_size))
        assert ref.update(batch) == new.update(batch)


@pytest.mark.parametrize("batch_size", [64, 37])
def test_ddpg_lean_update_equals_reference(batch_size):
    ref, new = _pair(DDPG, DDPGConfig(batch_size=batch_size))
    _run_pair(ref, new, 150, batch_size)
    n = assert_same_state(ref, new)
    assert n == 92  # actor and target 16 each (BatchNorm buffers too), critics 6 each, Adam 3 per parameter
    assert int(new.actor.net[2].num_batches_tracked) == 150
    assert float(new.actor_optimizer.state_dict()["state"][0]["step"]) == 150


def test_ddpg_without_actor_batchnorm_equals_reference():
    ref, new = _pair(DDPG, DDPGConfig(actor_batch_norm=False))
    assert not any(isinstance(m, torch.nn.BatchNorm1d) for m in new.actor.modules()) and new.lean
    _run_pair(ref, new, 60, 64)
    assert assert_same_state(ref, new) == 2 * 6 + 2 * 6 + 3 * 12  # actor, critic and targets 6 each; Adam 3 per parameter


def test_ddpg_lean_state_equal_with_weight_decay():
    cfg = DDPGConfig(critic_weight_decay=1e-2, actor_hidden=(32, 16), critic_hidden=(24, 12))
    ref, new = _pair(DDPG, cfg)
    buf = _buffer(ref)
    rows = np.random.default_rng(5)
    for _ in range(100):
        batch = buf._get(rows.integers(0, len(buf), 64))
        assert ref.update(batch) == new.update(batch)
    assert_same_state(ref, new)


def test_td3_lean_update_equals_reference():
    ref, new = _pair(TD3, TD3Config())
    _run_pair(ref, new, 201, 64)  # 100 actor steps, and a last critic-only step
    assert_same_state(ref, new)
    assert ref.target_rng.random() == new.target_rng.random()


def test_td3_with_batchnorm_actor_equals_reference():
    ref, new = _pair(TD3, TD3Config(actor_batch_norm=True, policy_delay=1))
    _run_pair(ref, new, 60, 64)
    assert_same_state(ref, new)


def test_update_actor_against_other_critic_equals_reference():
    ref, new = _pair(DDPG, DDPGConfig(), seed=1)
    other = DDPG(8, 1, DDPGConfig(), obs_low=OBS_LOW, obs_high=OBS_HIGH, seed=2)
    buf = _buffer(other)
    for _ in range(20):  # give the other critic some shape
        other.update(buf.sample(64))
    other_before = copy.deepcopy(_tensors(other))
    rows = np.random.default_rng(9)
    for _ in range(50):
        batch = buf._get(rows.integers(0, len(buf), 64))
        assert ref.update_actor_against(batch, other) == new.update_actor_against(batch, other)
    assert_same_state(ref, new)
    assert all(torch.equal(v, _tensors(other)[k]) for k, v in other_before.items())  # other unchanged


def test_lean_then_reference_calls_mix():
    """A cloning call (reference) between lean ones: the state stays the reference's."""
    ref, new = _pair(DDPG, DDPGConfig())
    teacher = DDPG(8, 1, DDPGConfig(), obs_low=OBS_LOW, obs_high=OBS_HIGH, seed=7)
    buf = _buffer(ref)
    rows = np.random.default_rng(2)
    for i in range(40):
        batch = buf._get(rows.integers(0, len(buf), 64))
        cl = ref.cloning_targets(batch, teacher, -1e9) if i % 5 == 4 else None
        assert ref.update_with_cloning(batch, cl, 0.4) == new.update_with_cloning(batch, cl, 0.4)
    assert_same_state(ref, new)


def test_clone_and_load_state_dict_keep_the_lean_path_equal():
    ref, new = _pair(DDPG, DDPGConfig())
    _run_pair(ref, new, 10, 64)
    new2 = new.clone()
    fresh = DDPG(8, 1, DDPGConfig(), obs_low=OBS_LOW, obs_high=OBS_HIGH, seed=11)
    fresh.load_state_dict(new.state_dict())  # replaces the optimiser state tensors
    ref2 = copy.deepcopy(ref)
    _run_pair(ref, new2, 20, 64, seed=4)
    _run_pair(ref2, fresh, 20, 64, seed=4)
    assert_same_state(ref, new2)
    assert_same_state(ref2, fresh)


def test_planted_fault_is_caught():
    """The comparison can fail: one lean update with a kernel that differs in the last bits."""
    ref, new = _pair(DDPG, DDPGConfig())
    _run_pair(ref, new, 5, 64)
    with torch.no_grad():
        p = next(new.critic.parameters())
        p.copy_(torch.nextafter(p, torch.full_like(p, np.inf)))  # one ulp on every weight of one layer
    with pytest.raises(AssertionError, match="tensors differ"):
        assert_same_state(ref, new)


@pytest.mark.parametrize("config", [DDPGConfig(max_grad_norm=1.0)])
def test_uncovered_configs_take_the_reference(config):
    agent = DDPG(8, 1, config)
    assert not agent.lean
    assert not TD3(8, 1, TD3Config(max_grad_norm=1.0)).lean
    plain = DDPG(8, 1, DDPGConfig())
    plain.actor_optimizer = torch.optim.Adam(plain.actor.parameters(), lr=1e-4)  # not fused
    assert not plain._lean_supported()


@pytest.mark.parametrize("cls, config", [(DDPG, DDPGConfig()), (TD3, TD3Config())])
def test_lean_acting_equals_reference(cls, config):
    """act / act_batch through the lean forward give the reference's bits, one row or many, whatever the
    actor's mode, before and after updates (BatchNorm running statistics that moved)."""
    ref, new = _pair(cls, config)
    obs = np.random.default_rng(4).normal(0, 3, (50, 8)).astype(np.float32)
    for round_ in range(3):
        for i in range(len(obs)):
            assert np.array_equal(ref.act_batch(obs[i]), new.act_batch(obs[i]))
            assert np.array_equal(ref.act(obs[i]), new.act(obs[i]))
        assert np.array_equal(ref.act_batch(obs), new.act_batch(obs))
        _run_pair(ref, new, 5, 64, seed=round_)
        new.actor.eval() if round_ == 1 else new.actor.train()
    with torch.no_grad():
        x = torch.from_numpy(obs)
        assert torch.equal(new.actor.forward_running_stats(x), new.actor.forward_running_stats_reference(x))


def test_lean_kernels_are_what_autograd_calls():
    """The lean path mirrors the kernels a dispatch trace of the reference update lists (torch 2.13): if a
    torch release routes autograd or Adam.step through other kernels, this names the change (the equality
    tests above then say whether the bits moved)."""
    from torch.utils._python_dispatch import TorchDispatchMode

    seen = set()

    class Trace(TorchDispatchMode):
        def __torch_dispatch__(self, func, types, args=(), kwargs=None):
            seen.add(str(func.overloadpacket.__name__))
            return func(*args, **(kwargs or {}))

    ref, _ = _pair(DDPG, DDPGConfig())
    buf = _buffer(ref)
    ref.update(buf.sample(64))
    with Trace():
        ref.update(buf.sample(64))
    mirrored = {"addmm", "relu", "native_batch_norm", "tanh", "cat", "mse_loss", "mse_loss_backward",
                "threshold_backward", "tanh_backward", "native_batch_norm_backward", "mm", "sum", "_fused_adam_",
                "_foreach_add_", "_foreach_mul_"}
    assert mirrored <= seen, f"the reference no longer calls {sorted(mirrored - seen)}"
    assert not {"convolution", "linear_backward", "_batch_norm_with_update"} & seen
