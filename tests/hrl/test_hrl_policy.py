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
