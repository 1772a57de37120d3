"""Greedy checkpoint evaluations in the test stage (DESIGN §6, "Comparisons that decide"; issue 28).

Table II's goal is one greedy snapshot of a run's final policy, and it moves 12-16 points between seeds.
So at regular points of the test stage (profile ``greedy_evals``: after every ``every_test_epochs`` test
epochs; ``full``: 100, i.e. after test epochs 100, 200, ..., 1000) the runner drives a *copy* of the agent
greedily, without learning, through ``episodes`` episodes on the evaluation stage's setting (its subtask
presence). As for the stage-end probes (:mod:`hmp.experiments.probes`), the copy is discarded, the env's
stage settings and the process's global random states are restored, and every episode has its own fixed
seed, so a run with these evaluations equals one without them in every other file, bit for bit
(tests/experiments/test_greedy_evals.py).

Seeds: :func:`greedy_seed` draws from a stream of its own (:data:`GREEDY_SEED_SALT`), keyed by the test
epochs done and the episode index: the same in every run, method and seed (paired comparisons), a new set
at every point (the late-test mean covers more traffic situations than one set repeated), and the first
``k`` seeds of a point do not depend on how many episodes a profile asks for. They are neither an epoch's
seed (:func:`hmp.experiments.runner.epoch_seed`: the test stage's and Table II's evaluation epochs) nor a
probe's (:func:`hmp.experiments.probes.probe_seed`); the test suite checks it for run seeds 0-99.

Results go to ``<run>/greedy_evals.csv`` (one row per episode; first column the global epoch after which
it ran, so a resumed run drops what its checkpoint does not cover) and their wall time to
``<run>/greedy_eval_timing.csv``. Reference drivers (they only evaluate) have none.
"""

from __future__ import annotations

import copy

import numpy as np

from .probes import apart_from_the_run

__all__ = ["GREEDY_SEED_SALT", "TEST_STAGE", "greedy_seed", "greedy_eval_columns", "GREEDY_TIMING_COLUMNS",
           "greedy_eval_due", "run_greedy_evals"]

GREEDY_SEED_SALT = 0x6EED_CE55  # their own stream, apart from every epoch seed and from the probes' salt
TEST_STAGE = "test"  # the stage whose progress the evaluations follow (the profiles' name for it)
GREEDY_TIMING_COLUMNS = ["after_epoch", "test_epochs_done", "episodes", "wall_s"]


def greedy_seed(test_epochs_done: int, episode: int) -> int:
    """The env seed of greedy episode ``episode`` after ``test_epochs_done`` test epochs."""
    return int(np.random.SeedSequence([GREEDY_SEED_SALT, test_epochs_done, episode]).generate_state(1)[0])


def greedy_eval_columns(subtasks) -> list[str]:
    cols = ["after_epoch", "test_epochs_done", "episode", "seed", "return", "steps", "collision", "goal", "timeout",
            "mean_speed_mps"]
    for n in subtasks:
        cols += [f"{n}_present", f"{n}_moved", f"{n}_passed"]
    return cols


def greedy_eval_due(stage_name: str, stage_epoch: int, every_test_epochs: int) -> int | None:
    """The test epochs done after this epoch if an evaluation follows it, else None."""
    done = stage_epoch + 1
    return done if stage_name == TEST_STAGE and done % every_test_epochs == 0 else None


def run_greedy_evals(env, agent, run_epoch, episodes: int, presence: dict[str, float], after_epoch: int,
                     test_epochs_done: int, method: str = "") -> list[dict]:
    """The rows of one checkpoint evaluation: ``episodes`` greedy episodes of a copy of ``agent`` with the
    subtask ``presence`` of the evaluation stage. ``run_epoch(env, agent, seed, learn, recorder, method,
    path)`` is the runner's epoch loop."""
    names = list(env.unwrapped.subtask_names)
    greedy_agent = copy.deepcopy(agent)  # whatever acting touches (RNGs, running option) stays in the copy
    keep = greedy_eval_columns(names)[4:]
    rows = []
    with apart_from_the_run(env) as u:
        u.set_stage(presence)
        for ep in range(episodes):
            seed = greedy_seed(test_epochs_done, ep)
            row = run_epoch(env, greedy_agent, seed, False, None, method, None)
            rows.append({"after_epoch": after_epoch, "test_epochs_done": test_epochs_done, "episode": ep,
                         "seed": seed, **{c: row[c] for c in keep}})
    return rows
