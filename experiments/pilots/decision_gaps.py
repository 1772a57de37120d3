"""How far apart are the candidates the critic-guided decision chooses among? A finished MP run with
``decision="critic"`` drives the probe tasks greedily (the probes' own seeds, never an evaluation epoch's),
and at every decision where an MP is available this records the gap ``max over the available MPs of
Q(s, pi_MP(s)) - Q(s, pi_fallback(s))`` in the fallback's critic: the margin
(``decision: {kind: critic, margin: M}``) an MP would have to clear to drive there.

Usage (repository root, with the venv)::

    python experiments/pilots/decision_gaps.py RUN [RUN ...] [--episodes 10]

Prints, per run and task, the number of decisions, the gap's quantiles (0, 10, 50, 90, 100%), the share
of decisions an MP wins (gap > 0), and the critic's value of the fallback's action at those states (its
median and interquartile range: the scale a gap is measured against).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from hmp.experiments.probes import probe_episodes
from hmp.hrl import FALLBACK
from hmp.hrl.deciders import DecisionView


def _recording(records: list[tuple[float, float]]):
    """:meth:`DecisionView.values` that also appends (gap, fallback value) where the fallback and at
    least one MP are the candidates (a decision, not a running MP's yield test)."""
    inner = DecisionView.values

    def values(view, obs, candidates):
        v = inner(view, obs, candidates)
        if candidates[0] == FALLBACK and len(candidates) > 1:
            records.append((float(v[1:].max() - v[0]), float(v[0])))
        return v

    return values


def gaps(run: Path, episodes: int) -> pd.DataFrame:
    import torch

    torch.set_num_threads(1)
    from hmp.experiments.policy_artefact import finished_run_config, load_policy
    from hmp.experiments.rundir import eval_env
    from hmp.experiments.epoch import run_epoch

    cfg = finished_run_config(run, "mps")
    env = eval_env(cfg)
    records: list[tuple[float, float]] = []
    rows = []
    original = DecisionView.values
    DecisionView.values = _recording(records)
    try:
        policy = load_policy(run / "policy", env)
        if policy.agent.config.decision.kind != "critic":
            raise SystemExit(f"{run}: its decision is {policy.agent.config.decision.kind!r}; this needs 'critic'")
        policy.set_stage("probe")
        records.clear()
        for task, ep, _, _ in probe_episodes(env, policy, run_epoch, episodes, "mps"):
            rows += [{"seed": int(cfg["seed"]), "task": task, "episode": ep, "gap": g, "fallback_q": q}
                     for g, q in records]
            records.clear()
    finally:
        DecisionView.values = original
        env.close()
    return pd.DataFrame(rows, columns=["seed", "task", "episode", "gap", "fallback_q"])


def summarise(d: pd.DataFrame) -> pd.DataFrame:
    def one(g: pd.DataFrame) -> pd.Series:
        q = np.quantile(g["gap"], [0.0, 0.1, 0.5, 0.9, 1.0])
        fq = np.quantile(g["fallback_q"], [0.25, 0.5, 0.75])
        return pd.Series({"decisions": len(g), "gap min": q[0], "gap 10%": q[1], "gap median": q[2],
                          "gap 90%": q[3], "gap max": q[4], "MP wins %": 100 * (g["gap"] > 0).mean(),
                          "Q(fallback) median": fq[1], "Q(fallback) IQR": fq[2] - fq[0]})

    return d.groupby(["seed", "task"], sort=False)[["gap", "fallback_q"]].apply(one)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--episodes", type=int, default=10)
    args = ap.parse_args(argv)
    from hmp.experiments.policy_artefact import PolicyError, finished_run_config

    try:
        for r in args.runs:  # every run is checked before the first one drives
            finished_run_config(r, "mps")
        d = pd.concat([gaps(r, args.episodes) for r in args.runs], ignore_index=True)
    except PolicyError as exc:
        raise SystemExit(f"error: {exc}") from None
    if d.empty:
        raise SystemExit("no decision found an MP available")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(summarise(d).to_string(float_format=lambda x: f"{x:.4g}"))


if __name__ == "__main__":
    sys.exit(main())
