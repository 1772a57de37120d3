"""A toy agent trained on the plain point-mass road until its skill chain is complete (shared, read-only:
tests that change it work on a save/load copy)."""

import pytest

from hmp.agent_interface import run_episode
from hmp.hrl import HierarchicalAgent
from hmp.hrl.quick import toy_config
from hmp.options import PointMassRoadEnv


def train_plain(seed: int = 1, max_episodes: int = 30) -> HierarchicalAgent:
    env = PointMassRoadEnv()
    agent = HierarchicalAgent.from_env(env, toy_config(), seed=seed)
    for ep in range(max_episodes):
        run_episode(env, agent, seed=10_000 + ep)
        if agent.manager.chain.complete and agent.manager.chain.gathering is None:
            break
    assert agent.manager.chain.complete, "toy chain did not complete"
    return agent


@pytest.fixture(scope="session")
def plain_agent_dir(tmp_path_factory):
    """Directory of a saved plain-trained agent (with replay memories, to resume learning)."""
    agent = train_plain()
    d = tmp_path_factory.mktemp("plain_agent")
    agent.save(d, include_buffers=True)
    return d
