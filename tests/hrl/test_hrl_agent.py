import numpy as np

from hmp.hrl import FALLBACK, Agent, HierarchicalAgent, run_episode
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
