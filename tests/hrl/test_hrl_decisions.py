"""The deciders (hmp.hrl.deciders, issues 30 and 43) and the learning strategies (hmp.hrl.strategies)
against known answers: the paper's DDQN decision, critic-guided reuse (the fallback or an available MP,
whichever the fallback's critic values highest) and interruption with a margin."""

import dataclasses

import numpy as np
import pytest
from critic_helpers import values_by_hand

from hmp.agent_interface import run_episode
from hmp.hrl import FALLBACK, HierarchicalAgent, HierarchicalConfig
from hmp.hrl.agent_config import upgrade_saved_config
from hmp.hrl.deciders import Decision, DecisionView, make_decider
from hmp.options import PointMassRoadEnv


class KnownValues:
    """A decision view whose critic values each candidate as given."""

    def __init__(self, values: dict[int, float], seed: int = 0) -> None:
        self.known, self.rng = values, np.random.default_rng(seed)

    def values(self, obs, candidates):
        return np.array([self.known[c] for c in candidates])


def _critic(eps: float = 0.0, margin: float = 0.0, interrupt_margin=None):
    """A critic decider whose epsilon is ``eps`` on every decision."""
    config = HierarchicalConfig(decision={"kind": "critic", "margin": margin}, interrupt_margin=interrupt_margin)
    decider = make_decider(config, 8, None, None, 0)
    decider._eps = lambda n: eps
    return decider


def test_critic_decision_picks_the_candidate_the_critic_values_highest():
    obs = np.zeros(8, np.float32)
    avail = np.array([True, False, True])
    assert _critic().choose(KnownValues({FALLBACK: 1.0, 0: 3.0, 2: 2.0}), obs, avail, True) == 0  # eps 0: greedy
    assert _critic().choose(KnownValues({FALLBACK: 9.0, 0: 3.0, 2: 2.0}), obs, avail, False) == FALLBACK
    assert _critic().choose(KnownValues({FALLBACK: 1.0, 0: 3.0, 2: 5.0}), obs, avail, False) == 2
    assert _critic().choose(KnownValues({FALLBACK: 1.0}), obs, np.zeros(3, bool), True) is None  # nothing to decide
    # exploring (eps 1): a uniform draw over the fallback and the available MPs, never an unavailable one
    decider = _critic(eps=1.0)
    draws = [decider.choose(KnownValues({FALLBACK: 1.0, 0: 3.0, 2: 2.0}, seed=s), obs, avail, True) for s in range(300)]
    assert set(draws) == {FALLBACK, 0, 2}
    assert all(60 <= draws.count(c) <= 140 for c in (FALLBACK, 0, 2))
    assert decider.n_decisions == 300  # each exploring decision counts for the epsilon schedule


def test_with_a_decision_margin_an_mp_drives_only_where_it_beats_the_fallback_by_it():
    obs = np.zeros(8, np.float32)
    avail = np.array([True, True])

    def pick(values, margin, eps=0.0, seed=0):
        return _critic(eps, margin).choose(KnownValues(values, seed), obs, avail, eps > 0)

    assert pick({FALLBACK: 5.0, 0: 5.8, 1: 4.0}, 1.0) == FALLBACK  # 0.8 < 1
    assert pick({FALLBACK: 5.0, 0: 5.8, 1: 4.0}, 0.5) == 0
    assert pick({FALLBACK: 5.0, 0: 6.0, 1: 4.0}, 1.0) == FALLBACK  # a tie: the fallback
    # between MPs the margin changes nothing: the better of two that both clear it drives
    assert pick({FALLBACK: 5.0, 0: 6.5, 1: 7.0}, 1.0) == 1
    # exploring still draws the MPs uniformly: the margin is on the greedy choice only
    draws = [pick({FALLBACK: 9.0, 0: 3.0, 1: 2.0}, 5.0, eps=1.0, seed=s) for s in range(300)]
    assert set(draws) == {FALLBACK, 0, 1}


@pytest.mark.parametrize("bad, match", [
    ({"decision": {"kind": "critic", "margin": -0.1}}, "decision.margin must be"),
    ({"decision": {"kind": "critic", "margin": float("nan")}}, "decision.margin must be"),
    ({"decision": {"kind": "critic", "margin": float("inf")}}, "decision.margin must be"),
    ({"decision": {"kind": "ddqn", "margin": 1.0}}, r"unknown key\(s\) \['margin'\]"),
    ({"decision": "vote"}, "decision.kind must be one of"),
    # a mapping without kind is the DDQN decision's (issue 43), which has no margin
    ({"decision": {"margin": 1.0}}, r"decision \(ddqn\): unknown key\(s\) \['margin'\]")])
