import dataclasses

import numpy as np
import pytest

from hmp.agent_interface import run_episode
from hmp.hrl import FALLBACK, HierarchicalAgent, HierarchicalConfig
from hmp.hrl.quick import toy_config
from hmp.options import PointMassRoadEnv


def test_interface_and_shapes():
    env = PointMassRoadEnv()
    agent = HierarchicalAgent.from_env(env, toy_config(), seed=0)
    obs, _ = env.reset(seed=0)
    a = agent.act(obs)
    assert a.shape == (1,) and a.dtype == np.float32 and -1 <= a[0] <= 1
    m = agent.metrics()
    assert {"n_mps", "current_mp", "mps_used", "chain_complete", "ddqn_actions"} <= set(m)
    assert m["current_mp"] == -1 and m["current_mp_name"] == "fallback"
    nxt, r, term, trunc, info = env.step(a)
    assert agent.observe(obs, a, r, nxt, term, trunc, info) == {"option": FALLBACK}  # who drove; no update yet
    assert agent.step == 1
    ep = agent.end_episode()  # stopped early: closed as truncated
    assert ep["epoch"] == 0 and agent.epoch == 1
    agent.end_episode()  # twice is safe


def test_smdp_transitions_discount_by_gamma_k(plain_agent_dir):
    agent = HierarchicalAgent.load(plain_agent_dir)
    buf = agent.decider.buffer
    n_before = len(buf)
    env = PointMassRoadEnv()
    obs, _ = env.reset(seed=5)
    runs, cur = [], None  # (option index, rewards) per MP run, from the outside
    while True:
        a = agent.act(obs)
        if agent._k == 0:  # a new run started at this step
            cur = [agent.running, []]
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
    """The agent's seed alone sets what it does: two agents of one seed drive the same episodes (the same
    env seeds) to the same returns, and an agent of another seed to other ones."""
    def returns(seed, episodes=5):
        env = PointMassRoadEnv()
        agent = HierarchicalAgent.from_env(env, toy_config(), seed=seed)
        return [run_episode(env, agent, seed=ep)["return"] for ep in range(episodes)]

    same = returns(3)
    assert same == returns(3)
    other = returns(4, episodes=3)  # seed 4's fifth episode creates an MP: seconds more, and no more contrast
    assert all(a != b for a, b in zip(other, same))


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


def test_each_learner_learns_on_its_own_schedule(plain_agent_dir):
    """LearnSchedule: the fallback's, the MPs' and the DDQN's updates fall only on env steps that are
    multiples of their own ``train_every_steps``, ``gradient_steps`` of them on each such step."""
    from hmp.rl import LearnSchedule

    def update_steps(fallback, mps, ddqn):
        agent = HierarchicalAgent.load(plain_agent_dir)
        agent.config = dataclasses.replace(agent.config, fallback_update_mode="always", fallback_schedule=fallback,
                                           mp_schedule=mps, decision=agent.config.decision.replaced({"schedule": ddqn}))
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

    every = update_steps(LearnSchedule(1), LearnSchedule(1), LearnSchedule(1))
    assert every["mps"] and every["ddqn"] and any(s % 2 for s in every["fallback"])
    own = update_steps(LearnSchedule(1, 2), LearnSchedule(2), LearnSchedule(3, 0))
    assert own["mps"] and all(s % 2 == 0 for s in own["mps"])
    assert own["ddqn"] == []  # gradient_steps=0: the DDQN is frozen
    assert any(s % 2 for s in own["fallback"])
    fb = own["fallback"]
    assert all(fb.count(s) == 2 for s in fb)  # two gradient steps on each step it learns
    for bad in (0, "fast", True):
        with pytest.raises(ValueError, match="LearnSchedule.train_every_steps must be an integer >= 1"):
            LearnSchedule(train_every_steps=bad)
    with pytest.raises(ValueError, match="LearnSchedule.gradient_steps must be an integer >= 0"):
        LearnSchedule(gradient_steps=-1)


def test_a_saved_config_of_an_earlier_version_loads_and_a_removed_variant_is_refused():
    """upgrade_saved_config: old timing fields become the schedules; a removed variant's field at its
    "not used" value is dropped, at any other value refused with the commit that runs it."""
    from hmp.config import config_from_dict, config_to_dict
    from hmp.hrl.agent_config import VARIANTS_COMMIT, upgrade_saved_config
    from hmp.rl import LearnSchedule

    old = config_to_dict(HierarchicalConfig())
    for name in ("fallback_schedule", "mp_schedule"):
        del old[name]
    old["decision"] = "ddqn"  # the spelling before issue 43
    old.update(update_every_steps=4, mp_updates_per_step=2, interrupt_outside_own=False, mp_learning="always",
               critic_next_action="fallback", mp_update_every_steps=None, share_transitions=True)
    old["chain"]["initiation"] = "one_class"
    cfg = config_from_dict(HierarchicalConfig, upgrade_saved_config(old), "config")
    assert cfg.fallback_schedule == LearnSchedule(4, 1) and cfg.decision.settings.schedule == LearnSchedule(4, 1)
    assert cfg.mp_schedule == LearnSchedule(4, 2)
    for key, value, where in [("interrupt_outside_own", True, "config"), ("mp_learning", "own_stage", "config"),
                              ("initiation", "two_class", "config.chain")]:
        bad = dict(old)
        if where == "config":
            bad[key] = value
        else:
            part = where.split(".")[1]
            bad[part] = {**old[part], key: value}
        with pytest.raises(ValueError, match=rf"^{where}\.{key} = .*commit {VARIANTS_COMMIT}"):
            upgrade_saved_config(bad)


