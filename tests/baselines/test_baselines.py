"""Baselines: the documented discretisation, save/load round trips, the shared interface."""

import math
from dataclasses import replace

import numpy as np
import pytest

from hmp.baselines import CausalImitation, CheckpointError, FlatDDPG, FlatTD3, TabularQ, TabularQConfig, discretise
from hmp.baselines.common import load_torch, upgrade_flat_config
from hmp.rl import LearnSchedule
from hmp.rl.weights import atomic_torch_save

LOW = np.array([-310, -310, -math.pi, 0] * 2, np.float32)
HIGH = np.array([310, 310, math.pi, 12] * 2, np.float32)


def test_discretisation_known_answers():
    cfg = TabularQConfig()
    # host at (1.75, -80) heading north at 4.2 m/s; other 8 m ahead (north), stopped
    obs = np.array([1.75, -80.0, math.pi / 2, 4.2, 1.75, -72.0, math.pi / 2, 0.0])
    assert discretise(obs, cfg) == (0, -16, 4, 1, 0, 0)
    # the same vehicle 8 m to the host's left (west) and moving at 7 m/s
    obs2 = np.array([1.75, -80.0, math.pi / 2, 4.2, -6.25, -80.0, 0.0, 7.0])
    assert discretise(obs2, cfg)[3:] == (1, 1, 3)
    # the virtual vehicle of an empty road (100 m ahead) is in the last distance bin
    obs3 = np.array([1.75, -80.0, math.pi / 2, 4.2, 1.75, 20.0, math.pi / 2, 4.2])
    assert discretise(obs3, cfg)[3] == len(cfg.distance_edges_m)


def test_tabular_q_update_by_hand():
    agent = TabularQ(seed=0)
    s = np.array([1.75, -80.0, math.pi / 2, 4.2, 1.75, 20.0, math.pi / 2, 4.2])
    s2 = s + np.array([0, 0.5, 0, 0, 0, 0.5, 0, 0])
    agent.observe(s, np.array([1.0]), 1.0, s2, False, False, {})
    assert agent.q[discretise(s, agent.config)][4] == pytest.approx(0.1 * 1.0)  # alpha * (r + gamma * 0 - 0)
    agent.observe(s, np.array([1.0]), 1.0, s2, True, False, {})
    assert agent.q[discretise(s, agent.config)][4] == pytest.approx(0.1 + 0.1 * (1.0 - 0.1))
    assert agent.act(s, explore=False)[0] == 1.0  # greedy picks the only valued action


@pytest.mark.parametrize("make", [lambda: FlatDDPG(LOW, HIGH, seed=3), lambda: TabularQ(seed=3)])
def test_save_load_gives_the_same_actions(tmp_path, make):
    agent = make()
    rng = np.random.default_rng(0)
    obs = rng.uniform(LOW / 2, HIGH / 2, (20, 8)).astype(np.float32)
    for o in obs:  # learn a little so the state is not the initial one
        agent.observe(o, agent.act(o, True), 1.0, o, False, False, {})
    agent.save(tmp_path)
    loaded = type(agent).load(tmp_path)
    for o in obs:
        assert np.array_equal(agent.act(o, explore=False), loaded.act(o, explore=False))


def test_corrupt_or_missing_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(CheckpointError, match="checkpoint not found"):
        FlatDDPG.load(tmp_path)
    FlatDDPG(LOW, HIGH).save(tmp_path)
    f = tmp_path / "flat_ddpg.pt"
    f.write_bytes(f.read_bytes()[: len(f.read_bytes()) // 3])
    with pytest.raises(CheckpointError, match="corrupt checkpoint"):
        FlatDDPG.load(tmp_path)
    (tmp_path / "tabular_q.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="corrupt checkpoint"):
        TabularQ.load(tmp_path)


@pytest.mark.parametrize("cls", [FlatDDPG, FlatTD3, CausalImitation])
def test_a_config_in_the_spelling_before_issue_43_loads(tmp_path, cls):
    """Before issue 43 a flat learner's ``train_every_steps`` and ``gradient_steps`` stood at the top of its
    config; a checkpoint and a policy manifest of that form load, the two in the config's ``schedule``."""
    config = replace(cls.CONFIG(), schedule=LearnSchedule(train_every_steps=2, gradient_steps=3))

    def old_form(d: dict) -> dict:
        d = dict(d)
        schedule = d.pop("schedule")
        return {**d, **schedule}

    agent = cls(LOW, HIGH, config, seed=1)
    agent.save(tmp_path / "checkpoint")
    (f,) = (tmp_path / "checkpoint").glob("*.pt")
    state = load_torch(f)
    state["config"] = old_form(state["config"])
    assert "schedule" not in state["config"] and state["config"]["train_every_steps"] == 2
    atomic_torch_save(state, f)
    assert cls.load(tmp_path / "checkpoint").config == config
    meta = agent.save_policy(tmp_path / "policy")
    assert cls.load_policy(tmp_path / "policy", {**meta, "config": old_form(meta["config"])}).config == config


def test_upgrade_flat_config_moves_the_old_fields_and_refuses_two_values():
    old = {"ddpg": {"actor_lr": 1e-3}, "train_every_steps": 1}
    assert upgrade_flat_config(old, "ddpg") == {"ddpg": {"actor_lr": 1e-3}, "schedule": {"train_every_steps": 1}}
    assert old == {"ddpg": {"actor_lr": 1e-3}, "train_every_steps": 1}  # the input is not changed
    both = {"gradient_steps": 2, "schedule": {"train_every_steps": 3, "gradient_steps": 2}}
    assert upgrade_flat_config(both) == {"schedule": {"train_every_steps": 3, "gradient_steps": 2}}  # the same value
    new = {"schedule": {"train_every_steps": 3}}
    assert upgrade_flat_config(new) == new and upgrade_flat_config(None) is None
    with pytest.raises(ValueError, match=r"^td3: train_every_steps = 1 and schedule.train_every_steps = 3: one setting "
                                         r"under its old and its new name; keep schedule.train_every_steps$"):
        upgrade_flat_config({"train_every_steps": 1, "schedule": {"train_every_steps": 3}}, "td3")


def test_flat_ddpg_stores_the_scaled_reward_and_leaves_it_as_the_env_gave_it_at_scale_one():
    from hmp.baselines import FlatDDPGConfig

    rng = np.random.default_rng(0)
    rows = [(rng.uniform(LOW, HIGH).astype(np.float32), float(r)) for r in (1.25, -100.0, 0.1 + 0.2)]
    scaled = FlatDDPG(LOW, HIGH, FlatDDPGConfig(reward_scale=0.1), seed=0)
    plain = FlatDDPG(LOW, HIGH, FlatDDPGConfig(), seed=0)
    for o, r in rows:
        for agent in (scaled, plain):
            agent.observe(o, np.zeros(1, np.float32), r, o, False, False, {})
    np.testing.assert_array_equal(plain.buffer.reward[:3], np.array([1.25, -100.0, 0.1 + 0.2], np.float32))
    np.testing.assert_array_equal(scaled.buffer.reward[:3], np.array([0.125, -10.0, (0.1 + 0.2) * 0.1], np.float32))
    with pytest.raises(ValueError, match="reward_scale must be > 0"):
        FlatDDPGConfig(reward_scale=0.0)