def test_decision_settings_are_validated(bad, match):
    with pytest.raises(ValueError, match=match):
        HierarchicalConfig(**bad)


def test_the_decision_is_a_tagged_mapping_and_the_earlier_spellings_still_load():
    """``decision: {kind: critic, margin: M}``; issue 30's ``decision: critic`` with ``decision_margin`` (a
    profile, a committed run's config) is the same setting, and a margin under the DDQN is refused as before."""
    tagged = HierarchicalConfig(decision={"kind": "critic", "margin": 0.5})
    defaults = {k: v for k, v in Decision("ddqn").items() if k != "kind"}  # the DDQN's epsilon and schedule
    assert tagged.decision == {"kind": "critic", **defaults, "margin": 0.5} and tagged.decision.settings.margin == 0.5
    assert HierarchicalConfig(**upgrade_saved_config({"decision": "critic", "decision_margin": 0.5})) == tagged
    assert HierarchicalConfig(**upgrade_saved_config({"decision": "critic", "decision_margin": 0.0})).decision == {
        "kind": "critic", **defaults, "margin": 0.0}
    assert HierarchicalConfig(**upgrade_saved_config({"decision": "ddqn", "decision_margin": 0.0})).decision == {
        "kind": "ddqn", **defaults}
    with pytest.raises(ValueError, match="margin"):
        HierarchicalConfig(**upgrade_saved_config({"decision": "ddqn", "decision_margin": 1.0}))
    with pytest.raises(TypeError, match="read-only"):
        tagged.decision["margin"] = 2.0


def test_a_running_mp_yields_only_to_a_candidate_better_by_the_margin():
    obs = np.zeros(8, np.float32)
    avail = np.array([True, True])
    values = KnownValues({0: 5.0, FALLBACK: 5.4, 1: 4.0})
    assert not _critic(interrupt_margin=0.5).should_yield(values, obs, 0, avail)  # 5.4 is within 0.5 of 5.0
    assert _critic(interrupt_margin=0.3).should_yield(values, obs, 0, avail)
    assert not _critic(interrupt_margin=0.0).should_yield(KnownValues({0: 5.0, FALLBACK: 1.0, 1: 5.0}), obs, 0, avail)
    assert not _critic().should_yield(values, obs, 0, avail)  # no margin: never


def test_candidate_values_are_the_fallback_critics_values_of_each_greedy_action(plain_agent_dir):
    agent = HierarchicalAgent.load(plain_agent_dir)
    obs, _ = PointMassRoadEnv().reset(seed=3)
    candidates = [FALLBACK, *range(len(agent.library))]
    by_hand = values_by_hand(agent, obs, candidates)
    np.testing.assert_allclose(DecisionView(agent.manager, agent.rng).values(obs, candidates), by_hand, rtol=1e-6)


def test_critic_decision_drives_episodes_with_the_fallback_where_mps_are_available(plain_agent_dir):
    """With decision="critic" the fallback may drive where an MP is available (the DDQN decision never
    lets it), every decision is the critic's argmax when greedy, and yielding ends MP runs unlabelled."""
    agent = HierarchicalAgent.load(plain_agent_dir)
    agent.config = dataclasses.replace(agent.config, decision="critic", interrupt_margin=0.0)
    assert agent.decider.kind == "critic" and agent.decider.ddqn is not None  # it took over the DDQN
    chosen = []
    inner = agent.decider.choose

    def recording(view, obs, avail, explore):
        idx = inner(view, obs, avail, explore)
        if idx is not None:
            cands = [FALLBACK, *(int(j) for j in np.flatnonzero(avail))]
            best = cands[int(np.argmax(values_by_hand(view, obs, cands)))]
            chosen.append((idx, best, bool(avail.any())))
        return idx

    agent.decider.choose = recording
    run_episode(PointMassRoadEnv(), agent, seed=5, explore=False)
    assert chosen and all(idx == best for idx, best, _ in chosen)  # greedy: always the argmax
    assert any(idx == FALLBACK for idx, _, avail in chosen if avail)  # the fallback chosen over available MPs
    with pytest.raises(ValueError, match="interrupt_margin"):
        HierarchicalConfig(interrupt_margin=-1.0)


