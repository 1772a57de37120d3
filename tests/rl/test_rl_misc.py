"""Defaults (Table I), determinism, the benchmark helpers and the package surface."""

import importlib.util

import numpy as np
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


def test_bench_helpers_return_positive_ms():
    assert time_ddpg_update(n=2, warmup=1) > 0
    assert time_ddqn_update(n=2, warmup=1) > 0


def test_public_api():
    for name in rl.__all__:
        assert hasattr(rl, name), name


def test_learning_step_benchmark_interleaves_rounds_and_reports_medians():
    from hmp.experiments.learner_benchmarks import learning_step

    r = learning_step(steps=60, warmup=200, rounds=3)
    assert r["rounds"] == 3 and r["block"] == 20
    logged = {"tb": 3} if importlib.util.find_spec("tensorboard") else {}  # the [tensorboard] extra
    assert {k: len(v) for k, v in r["per_round"].items()} == {"bare": 3, "hmp": 3, "sb3": 3, "td3": 3, "td3_bare": 3,
                                                              **logged}
    assert r["hmp_step_ms"] == float(np.median(r["per_round"]["hmp"]))
    ratios = np.asarray(r["per_round"]["bare"]) / np.asarray(r["per_round"]["hmp"])
    assert r["hmp_vs_bare"] == float(np.median(ratios))
    assert 0 < r["hmp_vs_bare"] and 0 < r["hmp_vs_sb3"]
    td3 = np.asarray(r["per_round"]["td3"]) / np.asarray(r["per_round"]["hmp"])
    assert r["td3_vs_ddpg_step"] == float(np.median(td3)) > 0
    if logged:
        tb = np.asarray(r["per_round"]["tb"]) / np.asarray(r["per_round"]["hmp"])
        assert r["tb_slowdown"] == float(np.median(tb) - 1.0)
        assert 0 < r["log_us_per_step"] < 1e3 * r["hmp_step_ms"]  # timed: a fraction of a learning step
