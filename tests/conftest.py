"""Shared fixtures. libsumo allows one simulation per process, so tests share one env per configuration
and close it afterwards; torch runs on one thread (DESIGN §8)."""

import dataclasses
import os

import pytest
import torch

torch.set_num_threads(1)


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (`make test`), the tests marked ``long`` go first, so that the run ends on short
    tests: a long one handed out last keeps one worker busy while the others idle (the README's first block,
    33 s on an idle machine, was the last test collected). The scheduler (``--dist loadgroup``) hands out
    groups first, largest first, then single tests in this order; every worker sorts the same way, so their
    collections agree. Run in one process (TEST_JOBS=0), the order is the collection's."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        items.sort(key=lambda item: item.get_closest_marker("long") is None)  # stable: otherwise as collected


@pytest.fixture(scope="session", autouse=True)
def sb3_folders_in_the_runs_temp(tmp_path_factory):
    """Stable-Baselines3's default logger makes a folder ``SB3-<time>`` in /tmp at every ``learn``: under
    pytest they go to this run's temporary folder (subprocesses inherit it), unless SB3_LOGDIR is set."""
    os.environ.setdefault("SB3_LOGDIR", str(tmp_path_factory.mktemp("sb3_logs")))


@pytest.fixture(scope="session")
def scenario():
    from hmp.env import DEFAULT_SCENARIO, load_scenario

    return load_scenario(DEFAULT_SCENARIO)


@pytest.fixture(scope="session")
def scenario_5mps(scenario):
    """The scenario with the host already at 5 m/s: a host that 'ignores traffic at a constant 5 m/s'."""
    return dataclasses.replace(scenario, host=dataclasses.replace(scenario.host, start_speed_mps=5.0))


@pytest.fixture(scope="session")
def scenario_5mps_v0():
    """Scenario v0 (position triggers) with the host already at 5 m/s."""
    from hmp.env import SCENARIOS, load_scenario

    sc = load_scenario(SCENARIOS["hmp/Intersection-v0"])
    return dataclasses.replace(sc, host=dataclasses.replace(sc.host, start_speed_mps=5.0))


@pytest.fixture
def make_env():
    """Factory that closes whatever env it made (one libsumo simulation per process)."""
    made = []

    def _make(**kwargs):
        from hmp.env import IntersectionEnv

        for e in made:
            e.close()
        env = IntersectionEnv(**kwargs)
        made.append(env)
        return env

    yield _make
    for e in made:
        e.close()
