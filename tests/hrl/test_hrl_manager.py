import dataclasses
import math

import numpy as np
import pytest
import torch

from hmp.agent_interface import run_episode
from hmp.hrl.deciders import Decision
from hmp.hrl.deciders.ddqn_decider import DDQNDecider
from hmp.hrl import HierarchicalAgent, MPManager
from hmp.hrl.quick import toy_config
from hmp.options import CreationInfo, PointMassRoadEnv, TerminationKind, Trajectory


def fitted_option(mgr, x0, x1, seed=0):
    chain = mgr.chain
    o = chain.new_option(TerminationKind.GOAL, None, CreationInfo(0, 0, "test", "chain"), donor=mgr.fallback)
    S = np.zeros((100, 8), np.float32)
    S[:, 0] = np.random.default_rng(seed).uniform(x0, x1, 100)
    S[:, 4] = S[:, 0] + 100
    o.positives.add(S)
    chain.initialise(o, None, 0)
    return o


def road_traj(x0=0.0, x1=30.0, n=60, vehicle=False):
    obs = np.zeros((n + 1, 8), np.float32)
    obs[:, 0] = np.linspace(x0, x1, n + 1)
    obs[:, 3] = 5.0
    obs[:, 4] = obs[:, 0] + 100
    obs[:, 7] = 5.0
    if vehicle:  # a crossing vehicle near the road
        obs[:, 4], obs[:, 5], obs[:, 6], obs[:, 7] = 18.0, np.linspace(-15, 5, n + 1), math.pi / 2, 4.0
    goal = np.zeros(n, bool)
    return Trajectory(obs, np.zeros((n, 1), np.float32), np.zeros(n, np.float32), goal.copy(), goal)


def test_the_ddqn_decider_gains_a_node_per_mp_and_keeps_old_values():
    """The manager tells its listener of each MP added; the DDQN decider grows its net and its memory's
    masks by one node, old values kept."""
    config = toy_config()
    mgr = MPManager(config.manager, config.chain, seed=0)
    decider = DDQNDecider(Decision("ddqn").settings, config, 8, None, None, seed=0)
    mgr.on_mp_added = decider.on_mp_added
    assert decider.ddqn is None
    o0 = fitted_option(mgr, 0, 15)
    assert mgr.add_mp(o0) == 0 and decider.ddqn.n_actions == 1 and decider.buffer.mask_dim == 1
    s = road_traj().obs[:5]
    q_before = decider.ddqn.q_values_batch(s).copy()
    o1 = fitted_option(mgr, 15, 30, seed=1)
    assert mgr.add_mp(o1) == 1
    assert decider.ddqn.n_actions == 2 == mgr.n_mps and decider.buffer.mask_dim == 2
    np.testing.assert_array_equal(decider.ddqn.q_values_batch(s)[:, :1], q_before)
    assert [e["event"] for e in mgr.events] == ["added", "added"]


def test_novelty_is_debounced_and_needs_no_label():
    mgr = MPManager(toy_config().manager, toy_config().chain, seed=0)
    mgr.add_mp(fitted_option(mgr, -5, 35))
    mgr.chain.complete = True
    for ep in range(10):  # known situation: nothing starts
        out = mgr.end_episode(road_traj(), ep, 0)
        assert out["uncovered_steps"] < 10 and not out["novel"] and not out["started"]
    noisy = road_traj(n=60)
    noisy.obs[10:14, 4] = 25.0  # a few odd states (4 < novelty_min_steps)
    for ep in range(10, 20):
        assert not mgr.end_episode(noisy, ep, 0)["started"]
    out = mgr.end_episode(road_traj(vehicle=True), 20, 0)  # one novel episode: not yet
    assert out["novel"] and not out["started"]
    out = mgr.end_episode(road_traj(vehicle=True), 21, 0)  # second (novelty_min_episodes = 2)
    assert out["started"] and mgr.chain.gathering.created.kind == "novelty"
    assert mgr.chain.gathering.termination is TerminationKind.COVERED
    assert mgr.n_mps == 1  # not in the library before its classifier is fit


