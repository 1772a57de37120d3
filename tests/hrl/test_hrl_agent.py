import dataclasses

import numpy as np
import pytest

from hmp.agent_interface import Agent, run_episode
from hmp.hrl import FALLBACK, HierarchicalAgent, HierarchicalConfig
from hmp.hrl.quick import toy_config
from hmp.options import PointMassRoadEnv


def test_interface_and_shapes():
    env = PointMassRoadEnv()
    agent = HierarchicalAgent.from_env(env, toy_config(), seed=0)
    assert isinstance(agent, Agent)
    obs, _ = env.reset(seed=0)
    a = agent.act(obs)
    assert a.shape == (1,) and a.dtype == np.float32 and -1 <= a[0] <= 1
    m = agent.metrics()
    assert {"n_mps", "current_mp", "mps_used", "chain_complete", "ddqn_actions"} <= set(m)
    assert m["current_mp"] == -1 and m["current_mp_name"] == "fallback"
    nxt, r, term, trunc, info = env.step(a)
    assert isinstance(agent.observe(obs, a, r, nxt, term, trunc, info), dict)
    ep = agent.end_episode()  # stopped early: closed as truncated
    assert ep["epoch"] == 0 and agent.epoch == 1
    agent.end_episode()  # twice is safe


def test_smdp_transitions_discount_by_gamma_k(plain_agent_dir):
    agent = HierarchicalAgent.load(plain_agent_dir)
    buf = agent.manager.upper_buffer
    n_before = len(buf)
    env = PointMassRoadEnv()
    obs, _ = env.reset(seed=5)
    runs, cur = [], None  # (option index, rewards) per MP run, from the outside
    while True:
        a = agent.act(obs)
        if agent._k == 0:  # a new run started at this step
            cur = [agent._cur, []]
            runs.append(cur)
        nxt, r, term, trunc, info = env.step(a)
        cur[1].append(r)
        agent.observe(obs, a, r, nxt, term, trunc, info)
        obs = nxt
        if term or trunc:
            break
    agent.end_episode()
    mp_runs = [run for run in runs if run[0] != FALLBACK]
    rows = buf.ordered()
    new = slice(n_before, len(buf))
    assert len(buf) - n_before == len(mp_runs) >= 1
    g = agent.gamma
    for (idx, rewards), action, k, R in zip(mp_runs, rows.action[new], rows.k[new], rows.reward[new]):
        assert action == idx and k == len(rewards)
        np.testing.assert_allclose(R, sum(g**i * x for i, x in enumerate(rewards)), rtol=1e-5)
    if runs[-1][0] != FALLBACK and term:  # an MP ran when the episode terminated: no bootstrap
        assert rows.terminated[new][-1]
    assert not rows.terminated[new][:-1].any()


def test_evaluation_without_observe_learns_nothing(plain_agent_dir):
    agent = HierarchicalAgent.load(plain_agent_dir)
    steps, n_updates = agent.step, agent.library[0].policy.n_updates
    m = run_episode(PointMassRoadEnv(), agent, explore=False, learn=False, seed=1)
    assert m["goal"] and m["mps_used"]
    assert agent.step == steps and agent.library[0].policy.n_updates == n_updates


def test_same_seed_same_trajectory():
    def returns(seed):
        env = PointMassRoadEnv()
        agent = HierarchicalAgent.from_env(env, toy_config(), seed=seed)
        return [run_episode(env, agent, seed=ep)["return"] for ep in range(5)]

    assert returns(3) == returns(3)


