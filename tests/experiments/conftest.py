"""Runs that two test modules compare against: computed once per worker."""

import dataclasses

import pytest

from hmp.experiments import load_profile, run_one
from hmp.experiments.profile import GreedyEvals


@pytest.fixture(scope="session")
def probe_and_greedy_runs(tmp_path_factory):
    """``run(method, kind)``: seed 5 of tiny (checkpoints at the stage ends only) as ``plain``, with stage-end
    probes (2 a task, 1 recorded) as ``probed``, and with these probes and greedy checkpoint evaluations (2
    episodes after every 2nd test epoch) as ``greedy``. Each is run once and only read by the tests: a run
    with probes equals ``plain`` (test_probes.py) and one with greedy evaluations equals ``probed``
    (test_greedy_evals.py), so the run both compare with is one run instead of two. ``run.profiles`` holds
    the three profiles. The tests that use it are the xdist_group "probe_and_greedy_runs": one worker runs them
    all, and each run once."""
    plain = dataclasses.replace(load_profile("tiny"), checkpoint_every=1000)
    probed = dataclasses.replace(plain, probe_episodes=2, record_probe_episodes=1)
    profiles = {"plain": plain, "probed": probed,
                "greedy": dataclasses.replace(probed, greedy_evals=GreedyEvals(every_test_epochs=2, episodes=2))}
    done = {}

    def run(method: str, kind: str):
        if (method, kind) not in done:
            done[method, kind] = run_one(method, 5, profiles[kind], tmp_path_factory.mktemp(f"{method}-{kind}") / "run")
        return done[method, kind]

    run.profiles = profiles
    return run
