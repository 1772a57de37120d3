"""Flat DDPG shown the causal rule's demonstrations (hmp.baselines.demonstrations, issue 41's labelled
hybrid): the rule's episodes land in their own buffer once per learning stage, every update mixes them
in, the Q-filter keeps only the demonstrated actions the critic rates higher, and a checkpoint resumes
the same updates bit for bit."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import torch
from torch import nn

from hmp.baselines import FlatDDPG, FlatDDPGConfig
from hmp.baselines.demonstrations import DemoConfig, demo_seed
from hmp.experiments import load_profile, run_one
from hmp.experiments.profile import ProfileError
from hmp.rl import DDPG, DDPGConfig
from hmp.rl.buffer import Batch, concat_batches

LANE_CHANGE = {"lane_change": 1.0, "left_turn": 0.0, "u_turn": 0.0}


def _agent(env, demo: DemoConfig, seed: int = 0, learning_starts: int = 64) -> FlatDDPG:
    config = FlatDDPGConfig(ddpg=DDPGConfig(learning_starts=learning_starts), demo=demo)
    return FlatDDPG(env.observation_space.low, env.observation_space.high, config, seed=seed)


@pytest.mark.parametrize("field, value", [("episodes", -1), ("batch_size", 0), ("capacity", 0),
                                          ("cloning_weight", -0.1), ("cloning_weight", float("nan")),
                                          ("expert_sees", "oracle"), ("episodes", 2.5)])
def test_a_bad_setting_names_its_field(field, value):
    with pytest.raises(ValueError, match=f"DemoConfig.{field}"):
        DemoConfig(**{field: value})


def test_a_bad_setting_in_a_profile_is_one_line_naming_it():
    with pytest.raises(ProfileError, match="episodes") as err:
        load_profile("tiny", ["agents.ddpg.demo.episodes=-3"])
    assert "\n" not in str(err.value)


def test_off_by_default_nothing_is_gathered_nor_saved(make_env, tmp_path):
    env = make_env(presence=LANE_CHANGE)
    agent = _agent(env, DemoConfig())
    assert agent.demos is None and agent.prepare_stage(env, 0) is None
    agent.save(tmp_path)
    assert not (tmp_path / "demos.npz").exists()


def test_the_rule_drives_each_learning_stage_once_on_seeds_of_its_own(make_env):
    env = make_env(presence=LANE_CHANGE)
    a, b = _agent(env, DemoConfig(episodes=2)), _agent(env, DemoConfig(episodes=2))
    summary = a.prepare_stage(env, 1)
    assert summary["episodes"] == 2 and summary["goal"] == 1.0  # the causal rule passes the lane change alone
    assert len(a.demos) == summary["steps"] > 0
    assert a.prepare_stage(env, 1) is None and len(a.demos) == summary["steps"]  # once per stage
    b.prepare_stage(env, 1)
    for x, y in zip(a.demos.ordered(), b.demos.ordered()):  # the same seeds, the same rows
        np.testing.assert_array_equal(x, y)
    # the first demonstration is the episode of its own seed, the rule's action in its first state
    obs, _ = env.reset(seed=demo_seed(0, 1, 0))
    np.testing.assert_array_equal(a.demos.ordered().obs[0], obs)
    assert demo_seed(0, 1, 0) != demo_seed(0, 1, 1) != demo_seed(0, 2, 0)
    a.prepare_stage(env, 2)  # another stage: more
    assert len(a.demos) > summary["steps"] and [d["stage_index"] for d in a.demo_stages] == [1, 2]


class _RatesTheAction(nn.Module):
    """A critic whose Q(s, a) is the action itself: the larger action is the better one."""

    def forward(self, obs, action):
        return action.reshape(-1, 1)


def test_the_q_filter_keeps_the_actions_the_critic_rates_above_the_actors_own():
    ddpg = DDPG(2, 1, DDPGConfig(actor_hidden=(8,), critic_hidden=(8,)), seed=0)
    ddpg.critic = _RatesTheAction()
    obs = np.array([[0.1, 0.2], [0.3, -0.4], [-0.5, 0.6]], np.float32)
    own = ddpg.act_batch(obs).reshape(-1)
    demo_action = (own + np.array([0.2, -0.2, 0.05], np.float32)).reshape(-1, 1)
    batch = Batch(obs, demo_action, np.zeros(3, np.float32), obs, np.zeros(3, bool), np.ones(3, np.int32), None)
    targets = ddpg.own_action_targets(batch)
    assert targets.better.tolist() == [True, False, True]
    torch.testing.assert_close(targets.action, torch.from_numpy(demo_action))
    assert ddpg.own_action_targets(batch, margin=0.1).better.tolist() == [True, False, False]
    assert ddpg.own_action_targets(batch, margin=0.5) is None  # none better by that much: no cloning term


def test_concat_batches_keeps_the_rows_in_order():
    a = Batch(np.zeros((2, 3)), np.zeros((2, 1)), np.zeros(2), np.zeros((2, 3)), np.zeros(2, bool), np.ones(2), None)
    b = Batch(np.ones((1, 3)), np.ones((1, 1)), np.ones(1), np.ones((1, 3)), np.ones(1, bool), np.ones(1) * 2, None)
    c = concat_batches(a, b)
    assert c.obs.shape == (3, 3) and c.obs[2].tolist() == [1, 1, 1] and c.k.tolist() == [1, 1, 2] and c.next_mask is None


def _feed(env, agent, episodes: int, seed0: int) -> list[dict]:
    out = []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed0 + ep)
        for _ in range(40):
            action = agent.act(obs, explore=True)
            nxt, r, term, trunc, info = env.step(action)
            m = agent.observe(obs, action, r, nxt, term, trunc, info)
            if m:
                out.append(m)
            obs = nxt
            if term or trunc:
                break
        agent.end_episode()
    return out


def test_updates_mix_the_demonstrations_in_and_a_checkpoint_resumes_them_bit_for_bit(make_env, tmp_path):
    env = make_env(presence=LANE_CHANGE)
    agent = _agent(env, DemoConfig(episodes=1, batch_size=8, cloning_weight=0.4))
    agent.prepare_stage(env, 0)
    first = _feed(env, agent, 3, 100)
    assert first and any("cloning_loss" in m for m in first)  # the Q-filter let some demonstrated action through
    agent.save(tmp_path / "ckpt")
    resumed = FlatDDPG.load(tmp_path / "ckpt")
    assert resumed.demo_stages == agent.demo_stages and resumed.prepare_stage(env, 0) is None
    for x, y in zip(agent.demos.ordered(), resumed.demos.ordered()):
        np.testing.assert_array_equal(x, y)
    a, b = _feed(env, agent, 2, 200), _feed(env, resumed, 2, 200)
    assert a == b and a
    for (n, p), q in zip(agent.ddpg.actor.state_dict().items(), resumed.ddpg.actor.state_dict().values()):
        assert torch.equal(p, q), n


def test_without_the_cloning_weight_the_actor_loss_is_ddpgs(make_env):
    env = make_env(presence=LANE_CHANGE)
    agent = _agent(env, DemoConfig(episodes=1, batch_size=8))
    agent.prepare_stage(env, 0)
    metrics = _feed(env, agent, 3, 100)
    assert metrics and not any("cloning_loss" in m for m in metrics)


def test_a_run_gathers_them_at_each_learning_stage_and_a_resumed_run_not_again(tmp_path):
    profile = load_profile("tiny", ["agents.ddpg.demo.episodes=1", "agents.ddpg.demo.batch_size=4"])
    whole = run_one("ddpg", 0, profile, tmp_path / "whole")
    done = json.loads((whole / "prepare_stage.json").read_text())
    learning = [s.name for s in profile.stages if s.learn]
    assert list(done) == learning and [d["stage_index"] for d in done.values()] == list(range(len(learning)))
    part = tmp_path / "part"
    run_one("ddpg", 0, profile, part, stop_after=5)  # the last checkpoint at epoch 3, mid-stage
    run_one("ddpg", 0, profile, part, resume=True)
    pd.testing.assert_frame_equal(pd.read_csv(whole / "metrics.csv"), pd.read_csv(part / "metrics.csv"))
