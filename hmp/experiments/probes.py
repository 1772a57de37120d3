"""Stage-end probes (DESIGN §6): what the agent can still do, measured without touching the run.

At the end of each learning stage the runner drives a *copy* of the agent greedily, without learning,
through ``profile.probe_episodes`` episodes of each probe task: the empty road and each subtask alone with
its vehicle present and moving. The copy is discarded, the env's stage settings and the process's global
random states are restored, and every probe episode has its own fixed seed (the same for every run,
method and stage), so a run with probes equals a run without them in every learning metric, bit for bit
(tests/experiments/test_probes.py).

Results go to ``<run>/probes.csv`` (one row per probe episode, first column the epoch after which it ran
so a resumed run drops what its checkpoint does not cover), their wall time to ``<run>/probe_timing.csv``,
and the first ``record_probe_episodes`` of each subtask probe after the last two learning stages (the end
of offline learning and of the test stage, where forgetting is read) to ``<run>/episodes/``.
"""

from __future__ import annotations

import copy
import random
from contextlib import contextmanager
from pathlib import Path

import numpy as np

PROBE_SEED_SALT = 0x5EED_0B5E  # probe seeds come from their own stream, apart from every epoch seed
EMPTY = "empty"


def probe_tasks(subtasks) -> list[str]:
    return [EMPTY, *subtasks]


def probe_seed(task_index: int, episode: int) -> int:
    return int(np.random.SeedSequence([PROBE_SEED_SALT, task_index, episode]).generate_state(1)[0])


def probe_columns(subtasks) -> list[str]:
    cols = ["after_epoch", "after_stage", "probe", "episode", "seed", "return", "steps", "collision", "goal",
            "timeout", "mean_speed_mps"]
    return cols + [f"{n}_passed" for n in subtasks]


def _global_rng_state():
    import torch

    return random.getstate(), np.random.get_state(), torch.random.get_rng_state()


def _set_global_rng_state(state) -> None:
    import torch

    random.setstate(state[0])
    np.random.set_state(state[1])
    torch.random.set_rng_state(state[2])


@contextmanager
def apart_from_the_run(env):
    """Whatever runs inside leaves the run as it was: the env's stage settings (presence, move
    probabilities) and the process's global random states are restored on the way out. The caller acts
    with a copy of the agent (``copy.deepcopy``) and seeds every episode itself."""
    u = env.unwrapped
    saved_presence, saved_moves, rng_state = dict(u.presence), dict(u.move_probability), _global_rng_state()
    try:
        yield u
    finally:
        u.set_stage(saved_presence, saved_moves)
        _set_global_rng_state(rng_state)


def probe_episodes(env, agent, run_epoch, episodes: int, method: str = "", recording=None):
    """Drive ``agent`` greedily, without learning, through ``episodes`` episodes of each probe task, each
    from its own probe seed; yields ``(task, episode, seed, row)`` after each, ``row`` being
    ``run_epoch``'s epoch row. ``recording(task, episode)`` gives the ``(recorder, path)`` an episode is
    saved with, or ``(None, None)``. The caller keeps the run apart (``apart_from_the_run``) where the env
    or the agent go on learning afterwards."""
    names = list(env.unwrapped.subtask_names)
    for k, task in enumerate(probe_tasks(names)):
        env.unwrapped.set_stage({n: float(n == task) for n in names}, {n: 1.0 for n in names})
        for ep in range(episodes):
            seed = probe_seed(k, ep)
            rec, path = recording(task, ep) if recording else (None, None)
            yield task, ep, seed, run_epoch(env, agent, seed, False, rec, method, path)


def run_probes(env, agent, run_epoch, episodes: int, stage_name: str, after_epoch: int, record: int = 0,
               record_dir: Path | None = None, recorder_factory=None, method: str = "") -> list[dict]:
    """Probe rows for one stage end. ``run_epoch(env, agent, seed, learn, recorder, method, path)`` is the
    runner's epoch loop; ``record`` episodes of each subtask probe are saved under ``record_dir``."""
    names = list(env.unwrapped.subtask_names)
    probe_agent = copy.deepcopy(agent)  # whatever acting touches (RNGs, running option) stays in the copy

    def recording(task, ep):
        if task == EMPTY or ep >= record or not recorder_factory:
            return None, None
        return recorder_factory(), record_dir / f"{method}_probe_{stage_name}_{task}_{ep:02d}.npz"

    rows = []
    with apart_from_the_run(env):
        for task, ep, seed, row in probe_episodes(env, probe_agent, run_epoch, episodes, method, recording):
            rows.append({"after_epoch": after_epoch, "after_stage": stage_name, "probe": task, "episode": ep,
                         "seed": seed, **{c: row[c] for c in ("return", "steps", "collision", "goal", "timeout",
                                                              "mean_speed_mps")},
                         **{f"{n}_passed": row[f"{n}_passed"] for n in names}})
    return rows
