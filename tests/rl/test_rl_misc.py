"""Defaults (Table I), determinism, the benchmark helpers and the public helpers no other test uses."""

import importlib.util

import numpy as np
import pytest
import torch

import hmp.rl as rl
from hmp.rl import DDPG, DDQN, DDPGConfig, DDQNConfig
from hmp.rl.update_timing import time_ddpg_update, time_ddqn_update


def test_table_one_defaults():
    d = DDPGConfig()
    assert (d.actor_hidden, d.critic_hidden, d.actor_lr, d.critic_lr, d.batch_size, d.gamma, d.tau) == (
        (400, 300), (400, 300), 1e-4, 1e-3, 64, 0.99, 0.01)
    q = DDQNConfig()
    assert (q.hidden, q.lr, q.batch_size, q.gamma, q.tau) == ((256, 128), 1e-4, 64, 0.99, 1e-3)
    agent = DDPG(8)
    assert isinstance(agent.actor_optimizer, torch.optim.Adam)
    assert agent.actor_optimizer.param_groups[0]["lr"] == 1e-4
    assert agent.critic_optimizer.param_groups[0]["lr"] == 1e-3


def test_raw_sumo_like_observations_are_scaled():
    low = np.array([-200, -200, -np.pi, 0, -200, -200, -np.pi, 0], np.float32)
    high = np.array([200, 200, np.pi, 15, 200, 200, np.pi, 15], np.float32)
    agent = DDPG(8, obs_low=low, obs_high=high)
    obs = np.array([150.0, -80.0, 1.5, 5.0, 160.0, -60.0, -1.5, 3.0], np.float32)
    a = agent.act(obs)
    assert a.shape == (1,) and np.all(np.abs(a) <= 1)
    buf = agent.make_buffer(seed=0)
    for _ in range(70):
        buf.add(obs, a, -0.5, obs, False)
    assert agent.train_from(buf) is None  # below learning_starts
    assert np.isfinite(agent.update(buf.sample(64))["critic_loss"])
    ddqn = DDQN(8, 2, obs_low=low, obs_high=high)
    assert ddqn.make_buffer().mask_dim == 2
    assert ddqn.act(obs, mask=np.array([False, True])) == 1


def _train(seed):
    agent = DDPG(3, 1, DDPGConfig(actor_hidden=(16, 16), critic_hidden=(16, 16), learning_starts=64), seed=seed)
    buf = agent.make_buffer(seed=seed)
    rng = np.random.default_rng(seed)
    buf.add_batch(rng.normal(size=(100, 3)), rng.uniform(-1, 1, (100, 1)), rng.normal(size=100),
                  rng.normal(size=(100, 3)), np.zeros(100, bool))
    agent.train_from(buf, n_updates=10)
    return [p.detach().clone() for p in agent.actor.parameters()]


def test_same_seed_same_training():
    a, b, c = _train(0), _train(0), _train(1)
    assert all(torch.equal(x, y) for x, y in zip(a, b))
    assert not all(torch.equal(x, y) for x, y in zip(a, c))


def test_bench_helpers_time_n_updates_after_the_warmup(monkeypatch):
    calls = []
    for cls in (DDPG, DDQN):
        monkeypatch.setattr(cls, "update", lambda self, *a, _u=cls.update, _c=cls: calls.append(_c) or _u(self, *a))
    time_ddpg_update(n=2, warmup=1)
    time_ddqn_update(n=3, warmup=2)
    assert calls == [DDPG] * 3 + [DDQN] * 5


def test_the_public_helpers_no_other_test_imports():
    """What the names of ``hmp.rl.__all__`` that the other tests do not use do (the rest: test_rl_ddpg,
    test_rl_ddqn, test_rl_networks, test_rl_learning, test_rl_td3)."""
    assert rl.ConstantSchedule(0.3)(0) == rl.ConstantSchedule(0.3)(10**6) == 0.3
    assert rl.EpsilonConfig(kind="constant", start=0.2).make()(10**6) == 0.2
    ddpg, ddqn = rl.DDPG_EPSILON.make(), rl.DDQN_EPSILON.make()  # linear 1.0 -> 0.05, per env step / per decision
    assert (ddpg(0), ddpg(10_000), ddpg(20_000), ddpg(10**6)) == pytest.approx((1.0, 0.525, 0.05, 0.05))
    assert (ddqn(0), ddqn(1_000), ddqn(2_000)) == pytest.approx((1.0, 0.525, 0.05))
    target, source = torch.nn.Linear(3, 2), torch.nn.Linear(3, 2)
    rl.hard_update(target, source)
    assert all(torch.equal(x, y) for x, y in zip(target.state_dict().values(), source.state_dict().values()))
    before = torch.random.get_rng_state()
    with rl.seeded_init(7):
        w = torch.nn.Linear(3, 2).weight.detach().clone()
    with rl.seeded_init(7):
        assert torch.equal(torch.nn.Linear(3, 2).weight, w)  # the same seed, the same weights
    assert torch.equal(torch.random.get_rng_state(), before)  # the global RNG as it was
    batch = rl.Batch(*(np.arange(6, dtype=np.float32).reshape(3, 2),) * 2, np.ones(3, np.float32),
                     np.zeros((3, 2), np.float32), np.zeros(3, bool), np.ones(3, np.int32), None)
    t = rl.as_tensors(batch)
    assert t._fields == batch._fields and rl.as_tensors(t) is t and t.next_mask is None
    assert np.shares_memory(t.obs.numpy(), batch.obs) and t.k.dtype == torch.int32  # no copy, same dtypes


