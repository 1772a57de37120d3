"""A toy agent trained on the plain point-mass road until its skill chain is complete (shared, read-only:
tests that change it work on a save/load copy)."""

import os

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
    """Directory of a saved plain-trained agent (with replay memories, to resume learning).

    Under pytest-xdist the workers of one run share it: the first to need it trains and saves it in the
    run's common temporary folder, holding a lock, and the others wait for it and read it (its training
    takes a good part of the hrl tests' time)."""
    from filelock import FileLock

    if os.environ.get("PYTEST_XDIST_WORKER") is None:  # one process: nobody to share with
        root = tmp_path_factory.mktemp("plain_agent_root")
    else:
        root = tmp_path_factory.getbasetemp().parent  # popen-gw<N>'s parent: this run's, every worker's
    d = root / "plain_agent"
    with FileLock(str(root / "plain_agent.lock")):
        if not (root / "plain_agent.done").is_file():
            train_plain().save(d, include_buffers=True)
            (root / "plain_agent.done").write_text("")
    return d
