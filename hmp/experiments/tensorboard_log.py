"""TensorBoard event files of a run, written beside its ``metrics.csv`` (``tensorboard --logdir
experiments/results/runs`` shows a sweep, one TensorBoard run per ``<method>/seed<k>``).

The x axis of every tag is the run's env step (1, 2, ... over all epochs and stages; SB3 and CleanRL
plot against steps too). Tags:

``epoch/*``      per epoch, at its last step: ``return``, ``goal``, ``collision``, ``timeout``,
                 ``mean_speed_mps``, ``steps`` and ``epoch`` (the epoch's index, to read epochs off steps)
``stage``        text, at each stage's first step: its name, epochs and whether it learns
``explore/*``    per learning epoch: every epsilon the agent reports (``epsilon``; MPs: ``upper_epsilon``,
                 ``fallback_epsilon``)
``update/*``     every :data:`UPDATE_EVERY`-th learning update: the losses and Q values the agent's
                 ``observe`` returned (DDPG ``critic_loss``, ``actor_loss``, ``q_mean``; MPs the same of
                 the fallback and ``ddqn_loss``, ``ddqn_q_mean``; Q-learning ``td_error``, ``q_value``)
``mps/*``        MP agent, per epoch: ``library_size``, ``fallback_share`` (steps the fallback drove),
                 ``driver`` (histogram of the MP id that chose each step's action; -1 = fallback), and
                 ``events`` (text): every MP started, added, discarded, and the chain's completion

Writing costs no random numbers and changes no learner state: metrics stay bit-identical. A resumed run
opens a new event file with ``purge_step`` one past the checkpoint's last step, so TensorBoard drops what
the interrupted process had logged after the checkpoint and the curves stay contiguous. Without the
``tensorboard`` package (the ``[tensorboard]`` extra, which ``make test`` installs) a run writes no event
files and says nothing.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

UPDATE_EVERY = 100  # log one learning update in this many (the agents update every 1-8 env steps)
_UPDATE_MARKS = ("loss", "td_error")  # a step's metrics that hold one of these came from an update
_LOGGED = ("loss", "td_error", "q_mean", "q_value")  # the keys of an update that are logged
_EPOCH_KEYS = ("return", "goal", "collision", "timeout", "mean_speed_mps", "steps", "epoch")


def env_steps_in(metrics_csv: Path) -> int:
    """The env steps of the epochs a (possibly truncated) ``metrics.csv`` holds."""
    if not metrics_csv.is_file():
        return 0
    with open(metrics_csv, newline="") as f:
        return sum(int(row["steps"]) for row in csv.DictReader(f))


class RunLog:
    """The run's TensorBoard writer (module doc). The runner calls :meth:`driver` after each ``act``,
    :meth:`step` after each env step, :meth:`episode_end` with the agent's episode metrics and
    :meth:`epoch` with the metrics row."""

    def __init__(self, run_dir: Path, env_step: int = 0, *, resumed: bool = False, track_mps: bool = False,
                 mp_events: list[dict] | None = None, update_every: int = UPDATE_EVERY) -> None:
        from torch.utils.tensorboard import SummaryWriter

        # resumed: TensorBoard drops every step > env_step that an earlier event file of this run holds
        self.writer = SummaryWriter(log_dir=str(run_dir), purge_step=env_step + 1 if resumed else None,
                                    flush_secs=30)
        self.env_step = int(env_step)
        self.update_every = int(update_every)
        self.track_mps = bool(track_mps)
        self._updates = 0
        self._drivers: list[int] = []
        self._episode: dict[str, Any] = {}
        self._events = mp_events
        self._n_events = len(mp_events) if mp_events is not None else 0

    @classmethod
    def open(cls, run_dir: Path, agent, resume: bool) -> "RunLog | None":
        """The log of a run that starts (``resume=False``) or goes on from the epochs its ``metrics.csv``
        keeps; ``None`` when the tensorboard package is not installed."""
        try:
            import tensorboard  # noqa: F401  (torch.utils.tensorboard needs it)
        except ImportError:
            return None
        steps = env_steps_in(Path(run_dir) / "metrics.csv") if resume else 0
        manager = getattr(agent, "manager", None)
        return cls(Path(run_dir), steps, resumed=resume, track_mps=getattr(agent, "name", "") == "mps",
                   mp_events=getattr(manager, "events", None))

    # --- per env step --------------------------------------------------------------------------------
    def driver(self, agent) -> int | None:
        """The MP that chose the action just taken (``-1``: the fallback), for MP agents only."""
        return int(agent.metrics()["current_mp"]) if self.track_mps else None

    def step(self, metrics: dict | None, driver: int | None = None) -> None:
        """One env step; ``metrics`` is what ``observe`` returned (``None`` when the epoch does not learn)."""
        self.env_step += 1
        if driver is not None:
            self._drivers.append(driver)
        if metrics and any(m in k for k in metrics for m in _UPDATE_MARKS):
            self._updates += 1
            if self._updates % self.update_every == 1 or self.update_every == 1:
                for k, v in metrics.items():
                    if any(m in k for m in _LOGGED):
                        self.writer.add_scalar(f"update/{k}", float(v), self.env_step)

    def episode_end(self, episode_metrics: dict) -> None:
        self._episode = episode_metrics

    # --- per epoch -----------------------------------------------------------------------------------
    def epoch(self, row: dict, stage: str, stage_epoch: int, stage_epochs: int, learn: bool) -> None:
        w, s = self.writer, self.env_step
        if stage_epoch == 0:
            w.add_text("stage", f"{stage}: {stage_epochs} epoch{'s' * (stage_epochs != 1)} from epoch {row['epoch']}, "
                                f"{'learning' if learn else 'greedy, no learning'}", s - int(row["steps"]) + 1)
        for k in _EPOCH_KEYS:
            w.add_scalar(f"epoch/{k}", float(row[k]), s)
        if learn:
            for k, v in self._episode.items():
                if "epsilon" in k and isinstance(v, (int, float)):
                    w.add_scalar(f"explore/{k}", float(v), s)
        if self.track_mps:
            w.add_scalar("mps/library_size", float(row["n_mps"]), s)
            if self._drivers:
                d = np.asarray(self._drivers)
                w.add_scalar("mps/fallback_share", float(np.mean(d == -1)), s)
                w.add_histogram("mps/driver", d, s, bins=np.arange(-1.5, d.max() + 1.0))
        if self._events is not None:
            for ev in self._events[self._n_events:]:
                w.add_text("mps/events", _event_text(ev), s)
            self._n_events = len(self._events)
        self._drivers = []
        self._episode = {}

    def close(self) -> None:
        self.writer.close()


def _event_text(ev: dict) -> str:
    """One MP manager event as a line: ``added MP 3 (novelty, terminates ...) at epoch 412 in stage1: ...``."""
    what = str(ev.get("event", "event"))
    mp = f" MP {ev['mp']}" if "mp" in ev else ""
    detail = ", ".join(str(ev[k]) for k in ("kind", "termination") if ev.get(k))
    text = f"{what}{mp}{f' ({detail})' if detail else ''} at epoch {ev.get('epoch')} in {ev.get('stage')}"
    return text + (f": {ev['reason']}" if ev.get("reason") else "")


__all__ = ["RunLog", "UPDATE_EVERY", "env_steps_in"]
