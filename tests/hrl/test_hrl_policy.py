"""The MP agent's policy artefact (hmp.hrl.policy): chain MPs and a novelty MP, their classifiers, the DDQN
and the fallback; the rebuilt agent acts greedily as the trained one, MP for MP, and holds no memories."""

import numpy as np
import pytest
import torch

from hmp.agent_interface import run_episode
from hmp.hrl import HierarchicalAgent
from hmp.hrl.policy import load_mp_policy, read_mp_policy_meta, save_mp_policy
from hmp.options import PointMassRoadEnv
from hmp.rl.weights import load_weights


# one worker under pytest-xdist (make test): the module-scoped fixture `agent` is built once, not on each
pytestmark = pytest.mark.xdist_group("test_hrl_policy")


@pytest.fixture(scope="module")
def agent(plain_agent_dir) -> HierarchicalAgent:
    """The toy chain agent after a crossing vehicle made it add a novelty MP (read-only here)."""
    torch.manual_seed(0)
    agent = HierarchicalAgent.load(plain_agent_dir)
    n0 = agent.manager.n_mps
    crossing = PointMassRoadEnv(crossing_presence=1.0)
    for ep in range(15):
        run_episode(crossing, agent, seed=30_000 + ep)
        if agent.manager.n_mps > n0:
            break
    assert agent.manager.n_mps > n0 and {o.created.kind for o in agent.library} == {"chain", "novelty"}
    return agent


def test_the_rebuilt_agent_acts_as_the_trained_one(agent, tmp_path):
    summary = save_mp_policy(agent, tmp_path)
    assert summary == {"n_mps": agent.manager.n_mps, "ddqn_actions": agent.ddqn.n_actions}
    w = load_weights(tmp_path / "actors.pt")
    assert set(w) == {"fallback", "ddqn", *(f"mp_{o.id}" for o in agent.library)}
    assert set(w["ddqn"]) == set(agent.ddqn.q_net.state_dict())  # online net only: no target, no optimiser
    rebuilt = load_mp_policy(tmp_path)
    assert not any(len(o.buffer) for o in rebuilt.library) and len(rebuilt.manager.fallback_buffer) == 0
    assert [o.describe_termination() for o in rebuilt.library] == [o.describe_termination() for o in agent.library]
    used, steps = set(), 0
    for env, seed in ((PointMassRoadEnv(), 1), (PointMassRoadEnv(crossing_presence=1.0), 2),
                      (PointMassRoadEnv(crossing_presence=1.0), 3)):
        obs, _ = env.reset(seed=seed)
        while True:
            a = agent.act(obs, explore=False)
            assert np.array_equal(a, rebuilt.act(obs, explore=False))
            assert agent.metrics()["current_mp"] == rebuilt.metrics()["current_mp"]
            used.add(agent.metrics()["current_mp"])
            obs, _, term, trunc, _ = env.step(a)
            steps += 1
            if term or trunc:
                break
        assert agent.end_episode()["mps_used"] == rebuilt.end_episode()["mps_used"]
    assert steps > 100 and len(used - {-1}) >= 2  # several MPs drove, not only the fallback


def test_the_policy_keeps_the_library_table_as_it_was(agent, tmp_path):
    save_mp_policy(agent, tmp_path)
    meta = read_mp_policy_meta(tmp_path)
    assert meta["library_table"] == agent.library.table()
    rows = agent.library.describe()
    assert [r["id"] for r in meta["library_rows"]] == [r["id"] for r in rows]
    assert all(str(a[k]) == str(b[k]) for a, b in zip(meta["library_rows"], rows) for k in b)


def test_an_agent_that_acts_on_its_critic_keeps_it_in_the_policy(plain_agent_dir, tmp_path):
    """With the critic-guided decision (or yielding by a margin) acting reads the fallback's critic: the
    artefact carries it, the rebuilt agent values and picks the candidates as the trained one, and an
    artefact of such an agent without it (hmp before the fix) is refused rather than choosing by an
    untrained critic."""
    import dataclasses

    from hmp.hrl import FALLBACK
    from hmp.hrl.deciders import DecisionView
    from hmp.rl.weights import WeightsError, save_weights

    trained = HierarchicalAgent.load(plain_agent_dir)
    trained.config = dataclasses.replace(trained.config, decision="critic")
    save_mp_policy(trained, tmp_path)
    w = load_weights(tmp_path / "actors.pt")
    assert set(w["fallback_critic"]) == set(trained.manager.fallback.critic.state_dict())
    rebuilt = load_mp_policy(tmp_path)
    candidates = [FALLBACK, *range(len(trained.library))]
    env = PointMassRoadEnv()
    obs, _ = env.reset(seed=4)
    steps = 0
    while True:
        np.testing.assert_array_equal(DecisionView(rebuilt.manager, rebuilt.rng).values(obs, candidates),
                                      DecisionView(trained.manager, trained.rng).values(obs, candidates))
        a = trained.act(obs, explore=False)
        assert np.array_equal(a, rebuilt.act(obs, explore=False))
        obs, _, term, trunc, _ = env.step(a)
        steps += 1
        if term or trunc:
            break
    assert steps > 20
    del w["fallback_critic"]
    save_weights(w, tmp_path / "actors.pt")
    with pytest.raises(WeightsError, match="no fallback critic.*hmp policy export RUN"):
        load_mp_policy(tmp_path)


def test_an_agent_that_never_reads_its_critic_leaves_it_out(agent, tmp_path):
    """The paper's DDQN decision: the artefact is what it was (no critic), and loads as before."""
    save_mp_policy(agent, tmp_path)
    assert "fallback_critic" not in load_weights(tmp_path / "actors.pt")
    load_mp_policy(tmp_path)
