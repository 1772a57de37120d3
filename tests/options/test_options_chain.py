import numpy as np
import pytest

from hmp.agent_interface import run_episode
from hmp.hrl import HierarchicalAgent, MPManager
from hmp.hrl.quick import toy_config
from hmp.options import (
    ChainConfig,
    CreationInfo,
    FeatureConfig,
    Phase,
    PointMassRoadEnv,
    SkillChain,
    TerminationKind,
    TrajectoryRecorder,
    initiation_matrix,
    label_trajectory,
)
from hmp.rl import DDPG, DDPGConfig


def test_label_trajectory_hand_cases():
    T = 8
    no = np.zeros(T + 1, dtype=bool)
    goal = np.zeros(T, dtype=bool)
    goal[-1] = True  # transition 7 reaches the goal
    np.testing.assert_array_equal(label_trajectory(no, goal, np.zeros(T, bool), 3), [0, 0, 0, 0, 0, 1, 1, 1])
    # termination set entered at s_4 (transition 3), left again, never re-entered
    in_term = np.zeros(T + 1, dtype=bool)
    in_term[4] = True
    lab = label_trajectory(in_term, np.zeros(T, bool), np.zeros(T, bool), 2)
    np.testing.assert_array_equal(lab, [0, 0, 1, 1, -1, 0, 0, 0])
    excluded = np.zeros(T, dtype=bool)
    excluded[:2] = True
    np.testing.assert_array_equal(label_trajectory(no, goal, excluded, 10), [-1, -1, 1, 1, 1, 1, 1, 1])
    assert (label_trajectory(no, np.zeros(T, bool), np.zeros(T, bool), 100) == 0).all()  # never reached
    with pytest.raises(ValueError):
        label_trajectory(no[:-1], goal, excluded, 3)


def scripted_episode(env, seed, rng):
    """A noisy throttle walk that does reach the goal (stands in for the epsilon-greedy explorer)."""
    rec = TrajectoryRecorder()
    obs, _ = env.reset(seed=seed)
    while True:
        a = np.array([np.clip(0.35 + 0.5 * rng.normal(), -1, 1)], dtype=np.float32)
        nxt, r, term, trunc, info = env.step(a)
        rec.append(obs, a, r, nxt, term, info["goal"])
        obs = nxt
        if term or trunc:
            rec.truncated = trunc
            return rec.finish()


def test_chain_builds_from_goal_back_to_start_on_scripted_data():
    cfg = toy_config().chain
    mgr = MPManager(toy_config().manager, cfg, seed=0)
    env, rng = PointMassRoadEnv(), np.random.default_rng(0)
    for ep in range(30):
        mgr.end_episode(scripted_episode(env, ep, rng), ep, 0)
        if mgr.chain.complete:
            break
    assert mgr.chain.complete
    chain = mgr.chain.chain
    assert 2 <= len(chain) <= 4
    assert chain[0].termination is TerminationKind.GOAL and chain[0].parent is None
    for prev, nxt in zip(chain, chain[1:]):  # explicit data: each terminates in the previous one's set
        assert nxt.termination is TerminationKind.PARENT and nxt.parent is prev
    start, _ = env.reset(seed=0)
    assert mgr.library.covered(start)
    assert chain[-1].initiation(start)  # the last MP of the chain contains the start state
    # MPs are ordered along the road: the first (goal) MP covers the end, the last the start
    xs = [float(np.median(o.positives.data[:, 0])) for o in chain]
    assert xs == sorted(xs, reverse=True)
    assert len(mgr.library) == len(chain) == mgr.n_mps


