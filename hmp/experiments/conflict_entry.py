"""How fast the host enters each conflict zone in a run's evaluation epochs (issue 40's failure decomposition).

``entry_speeds(run)`` drives the run's policy (``<run>/policy/``) greedily, without learning, through its
evaluation epochs, exactly as ``hmp robustness`` does under ``none`` (same epoch seeds, same episode loop,
so the outcomes equal the run's ``metrics.csv`` rows: checked, and a different goal or collision is an
error; on another CPU an episode can end a step apart, cross_cpu.md, and the count is recorded), and records per
episode the host's speed on the first step its front is within
:data:`hmp.env.sensed.CONFLICT_ENTRY_M` of each present subtask's conflict point (empty where the episode
ended before). The run's own files are not touched except ``<run>/failures/conflict_entry.csv`` (and its
``.json``: episodes, wall time, code version, machine).
"""

from __future__ import annotations

import csv
import io
import json
import time
from pathlib import Path

import gymnasium as gym
import pandas as pd

from hmp.env.sensed import CONFLICT_ENTRY_M

from .epoch import evaluation_epochs
from .numerics import machine_line
from .policy_artefact import POLICY_DIR, load_policy, verify
from .profile import Profile
from .rundir import RunDirError, atomic_write_text, code_version, eval_env

FAILURES_DIR = "failures"


class _EntrySpeeds(gym.Wrapper):
    """Records, per subtask, the host's speed when its front first comes within CONFLICT_ENTRY_M of the
    subtask's conflict point; passes everything else through unchanged."""

    def __init__(self, env) -> None:
        super().__init__(env)
        u = env.unwrapped
        self._front = u.config.bridge.geometry.rear_to_front_m
        self._conflicts = {st.spec.name: st.conflict[0] for st in u.layout.subtasks if st.conflict is not None}
        self.speeds: dict[str, float] = {}

    def reset(self, **kwargs):
        self.speeds = {}
        return self.env.reset(**kwargs)

    def step(self, action):
        out = self.env.step(action)
        u = self.env.unwrapped
        front = u.bridge.host.s + self._front
        for name, c in self._conflicts.items():
            if name not in self.speeds and out[4][f"subtask_{name}_present"] and c - front <= CONFLICT_ENTRY_M:
                self.speeds[name] = round(float(out[4]["speed_mps"]), 4)
        return out


def entry_speeds(run_dir: str | Path) -> Path:
    """Write ``<run>/failures/conflict_entry.csv`` (module docstring) and return its path."""
    import torch

    torch.set_num_threads(1)
    run_dir = Path(run_dir)
    if not (run_dir / "DONE").is_file() or not (run_dir / POLICY_DIR / "policy.json").is_file():
        raise RunDirError(f"{run_dir}: not a finished run with a policy/ (the evaluation epochs drive its policy)")
    cfg = json.loads((run_dir / "config.json").read_text())
    prof = Profile.from_dict(cfg["profile"])
    stage = prof.stages[-1]
    start = prof.stage_start(stage.name)
    recorded = pd.read_csv(run_dir / "metrics.csv")
    recorded = recorded[recorded["stage"] == stage.name].set_index("epoch")
    env = _EntrySpeeds(eval_env(cfg))
    try:
        verify(run_dir / POLICY_DIR)
        policy = load_policy(run_dir / POLICY_DIR, env.unwrapped)
        names = env.unwrapped.subtask_names
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=["epoch", "goal", "collision", *[f"{n}_entry_speed_mps" for n in names]])
        writer.writeheader()
        t0, longer = time.perf_counter(), 0
        for _, epoch, row, _ in evaluation_epochs(env, policy, cfg):
            want = recorded.loc[epoch]
            if (row["goal"], row["collision"]) != (want["goal"], want["collision"]):
                raise RunDirError(f"{run_dir}: epoch {epoch} replays to goal {row['goal']}, collision {row['collision']}; "
                                  f"metrics.csv has {want['goal']}, {want['collision']}: this machine does not "
                                  "reproduce the run's outcomes (experiments/check_reproduction.py says where)")
            longer += int(row["steps"] != want["steps"])  # another CPU can end an episode a step apart (cross_cpu.md)
            writer.writerow({"epoch": epoch, "goal": row["goal"], "collision": row["collision"],
                             **{f"{n}_entry_speed_mps": env.speeds.get(n, "") for n in names}})
        wall = time.perf_counter() - t0
    finally:
        env.close()
    out = run_dir / FAILURES_DIR / "conflict_entry.csv"
    out.parent.mkdir(exist_ok=True)
    atomic_write_text(out, buf.getvalue())
    atomic_write_text(out.with_suffix(".json"), json.dumps({
        "episodes": stage.epochs, "first_epoch": start, "length_differs_from_metrics": longer, "entry_m": CONFLICT_ENTRY_M, "wall_s": round(wall, 2),
        "code_version": code_version(), "machine": machine_line()}, indent=2))
    return out


__all__ = ["FAILURES_DIR", "entry_speeds"]