def test_mp_replay_fallback_makes_the_mps_sample_the_fallbacks_memory(plain_agent_dir):
    import dataclasses

    def samples(mp_replay):
        agent = HierarchicalAgent.load(plain_agent_dir)
        agent.config = dataclasses.replace(agent.config, mp_replay=mp_replay)
        counts = {"fallback": 0, "own": 0}

        def counting(buf, key):
            sample = buf.sample

            def wrapped(n):
                counts[key] += 1
                return sample(n)
            buf.sample = wrapped

        counting(agent.manager.fallback_buffer, "fallback")
        for o in agent.library:
            counting(o.buffer, "own")
        updates = sum(o.policy.n_updates for o in agent.library)
        run_episode(PointMassRoadEnv(), agent, seed=3)
        return counts, sum(o.policy.n_updates for o in agent.library) - updates

    own, own_updates = samples("own")
    fb, fb_updates = samples("fallback")
    assert own["own"] == own_updates > 0  # each MP update draws one batch from the MP's memory
    assert fb["own"] == 0 and fb_updates > 0  # ... or from the fallback's
    assert fb["fallback"] >= fb_updates  # the fallback's own updates come on top


def test_mp_replay_must_be_own_or_fallback():
    with pytest.raises(ValueError, match="mp_replay"):
        HierarchicalConfig(mp_replay="shared")


def test_mp_critic_fallback_trains_the_mp_actors_on_the_fallbacks_critic_only(plain_agent_dir):
    import dataclasses

    import torch

    agent = HierarchicalAgent.load(plain_agent_dir)
    agent.config = dataclasses.replace(agent.config, mp_critic="fallback")
    critics = [[p.clone() for p in o.policy.critic.parameters()] for o in agent.library]
    actors = [[p.clone() for p in o.policy.actor.parameters()] for o in agent.library]
    updates = sum(o.policy.n_updates for o in agent.library)
    run_episode(PointMassRoadEnv(), agent, seed=3)
    assert sum(o.policy.n_updates for o in agent.library) > updates
    for o, c, a in zip(agent.library, critics, actors):
        assert all(torch.equal(x, y) for x, y in zip(c, o.policy.critic.parameters()))  # own critic idle
    assert any(not all(torch.equal(x, y) for x, y in zip(a, o.policy.actor.parameters()))
               for o, a in zip(agent.library, actors))
    with pytest.raises(ValueError, match="mp_critic"):
        HierarchicalConfig(mp_critic="shared")


def test_critic_next_action_hierarchy_bootstraps_from_the_driver_at_s_next(plain_agent_dir, tmp_path):
    """critic_next_action="hierarchy": each stored transition keeps who drives at its s' (the running MP
    while it goes on), and the fallback's critic targets use that driver's target actor."""
    def run(mode):
        agent = HierarchicalAgent.load(plain_agent_dir)
        agent.config = dataclasses.replace(agent.config, critic_next_action=mode, fallback_update_mode="always")
        calls = [0]
        for o in agent.library:
            target_action = o.policy.target_action

            def counted(x, f=target_action):
                calls[0] += 1
                return f(x)
            o.policy.target_action = counted
        env, expected = PointMassRoadEnv(), []
        obs, _ = env.reset(seed=3)
        while True:
            a = agent.act(obs)
            row, cur = agent.manager.fallback_buffer.pos, agent._cur
            nxt, r, term, trunc, info = env.step(a)
            agent.observe(obs, a, r, nxt, term, trunc, info)
            if agent._cur is not None and not (term or trunc):  # the run goes on: its driver drives at s'
                expected.append((row, cur))
            obs = nxt
            if term or trunc:
                break
        agent.end_episode()
        return agent, expected, calls[0]

    agent, expected, calls = run("hierarchy")
    rows, drivers = np.array([e[0] for e in expected]), np.array([e[1] for e in expected])
    np.testing.assert_array_equal(agent.fallback_next_driver[rows], drivers)
    assert (drivers != FALLBACK).any() and calls > 0  # MPs drove, and their target actors gave a'
    agent.save(tmp_path / "h", include_buffers=True)
    again = HierarchicalAgent.load(tmp_path / "h")
    n = len(agent.manager.fallback_buffer)
    np.testing.assert_array_equal(again.fallback_next_driver[:n], agent.fallback_next_driver[:n])
    np.save(tmp_path / "h" / "fallback_next_driver.npy", np.full(n, 99))  # an MP that does not exist
    with pytest.raises(ValueError, match="fallback_next_driver"):
        HierarchicalAgent.load(tmp_path / "h")

    plain, _, calls = run("fallback")
    assert calls == 0 and plain.fallback_next_driver is None  # the default keeps no drivers
    with pytest.raises(ValueError, match="critic_next_action"):
        HierarchicalConfig(critic_next_action="mp")


