"""Pilot: do fewer novelty MPs make the hierarchical agent better on the lane-change subtask?

Runs the MP agent through ``lane_change_pilot.yaml`` (250 epochs of empty road, 250 with the lane-change
vehicle, 60 greedy evaluation epochs with it) in one of these variants, and prints the MP count, the
evaluation goal and collision rates and the stage-1 goal rate of its last 100 epochs:

* ``default``    - hmp's defaults of 2026-12-14 (the full sweep's settings then): learning every 4 env
  steps; since then hmp learns every 8 (``HierarchicalConfig``'s schedules), so this variant pins 4 to
  stay the run it was;
* ``fallback-always`` - as ``default``, but the fallback (which drives wherever no MP is available)
  learns from every step, not only from uncovered ones (``fallback_update_mode="always"``).

``fade-rest`` and ``fade-rest-8`` (relative features faded into "nothing near" between 20 and 35 m, and a
30-episode rest of the novelty test) left hmp's core with the fade in issue 29; the code of commit ff75e50
runs them.

Usage (from the repository root, with the venv)::

    python experiments/pilots/novelty_pilot.py default /tmp/pilot-default [--seed 0]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import pandas as pd

from hmp.experiments.profile import load_profile
from hmp.experiments.runner import run_one
from hmp.hrl import HierarchicalAgent, HierarchicalConfig
from hmp.hrl.deciders import Decision
from hmp.rl import LearnSchedule

HERE = Path(__file__).resolve().parent


def variant_config(name: str) -> HierarchicalConfig:
    every_4 = LearnSchedule(train_every_steps=4)  # the defaults these variants were run with
    cfg = HierarchicalConfig(fallback_schedule=every_4, mp_schedule=every_4, decision=Decision({"schedule": every_4}))
    if name == "default":
        return cfg
    if name == "fallback-always":
        return dataclasses.replace(cfg, fallback_update_mode="always")
    if name in ("fade-rest", "fade-rest-8"):
        raise SystemExit(f"variant {name!r} left hmp's core (issue 29); the code of commit ff75e50 runs it")
    raise SystemExit(f"unknown variant {name!r}; known: default, fallback-always")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variant")
    ap.add_argument("out", type=Path)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--profile", default=str(HERE / "lane_change_pilot.yaml"))
    args = ap.parse_args(argv)
    cfg = variant_config(args.variant)
    run_one("mps", args.seed, load_profile(args.profile), args.out, force=True,
            agent_factory=lambda env, seed: HierarchicalAgent.from_env(env, cfg, seed))
    d = pd.read_csv(args.out / "metrics.csv")
    wall = pd.read_csv(args.out / "timing.csv").wall_s.sum()
    ev, s1 = d[d.stage == "eval"], d[d.stage == "stage1_lane_change"]
    print(f"variant {args.variant}, seed {args.seed}: {int(d.n_mps.max())} MPs; evaluation ({len(ev)} epochs): "
          f"goal {ev.goal.mean():.0%}, collision {ev.collision.mean():.0%}, mean speed "
          f"{ev.mean_speed_mps.mean():.2f} m/s; stage 1 goal over its last 100 epochs "
          f"{s1.goal.tail(100).mean():.0%}; {wall / 60:.1f} min of epochs")
    changes = d[d.n_mps.diff() != 0]
    print("MPs added at epochs:", ", ".join(f"{e} ({s})" for e, s in zip(changes.epoch, changes.stage) if e))


if __name__ == "__main__":
    sys.exit(main())