def test_initialisation_is_bounded_whatever_the_buffer_size():
    cfg = ChainConfig(init_gradient_steps=25, option_buffer_size=50_000)
    chain = SkillChain(cfg, seed=0)
    donor = DDPG(8, 1, DDPGConfig(actor_hidden=(32, 32), critic_hidden=(32, 32)), seed=0)
    o = chain.new_option(TerminationKind.GOAL, None, CreationInfo(0, 0, "test", "chain"), donor)
    rng = np.random.default_rng(0)
    n = 20_000
    S = rng.normal(size=(n, 8)).astype(np.float32)
    o.buffer.add_batch(S, rng.uniform(-1, 1, (n, 1)), rng.normal(size=n), S, np.zeros(n, bool))
    o.positives.add(S[:500])
    res = chain.initialise(o, donor=None, epoch=3)  # bounded: 25 updates for 20,000 rows, not one per row
    assert res == {"fitted": True, "init_gradient_steps": 25}
    assert o.policy.n_updates == 25 and o.stats.init_gradient_steps == 25
    assert o.phase is Phase.TRAINING and chain.gathering is None


def test_timeouts_produce_negatives_and_training_ends():
    cfg = ChainConfig(training_executions=4, refit_every=2, k_steps=5, features=FeatureConfig(names=("host_x",)))
    chain = SkillChain(cfg, seed=0)
    donor = DDPG(8, 1, DDPGConfig(actor_hidden=(8, 8), critic_hidden=(8, 8)), seed=0)
    o = chain.new_option(TerminationKind.GOAL, None, CreationInfo(0, 0, "test", "chain"), donor)
    S = np.zeros((40, 8), np.float32)
    S[:, 0] = np.linspace(0, 20, 40)
    o.positives.add(S)
    chain.initialise(o, None, 0)
    chain.record_execution(o, S[:10], success=True, epoch=1)
    chain.record_execution(o, S[10:30], success=False, epoch=1)  # a timeout
    assert len(o.negatives) == 1 and o.stats.refits == 1
    chain.record_execution(o, S[:0], success=False, epoch=2)  # empty run: no crash
    out = chain.record_execution(o, S[5:9], success=True, epoch=2)
    assert out["trained"] and o.phase is Phase.TRAINED and o.stats.trained_epoch == 2
    assert initiation_matrix([o], S).shape == (40, 1)


def test_learning_check_agent_chains_on_the_point_mass():
    """End to end with learning policies: the epsilon-greedy fallback explores, the chain forms."""
    env = PointMassRoadEnv()
    agent = HierarchicalAgent.from_env(env, toy_config(), seed=2)
    results = [run_episode(env, agent, seed=ep) for ep in range(14)]
    assert agent.manager.chain.complete
    assert 2 <= agent.manager.n_mps <= 4
    start, _ = env.reset(seed=0)
    assert agent.library.covered(start)
    last = [run_episode(env, agent, seed=100 + i, explore=False, learn=False) for i in range(3)]
    assert all(m["goal"] for m in last)  # greedy MPs drive from start to goal
    assert all(m["mps_used"] for m in last)
    assert results[-1]["fallback_steps"] <= 5  # the chain covers (almost) every state


def test_a_new_option_starts_as_a_copy_of_its_donor_and_the_dead_ddpg_setting_is_dropped():
    """An MP's policy is the fallback's from its start (issue 43: ChainConfig.ddpg, which initialise always
    replaced, left); a saved chain config that has one still loads, whatever its value."""
    import torch

    from hmp.options.chain import upgrade_saved_chain_config

    donor = DDPG(8, 1, DDPGConfig(actor_hidden=(8, 8), critic_hidden=(8, 8)), seed=3)
    o = SkillChain(ChainConfig(), seed=0).new_option(TerminationKind.GOAL, None, CreationInfo(0, 0, "t", "chain"), donor)
    assert o.policy is not donor and o.policy.seed == 1000
    assert all(torch.equal(a, b) for a, b in zip(o.policy.actor.state_dict().values(), donor.actor.state_dict().values()))
    saved = {"k_steps": 50, "ddpg": {"actor_hidden": [32, 32], "actor_lr": 0.5}}
    assert upgrade_saved_chain_config(saved) == {"k_steps": 50}
    assert ChainConfig(**upgrade_saved_chain_config(saved)).k_steps == 50