def test_a_schedule_in_the_spelling_before_issue_43_loads():
    """A saved schedule's or a profile's ``every_steps`` (the MP agent's name before issue 43) is
    ``train_every_steps``; both names with different values are refused in one line naming the schedule."""
    from hmp.config import config_from_dict, config_to_dict
    from hmp.hrl.agent_config import upgrade_saved_config
    from hmp.rl import LearnSchedule

    old = config_to_dict(HierarchicalConfig())
    old["decision"] = "ddqn"
    for name in ("fallback_schedule", "mp_schedule", "ddqn_schedule"):
        old[name] = {"every_steps": 4, "gradient_steps": 2 if name == "mp_schedule" else 1}
    cfg = config_from_dict(HierarchicalConfig, upgrade_saved_config(old), "config")
    assert cfg.fallback_schedule == cfg.decision.settings.schedule == LearnSchedule(train_every_steps=4, gradient_steps=1)
    assert cfg.mp_schedule == LearnSchedule(train_every_steps=4, gradient_steps=2)
    assert old["mp_schedule"] == {"every_steps": 4, "gradient_steps": 2}  # the saved dict is not changed
    assert upgrade_saved_config({"mp_schedule": {"every_steps": 3}}, "mps") == {"mp_schedule": {"train_every_steps": 3}}
    with pytest.raises(ValueError, match=r"^mps\.mp_schedule: every_steps = 3 and train_every_steps = 5: one setting "
                                         r"under its old and its new name; keep train_every_steps$"):
        upgrade_saved_config({"mp_schedule": {"every_steps": 3, "train_every_steps": 5}}, "mps")


def test_the_decision_layers_exploration_and_schedule_before_issue_43_are_the_deciders_settings():
    """``upper_epsilon``, ``upper_epsilon_after_new_mp`` and ``ddqn_schedule`` (the agent's fields before issue 43)
    are the decision's ``epsilon``, ``epsilon_after_new_mp`` and ``schedule``, whatever its kind; the decider
    runs on them; both spellings with different values are refused."""
    from hmp.config import config_from_dict, config_replace, config_to_dict
    from hmp.hrl.agent_config import upgrade_saved_config
    from hmp.rl import EpsilonConfig, LearnSchedule

    old = config_to_dict(HierarchicalConfig())
    old["decision"] = "critic"
    old.update(upper_epsilon={"kind": "linear", "start": 0.7, "end": 0.1, "duration": 300},
               upper_epsilon_after_new_mp={"kind": "linear", "start": 0.0, "end": 0.0, "duration": 1},
               ddqn_schedule={"every_steps": 2, "gradient_steps": 3})
    cfg = config_from_dict(HierarchicalConfig, upgrade_saved_config(old), "config")
    settings = cfg.decision.settings
    assert cfg.decision.kind == "critic" and settings.margin == 0.0
    assert settings.epsilon == EpsilonConfig("linear", 0.7, 0.1, 300) and settings.schedule == LearnSchedule(2, 3)
    agent = HierarchicalAgent(8, config=cfg)
    assert agent.decider.schedule == LearnSchedule(2, 3) and agent.decider.epsilon() == 0.7
    # a profile's override in the old spelling changes only what it names, in the decision of its kind
    profile_cfg = config_replace(cfg, upgrade_saved_config({"ddqn_schedule": {"gradient_steps": 1}}, "mps"), "mps")
    assert profile_cfg.decision.kind == "critic" and profile_cfg.decision.settings.schedule == LearnSchedule(2, 1)
    assert profile_cfg.decision.settings.epsilon == settings.epsilon
    other = config_replace(cfg, {"decision": {"kind": "ddqn"}}, "mps")  # another kind: that kind's defaults
    assert other.decision.kind == "ddqn" and other.decision.settings.schedule == LearnSchedule()
    with pytest.raises(ValueError, match=r"^mps: ddqn_schedule = \{'train_every_steps': 2\} and decision.schedule = "
                                         r"\{'train_every_steps': 4\}: one setting under its old and its new name; "
                                         r"keep decision.schedule$"):
        upgrade_saved_config({"ddqn_schedule": {"train_every_steps": 2},
                              "decision": {"schedule": {"train_every_steps": 4}}}, "mps")
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['epsilons'\]"):
        config_replace(cfg, {"decision": {"epsilons": {}}}, "mps")


def test_a_deep_copy_tells_its_own_decider_of_the_mps_its_manager_adds(plain_agent_dir):
    """Probes and greedy evaluations act on a deep copy of the agent: its manager's listener must be the
    copy's decider, not the original's (else a copy that learnt would grow the original's DDQN)."""
    import copy

    agent = HierarchicalAgent.load(plain_agent_dir)
    twin = copy.deepcopy(agent)
    assert twin.manager.on_mp_added.__self__ is twin.decider is not agent.decider
    n = agent.ddqn.n_actions
    twin.manager.on_mp_added(n + 1)
    assert twin.ddqn.n_actions == n + 1 and agent.ddqn.n_actions == n