def test_mp_learning_freezes_mps_outside_their_own_stage_or_once_trained(plain_agent_dir):
    from hmp.options.option import Phase

    def updated(rule, stage=None, trained=()):
        """Which MPs' policies took gradient steps in one learning episode under ``rule``."""
        agent = HierarchicalAgent.load(plain_agent_dir)
        agent.config = dataclasses.replace(agent.config, mp_learning=rule)
        for j, o in enumerate(agent.library):
            o.created = dataclasses.replace(o.created, stage=f"stage{j}")
            o.phase = Phase.TRAINED if j in trained else Phase.TRAINING
        if stage is not None:
            agent.set_stage(stage)
        before = [o.policy.n_updates for o in agent.library]
        run_episode(PointMassRoadEnv(), agent, seed=3)
        return {j for j, (o, n) in enumerate(zip(agent.library, before)) if o.policy.n_updates > n}

    always = updated("always", stage="elsewhere")
    assert len(always) >= 2  # the episode trains more than one MP when nothing is frozen
    j = min(always)
    assert updated("own_stage", stage="elsewhere") == set()  # no MP was created in this stage
    assert updated("own_stage", stage=f"stage{j}") == {j}  # only the one made in it learns
    frozen = updated("until_trained", trained=always - {j})
    assert j in frozen and not frozen & (always - {j})  # TRAINED MPs are frozen, the TRAINING one learns
    with pytest.raises(ValueError, match="mp_learning"):
        HierarchicalConfig(mp_learning="sometimes")


def test_interrupt_outside_own_hands_over_only_where_another_mp_covers(plain_agent_dir):
    agent = HierarchicalAgent.load(plain_agent_dir)
    n = len(agent.library)
    assert n >= 2 and agent.library[0].termination.value == "goal"  # MP 0 ends only at the goal
    agent._cur, agent._k = 0, 0
    s = np.zeros(agent.obs_dim, dtype=np.float32)

    def reason(own: bool, other: bool, handover: bool):
        inside = np.array([own, other] + [False] * (n - 2))
        agent._evaluate = lambda obs: (inside, inside.copy(), bool(inside.any()))
        agent.config = dataclasses.replace(agent.config, interrupt_outside_own=handover)
        return agent._end_reason(s, goal=False, done=False)

    assert reason(own=False, other=True, handover=True) == "handover"  # left its set, another MP is there
    assert reason(own=False, other=True, handover=False) is None  # off: it drives on (the default)
    assert reason(own=True, other=True, handover=True) is None  # still inside its own set
    assert reason(own=False, other=False, handover=True) == "novel"  # nobody covers it: the fallback's


