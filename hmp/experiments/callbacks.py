"""What the runner does after an epoch besides writing its row, as callbacks (Stable-Baselines3's
``BaseCallback`` is the model): the greedy checkpoint evaluations, the stage-end probes, the checkpoints and
the progress report. The epoch loop (:func:`hmp.experiments.runner.run_one`) calls each one's
:meth:`RunCallback.on_epoch_end` in a fixed order after every epoch and :meth:`RunCallback.close` when the
call ends, so that the loop reads as the protocol and a new extra is one class here and one line there.

None of them changes what the run learns: the evaluations and probes drive a copy of the agent and restore
the env's and the process's random states (:func:`hmp.experiments.probes.apart_from_the_run`).
"""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .epoch import new_recorder, run_epoch
from .greedy_evals import GREEDY_TIMING_COLUMNS, greedy_eval_columns, greedy_eval_due, run_greedy_evals
from .probes import probe_columns, run_probes
from .profile import Profile, Stage
from .rundir import Checkpoints, MetricsWriter

__all__ = ["RunContext", "EpochEnd", "Progress", "RunCallback", "GreedyEvalCallback", "ProbeCallback",
           "CheckpointCallback", "ProgressCallback"]


@dataclass
class RunContext:
    """What every callback may read: the run's env, agent, method, seed, profile and directory."""

    env: object
    agent: object
    method: str
    seed: int
    profile: Profile
    run_dir: Path


@dataclass(frozen=True)
class EpochEnd:
    """The epoch just run: its global index, its stage, its index in the stage and its metrics row."""

    epoch: int
    stage: Stage
    stage_epoch: int
    row: dict

    @property
    def last_of_stage(self) -> bool:
        return self.stage_epoch == self.stage.epochs - 1


@dataclass
class Progress:
    """What a progress display gets after every epoch."""

    method: str
    seed: int
    stage: str
    epoch: int
    total: int
    return_ema: float
    success_so_far: float


class RunCallback:
    """One extra of the epoch loop. Subclasses override what they need."""

    def on_epoch_end(self, run: RunContext, end: EpochEnd) -> None:
        """After ``end.epoch``'s row is written."""

    def close(self) -> None:
        """When the call ends (finished, stopped or failed): close the files it writes."""


class GreedyEvalCallback(RunCallback):
    """``episodes`` greedy episodes of a copy of the agent at the profile's points of the test stage
    (:mod:`hmp.experiments.greedy_evals`): ``greedy_evals.csv`` and ``greedy_eval_timing.csv``."""

    def __init__(self, run: RunContext, episodes: int) -> None:
        self.episodes = episodes
        names = run.env.subtask_names
        self.rows = MetricsWriter(run.run_dir / "greedy_evals.csv", greedy_eval_columns(names))
        self.timing = MetricsWriter(run.run_dir / "greedy_eval_timing.csv", GREEDY_TIMING_COLUMNS)

    def on_epoch_end(self, run: RunContext, end: EpochEnd) -> None:
        test_done = greedy_eval_due(end.stage.name, end.stage_epoch, run.profile.greedy_evals.every_test_epochs)
        if test_done is None:
            return
        t = time.perf_counter()
        rows = run_greedy_evals(run.env, run.agent, run_epoch, self.episodes, run.profile.stages[-1].presence,
                                end.epoch, test_done, run.method)
        for r in rows:
            self.rows.append(r)
        self.timing.append({"after_epoch": end.epoch, "test_epochs_done": test_done, "episodes": len(rows),
                            "wall_s": round(time.perf_counter() - t, 4)})

    def close(self) -> None:
        self.rows.close()
        self.timing.close()


class ProbeCallback(RunCallback):
    """``episodes`` greedy episodes of each probe task at the end of every learning stage
    (:mod:`hmp.experiments.probes`): ``probes.csv`` and ``probe_timing.csv``; the last two learning stages'
    first episodes are saved for replay."""

    def __init__(self, run: RunContext, episodes: int) -> None:
        self.episodes = episodes
        names = run.env.subtask_names
        self.rows = MetricsWriter(run.run_dir / "probes.csv", probe_columns(names))
        self.timing = MetricsWriter(run.run_dir / "probe_timing.csv", ["after_epoch", "after_stage", "episodes", "wall_s"])
        self.recorded_stages = {s.name for s in [s for s in run.profile.stages if s.learn][-2:]}

    def on_epoch_end(self, run: RunContext, end: EpochEnd) -> None:
        if not (end.last_of_stage and end.stage.learn):
            return
        t = time.perf_counter()
        record = run.profile.record_probe_episodes if end.stage.name in self.recorded_stages else 0
        rows = run_probes(run.env, run.agent, run_epoch, self.episodes, end.stage.name, end.epoch, record,
                          run.run_dir / "episodes", new_recorder, run.method)
        for r in rows:
            self.rows.append(r)
        self.timing.append({"after_epoch": end.epoch, "after_stage": end.stage.name, "episodes": len(rows),
                            "wall_s": round(time.perf_counter() - t, 4)})

    def close(self) -> None:
        self.rows.close()
        self.timing.close()


class CheckpointCallback(RunCallback):
    """A checkpoint every ``checkpoint_every`` epochs and at every stage's end (kept where the profile
    keeps stage checkpoints); ``--resume`` continues from the latest."""

    def __init__(self, checkpoints: Checkpoints) -> None:
        self.checkpoints = checkpoints

    def on_epoch_end(self, run: RunContext, end: EpochEnd) -> None:
        if end.last_of_stage or (end.epoch + 1) % run.profile.checkpoint_every == 0:
            self.checkpoints.save(end.epoch + 1, run.agent.save_checkpoint, {"method": run.method, "seed": run.seed},
                                  keep=end.last_of_stage and run.profile.keep_stage_checkpoints)


class ProgressCallback(RunCallback):
    """``report(Progress)`` after every epoch: the return's EMA and the goal rate so far, continued from the
    kept rows of a resumed run's ``metrics.csv``."""

    def __init__(self, report: Callable[[Progress], None], metrics_file: Path | None, next_epoch: int) -> None:
        self.report = report
        self.ema, self.goals, self.epochs = _running_figures(metrics_file, next_epoch)

    def on_epoch_end(self, run: RunContext, end: EpochEnd) -> None:
        r = end.row["return"]
        self.ema = r if self.ema is None else 0.95 * self.ema + 0.05 * r
        self.goals += int(end.row["goal"])
        self.epochs += 1
        self.report(Progress(run.method, run.seed, end.stage.name, end.epoch + 1, run.profile.total_epochs,
                             self.ema, self.goals / self.epochs))


def _running_figures(metrics_file: Path | None, next_epoch: int) -> tuple[float | None, int, int]:
    """The EMA of the return, goals and epochs from the kept rows of metrics.csv (None: a new run)."""
    ema, goals, n = None, 0, 0
    if metrics_file is None or not metrics_file.is_file():
        return ema, goals, n
    with open(metrics_file, newline="") as f:
        for row in csv.DictReader(f):
            if int(row["epoch"]) >= next_epoch:
                break
            r = float(row["return"])
            ema = r if ema is None else 0.95 * ema + 0.05 * r
            goals += int(row["goal"])
            n += 1
    return ema, goals, n