def _learning_steps(agent, episodes: int = 3) -> list[dict]:
    env, steps = PointMassRoadEnv(), []
    for ep in range(episodes):
        obs, _ = env.reset(seed=40 + ep)
        while True:
            a = agent.act(obs, explore=True)
            nxt, r, term, trunc, info = env.step(a)
            steps.append(agent.observe(obs, a, r, nxt, term, trunc, info))
            obs = nxt
            if term or trunc:
                break
        agent.end_episode()
    return steps


def test_cloning_pulls_the_fallback_towards_the_mps_only_when_set(plain_agent_dir):
    """cloning_margin (issue 30, design 1): the fallback's updates carry a cloning term towards an MP (the
    share of the MP's batch it clones is in the step metrics) and its actor ends elsewhere than without it,
    on the same seeds; without the setting no update has the term."""
    import torch

    runs = {}
    for margin in (None, 0.0):
        agent = HierarchicalAgent.load(plain_agent_dir)
        agent.config = dataclasses.replace(agent.config, fallback_update_mode="always", cloning_margin=margin)
        steps = _learning_steps(agent)
        runs[margin] = (agent, [m["fallback_cloned_share"] for m in steps if "fallback_cloned_share" in m])
    assert runs[None][1] == []
    shares = runs[0.0][1]
    assert shares and max(shares) > 0.0 and all(0.0 <= s <= 1.0 for s in shares)
    actors = [runs[m][0].manager.fallback.actor.state_dict() for m in (None, 0.0)]
    assert not all(torch.equal(actors[0][k], actors[1][k]) for k in actors[0])
    with pytest.raises(ValueError, match="cloning_margin"):
        HierarchicalConfig(cloning_margin=-0.1)
    with pytest.raises(ValueError, match="cloning_weight"):
        HierarchicalConfig(cloning_weight=0.0)


def test_under_the_critic_decision_the_ddqn_takes_no_steps_and_the_agent_acts_as_if_it_did(plain_agent_dir):
    """decision="critic" never reads the DDQN, so it does not learn: the same seeds give the same actions
    with its updates forced back on (the DDQN decider's learn), and only then does its update counter move."""
    from hmp.hrl.deciders.ddqn_decider import DDQNDecider

    runs = []
    for forced in (False, True):
        agent = HierarchicalAgent.load(plain_agent_dir)
        agent.config = dataclasses.replace(agent.config, decision="critic")
        assert agent.decider.learn(agent.step + 1) == {}
        if forced:
            agent.decider.learn = lambda step, d=agent.decider: DDQNDecider.learn(d, step)
        agent.ddqn.config = dataclasses.replace(agent.ddqn.config, learning_starts=1)  # from its first transition
        before = agent.ddqn.n_updates
        steps = _learning_steps(agent)
        runs.append(([m["option"] for m in steps], agent.manager.fallback.act_batch(np.zeros((1, 8), np.float32)),
                     agent.ddqn.n_updates - before))
    assert runs[0][0] == runs[1][0] and np.array_equal(runs[0][1], runs[1][1])
    assert runs[0][2] == 0 and runs[1][2] > 0


def _actor_state(policy) -> dict:
    return {k: v.clone() for k, v in policy.actor.state_dict().items()}


def _same(a: dict, b: dict) -> bool:
    import torch

    return all(torch.equal(a[k], b[k]) for k in a)


def _staged_agent(directory, mp_fit: str) -> HierarchicalAgent:
    """The toy agent in stage "s0", its first MP created in "s0" and the others in "s1" (relabelled: the
    fixture sets no stage), with short fits."""
    agent = HierarchicalAgent.load(directory)
    agent.config = dataclasses.replace(agent.config, mp_fit=mp_fit, mp_fit_steps=20)
    assert len(agent.library) >= 2, "the toy agent needs two MPs"
    for j, option in enumerate(agent.library):
        option.created = dataclasses.replace(option.created, stage="s0" if j == 0 else "s1")
    agent.set_stage("s0")  # from no stage: nothing ends
    return agent