def test_learning_step_benchmark_interleaves_rounds_and_reports_medians(monkeypatch):
    """With a clock that makes every block take a chosen time, the figures are the hand-worked medians over
    rounds and the ratios the medians of the per-round ratios (chosen so that neither a mean nor a ratio of
    medians gives the same numbers), in the contenders' interleaved order."""
    import types

    from hmp.experiments import learner_benchmarks as lb

    tb = importlib.util.find_spec("tensorboard") is not None  # the [tensorboard] extra
    # ms per step of each contender in rounds 1-3, in the order they are timed within a round
    ms = {"bare": [1.0, 4.0, 2.0], "bare_ref": [2.0, 8.0, 4.0], "hmp": [2.0, 2.0, 8.0], "hmp_ref": [3.0, 3.0, 12.0],
          "td3_bare": [2.0, 2.0, 1.0], "td3_bare_ref": [3.0, 3.0, 1.0], "td3": [3.0, 5.0, 4.0],
          "td3_ref": [6.0, 5.0, 4.0], **({"tb": [2.2, 2.4, 8.8]} if tb else {}), "sb3": [6.0, 3.0, 16.0]}
    block, log_s = 2, 0.1  # the logging-cost loop (20,000 calls) takes 0.1 s: 5 us a step
    ticks, now = [], 0.0
    for r in range(3):
        for name in ms:
            ticks += [now, now + ms[name][r] * block / 1e3]
            now += 1.0
    ticks += [now, now + log_s] if tb else []
    clock = iter(ticks)
    monkeypatch.setattr(lb, "time", types.SimpleNamespace(perf_counter=lambda: next(clock)))
    r = lb.learning_step(steps=6, warmup=130, rounds=3)  # learning from step 65: one batch of 64 and some
    assert next(clock, None) is None  # every tick read: each block timed once, in this order
    assert r["rounds"] == 3 and r["block"] == block
    assert r["per_round"].keys() == ms.keys()
    for name, got in r["per_round"].items():
        assert got == pytest.approx(ms[name]), name
    assert r["bare_update_ms"] == pytest.approx(2.0) and r["hmp_step_ms"] == pytest.approx(2.0)
    assert r["sb3_step_ms"] == pytest.approx(6.0) and r["td3_step_ms"] == pytest.approx(4.0)
    assert r["td3_bare_update_ms"] == pytest.approx(2.0)
    assert r["hmp_steps_per_s"] == pytest.approx(500.0) and r["sb3_steps_per_s"] == pytest.approx(1e3 / 6)
    assert r["hmp_vs_bare"] == pytest.approx(0.5)  # bare / hmp per round: 0.5, 2, 0.25 (medians: 1)
    assert r["hmp_vs_sb3"] == pytest.approx(2.0)  # 3, 1.5, 2 (medians: 3)
    assert r["td3_vs_ddpg_step"] == pytest.approx(1.5)  # 1.5, 2.5, 0.5 (medians: 2)
    assert r["td3_vs_ddpg_update"] == pytest.approx(0.5)  # 2, 0.5, 0.5 (medians: 1)
    # the pinned reference's time over the lean path's, per round (issue 42's speed-ups)
    assert r["lean_update"] == pytest.approx(2.0) and r["lean_step"] == pytest.approx(1.5)  # 2, 2, 2 and 1.5 x 3
    assert r["lean_td3_update"] == pytest.approx(1.5)  # 1.5, 1.5, 1 (medians: 1.5)
    assert r["lean_td3_step"] == pytest.approx(1.0)  # 2, 1, 1 (medians: 1)
    if tb:
        assert r["tb_step_ms"] == pytest.approx(2.4)
        assert r["tb_slowdown"] == pytest.approx(0.1)  # 1.1, 1.2, 1.1
        assert r["log_us_per_step"] == pytest.approx(5.0) and r["log_share"] == pytest.approx(5.0 / 2e3)