def test_newest_mp_exploration_tries_the_new_mps_and_leaves_the_others_greedy(plain_agent_dir, tmp_path):
    """new_mp_exploration="newest": after a new MP the raised epsilon goes to it where it is available,
    and the DDQN's other choices stay at the base epsilon; "uniform" (the default) draws among all, and
    draws no extra random number, so runs at the default are unchanged."""
    agent = HierarchicalAgent.load(plain_agent_dir)
    n = len(agent.library)
    assert n >= 2 and agent.ddqn is not None
    s = np.zeros(agent.obs_dim, dtype=np.float32)
    avail = np.ones(n, dtype=bool)
    agent._evaluate = lambda obs: (avail, avail.copy(), True)
    greedy = agent.ddqn.act(s, avail, 0.0)
    new = (greedy + 1) % n  # a newly added MP that the DDQN does not prefer

    def picks(mode: str, draws: int = 2000) -> np.ndarray:
        agent.config = dataclasses.replace(agent.config, new_mp_exploration=mode)
        agent.n_decisions = 10_000  # the base epsilon is at its floor (0.05)
        agent.decisions_at_new_mp, agent.newest_mps = agent.n_decisions, [new]
        agent.rng = np.random.default_rng(0)
        counts = np.zeros(n, dtype=int)
        for _ in range(draws):
            agent.decisions_at_new_mp = agent.n_decisions  # keep the new MP's epsilon at its start (0.5)
            agent._decide(s, explore=True)
            counts[agent._cur] += 1
        return counts / draws

    newest, uniform = picks("newest"), picks("uniform")
    others = np.ones(n, dtype=bool)
    others[[greedy, new]] = False
    assert 0.46 <= newest[new] <= 0.58  # 0.5 to the new MP, plus its share of the base epsilon
    assert newest[others].sum() <= 0.06  # the working MPs' choices are not re-randomised
    assert newest[greedy] >= 0.4
    assert abs(uniform[new] - 0.5 / n) <= 0.04  # uniform: the raised 0.5 is spread over all n MPs
    assert agent.new_mp_epsilon() == 0.0  # "uniform" has no newest-MP share
    # the default draws exactly what it drew before the option existed: one decision, same rng use
    agent.rng, agent.newest_mps = np.random.default_rng(1), [new]
    agent._decide(s, explore=True)
    after_with = agent.rng.bit_generator.state
    agent.rng, agent.newest_mps = np.random.default_rng(1), []
    agent._decide(s, explore=True)
    assert agent.rng.bit_generator.state == after_with
    agent.config = dataclasses.replace(agent.config, new_mp_exploration="newest")
    agent._decide(s, explore=False)
    assert agent._cur == greedy  # greedy acting never explores
    agent.newest_mps = [new]
    agent.save_checkpoint(tmp_path / "ckpt")
    assert HierarchicalAgent.load(tmp_path / "ckpt").newest_mps == [new]  # a resumed run keeps trying them
    with pytest.raises(ValueError, match="new_mp_exploration"):
        HierarchicalConfig(new_mp_exploration="all")


def test_mps_and_ddqn_learn_at_their_own_rates_when_set(plain_agent_dir):
    """mp_update_every_steps / ddqn_update_every_steps: the MPs' and the DDQN's updates fall only on env
    steps that are multiples of their own rates, the fallback's on those of update_every_steps."""
    def update_steps(**rates):
        agent = HierarchicalAgent.load(plain_agent_dir)
        agent.config = dataclasses.replace(agent.config, fallback_update_mode="always", **rates)
        agent.ddqn.config = dataclasses.replace(agent.ddqn.config, learning_starts=1)  # the toy has few decisions
        steps = {"fallback": [], "mps": [], "ddqn": []}

        def recording(learner, key, method):
            inner = getattr(learner, method)

            def wrapper(*args, **kwargs):
                steps[key].append(agent.step)
                return inner(*args, **kwargs)
            setattr(learner, method, wrapper)

        recording(agent.manager.fallback, "fallback", "update")
        recording(agent.ddqn, "ddqn", "update")
        for o in agent.library:
            recording(o.policy, "mps", "update")
        for seed in (3, 4):
            run_episode(PointMassRoadEnv(), agent, seed=seed)
        return steps

    every = update_steps(update_every_steps=1)
    assert every["mps"] and every["ddqn"] and any(s % 2 for s in every["fallback"])
    own = update_steps(update_every_steps=1, mp_update_every_steps=2, ddqn_update_every_steps=3)
    assert own["mps"] and all(s % 2 == 0 for s in own["mps"])
    assert own["ddqn"] and all(s % 3 == 0 for s in own["ddqn"])
    assert any(s % 2 for s in own["fallback"]) and any(s % 3 for s in own["fallback"])  # the fallback's rate: 1
    for bad in (0, "fast"):
        with pytest.raises(ValueError, match="mp_update_every_steps must be >= 1"):
            HierarchicalConfig(mp_update_every_steps=bad)