def test_awr_fits_the_ended_stages_mps_at_the_stage_change_and_freezes_them(plain_agent_dir, tmp_path):
    """mp_fit="awr" (issue 30, design 2): set_stage("s1") fits exactly the MP created in "s0" (an mp_fitted
    event), the same in an agent resumed from a checkpoint; then in learning episodes that MP takes no
    steps while the fallback and the MP of the current stage still learn. Setting the same stage again fits
    nothing."""
    agent = _staged_agent(plain_agent_dir, "awr")
    assert all(len(o.buffer) >= o.policy.config.batch_size for o in agent.library)
    agent.save_checkpoint(tmp_path / "ckpt")
    resumed = HierarchicalAgent.load(tmp_path / "ckpt")
    resumed.config = agent.config
    before = [_actor_state(o.policy) for o in agent.library]
    n_events = len(agent.manager.events)
    agent.set_stage("s1")
    fitted = agent.manager.events[n_events:]
    assert [(e["event"], e["mp"], e["stage"], e["fit_steps"]) for e in fitted] == [
        ("mp_fitted", agent.library[0].id, "s0", 20)]
    assert fitted[0]["mean_weight"] > 0 and agent.manager.stage == "s1"
    assert not _same(before[0], _actor_state(agent.library[0].policy))
    assert all(_same(before[j], _actor_state(o.policy)) for j, o in enumerate(agent.library) if j > 0)
    resumed.set_stage("s1")
    assert _same(_actor_state(agent.library[0].policy), _actor_state(resumed.library[0].policy))
    agent.set_stage("s1")
    assert len(agent.manager.events) == n_events + 1

    frozen, current = agent.library[0].policy, agent.library[1].policy
    frozen_state, frozen_updates, current_updates = _actor_state(frozen), frozen.n_updates, current.n_updates
    fallback_state, frozen_memory = _actor_state(agent.manager.fallback), len(agent.library[0].buffer)
    agent.config = dataclasses.replace(agent.config, fallback_update_mode="always")  # the toy route is covered
    _learning_steps(agent)
    assert _same(frozen_state, _actor_state(frozen)) and frozen.n_updates == frozen_updates
    assert len(agent.library[0].buffer) > frozen_memory  # it still receives transitions
    assert current.n_updates > current_updates
    assert not _same(fallback_state, _actor_state(agent.manager.fallback))


def test_by_default_a_stage_change_fits_nothing_and_every_mp_keeps_learning(plain_agent_dir):
    agent = _staged_agent(plain_agent_dir, "none")
    before = [_actor_state(o.policy) for o in agent.library]
    n_events = len(agent.manager.events)
    agent.set_stage("s1")
    assert len(agent.manager.events) == n_events
    assert all(_same(before[j], _actor_state(o.policy)) for j, o in enumerate(agent.library))
    updates = agent.library[0].policy.n_updates
    _learning_steps(agent)
    assert agent.library[0].policy.n_updates > updates  # an MP of the ended stage learns on


def test_an_agent_without_replay_memories_changes_stage_with_awr_and_fits_nothing(plain_agent_dir, tmp_path):
    """An acting-only agent (saved without memories, as a policy artefact holds none) survives a stage change
    under mp_fit="awr": an MP with less than a batch in memory is not fitted."""
    _staged_agent(plain_agent_dir, "awr").save(tmp_path / "acting", include_buffers=False)
    agent = HierarchicalAgent.load(tmp_path / "acting")
    assert agent.config.mp_fit == "awr" and agent.manager.stage == "s0"
    assert all(len(o.buffer) == 0 for o in agent.library)
    before = [_actor_state(o.policy) for o in agent.library]
    n_events = len(agent.manager.events)
    agent.set_stage("s1")
    assert len(agent.manager.events) == n_events and agent.manager.stage == "s1"
    assert all(_same(before[j], _actor_state(o.policy)) for j, o in enumerate(agent.library))


@pytest.mark.parametrize("bad, match", [
    ({"mp_fit": "bc"}, "mp_fit must be"), ({"mp_fit_beta": 0.0}, "mp_fit_beta"), ({"mp_fit_steps": 0}, "mp_fit_steps"),
    ({"mp_fit_steps": 2.5}, "mp_fit_steps"), ({"mp_fit_steps": True}, "mp_fit_steps"),
    ({"mp_fit_max_weight": 0.5}, "mp_fit_max_weight"), ({"mp_fit_beta": float("nan")}, "mp_fit_beta")])
def test_mp_fit_settings_are_validated(bad, match):
    with pytest.raises(ValueError, match=match):
        HierarchicalConfig(**bad)
