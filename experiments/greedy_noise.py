"""Where the late-test greedy goal's spread comes from (issue 28): within a run (checkpoint to checkpoint)
or between seeds.

For every finished run under RUNS with ``greedy_evals.csv`` it prints the goal of each greedy checkpoint
of the last 500 test epochs, their SD, the standard error of their mean (SD / sqrt(checkpoints)) and the
binomial standard error of a goal rate over as many episodes; then, per method, the seed SD of Table II's
goal, the test stage's goal and the late-test greedy goal (``hmp.analysis.comparisons.run_scores``).
A within-run standard error far below the seed SD means the seeds' greedy policies differ, which no
averaging of checkpoints within a run removes.

    python experiments/greedy_noise.py experiments/results/greedy-reruns/runs
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import pandas as pd

from hmp.analysis.comparisons import GREEDY_EVALS, LATE_WINDOW_EPOCHS, run_scores
from hmp.analysis.table import NoRunsError, find_runs, load_metrics


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path)
    args = ap.parse_args(argv)
    try:
        runs = [r for r in find_runs(args.runs, finished_only=True) if (r / GREEDY_EVALS).exists()]
    except NoRunsError as exc:
        print(exc, file=sys.stderr)
        return 2
    if not runs:
        print(f"{args.runs}: no finished run with {GREEDY_EVALS}", file=sys.stderr)
        return 2
    print("run | late checkpoints' goal (%) | SD | SE of their mean | binomial SE")
    for r in runs:
        g = pd.read_csv(r / GREEDY_EVALS)
        t = int(g["test_epochs_done"].max())
        late = g[g["test_epochs_done"] > t - LATE_WINDOW_EPOCHS]
        per = late.groupby("test_epochs_done")["goal"].mean()
        p, n = float(late["goal"].mean()), len(late)
        sd = float(per.std(ddof=1)) if len(per) > 1 else float("nan")
        print(f"{r.parent.name} {r.name} | {', '.join(f'{100 * x:.1f}' for x in per)} | {100 * sd:.1f} | "
              f"{100 * sd / math.sqrt(len(per)):.1f} | {100 * math.sqrt(p * (1 - p) / n):.1f} ({n} episodes)")
    scores = run_scores(runs, load_metrics(runs))
    print("\nmethod | seeds | seed SD (points): Table II goal, test-stage goal, late-test greedy goal")
    for m, s in scores.groupby("method"):
        sds = [100 * s[c].std(ddof=1) for c in ("table2_goal", "test_goal", "late_greedy_goal")]
        print(f"{m} | {len(s)} | " + ", ".join(f"{x:.1f}" for x in sds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