def test_novelty_test_rests_after_an_mp_is_added():
    cfg = toy_config()
    manager_cfg = dataclasses.replace(cfg.manager, novelty_cooldown_episodes=4)
    mgr = MPManager(manager_cfg, cfg.chain, seed=0)
    mgr.add_mp(fitted_option(mgr, -5, 35))
    mgr.chain.complete = True
    assert mgr.cooldown_left == 4
    for ep in range(4):  # novel episodes during the rest are not counted
        out = mgr.end_episode(road_traj(vehicle=True), ep, 0)
        assert not out["novel"] and not out["started"] and out["uncovered_steps"] >= 10
    assert mgr.cooldown_left == 0 and len(mgr.window) == 0
    assert mgr.end_episode(road_traj(vehicle=True), 4, 0)["novel"]
    assert mgr.end_episode(road_traj(vehicle=True), 5, 0)["started"]  # 2 novel episodes after the rest
    state = mgr.state()
    mgr2 = MPManager(manager_cfg, cfg.chain, seed=0)
    mgr2.load_state({**state, "chain_ids": []})
    assert mgr2.cooldown_left == mgr.cooldown_left


def test_max_mps_caps_the_library():
    cfg = toy_config()
    mgr = MPManager(type(cfg.manager)(max_mps=1, ddqn=cfg.manager.ddqn, fallback=cfg.manager.fallback,
                                      novelty_min_steps=10, novelty_min_episodes=1, novelty_window=2),
                    cfg.chain, seed=0)
    mgr.add_mp(fitted_option(mgr, -5, 35))
    mgr.chain.complete = True
    for ep in range(5):
        assert not mgr.end_episode(road_traj(vehicle=True), ep, 0)["started"]
    with pytest.raises(RuntimeError):
        mgr.add_mp(fitted_option(mgr, 0, 1))


def test_switching_on_a_vehicle_creates_a_new_mp_unchanged_creates_none(plain_agent_dir):
    torch.manual_seed(0)
    agent = HierarchicalAgent.load(plain_agent_dir)
    n0 = agent.manager.n_mps
    assert agent.ddqn.n_actions == n0
    plain = PointMassRoadEnv()
    for ep in range(8):  # situation unchanged: no MP created, none even started
        m = run_episode(plain, agent, seed=20_000 + ep)
        assert not m["mps_started"] and not m["mps_added"]
    assert agent.manager.n_mps == n0 and agent.manager.chain.gathering is None
    crossing = PointMassRoadEnv(crossing_presence=1.0)  # the manager is not told
    for ep in range(15):
        run_episode(crossing, agent, seed=30_000 + ep)
        if agent.manager.n_mps > n0:
            break
    assert agent.manager.n_mps >= n0 + 1
    assert agent.ddqn.n_actions == agent.manager.n_mps
    new = agent.library[n0]
    assert new.created.kind == "novelty" and new.created.reason.startswith("novelty")
    # the new MP covers states with the crossing vehicle near, which the plain MPs do not
    S = new.positives.data
    assert new.classifier.predict(S).mean() > 0.9
    assert not any(agent.library[i].classifier.predict(S).mean() > 0.5 for i in range(n0))


def test_grow_before_create_gives_nearby_uncovered_states_to_the_novelty_mp():
    """Uncovered states that reach the goal within K become a novelty MP's positives when they lie within
    grow_radius of its positives (feature units), and only then."""
    for radius, expect_growth in ((1e6, True), (1e-6, False)):
        cfg = toy_config()
        mgr = MPManager(dataclasses.replace(cfg.manager, grow_radius=radius, grow_min_new=1), cfg.chain, seed=0)
        mgr.add_mp(fitted_option(mgr, -5, 35))  # the empty road, everywhere
        nov = mgr.chain.new_option(TerminationKind.COVERED, None, CreationInfo(0, 0, "test", "novelty"), mgr.fallback)
        nov.positives.add(road_traj(0.0, 10.0, n=100, vehicle=True).obs)
        mgr.chain.initialise(nov, None, 0)
        mgr.add_mp(nov)
        traj = road_traj(20.0, 30.0, n=60, vehicle=True)  # the vehicle, further along the road
        traj.goal[-1] = True
        before = len(nov.positives)
        grown = mgr._grow(traj, 0, 0)
        if expect_growth:
            assert set(grown) == {nov.id} and 0 < grown[nov.id] <= mgr.chain.config.k_steps
            assert len(nov.positives) == before + grown[nov.id]
        else:
            assert grown == {} and len(nov.positives) == before
