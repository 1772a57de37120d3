"""Where in the test stage does a learner lose its goals? The test stage's goal rate of each finished run,
over all its epochs and split by whether each subtask's vehicle was present (each is present with
probability 0.5 per epoch, so every split holds about half the epochs), from the run's ``metrics.csv``.

A pilot is decided on ``test_all`` (``../results/pilots/README.md``); this split only says which subtask a
difference comes from. It reads no evaluation epoch.

Usage (repository root, with the venv)::

    python experiments/pilots/subtask_goal.py RUN [RUN ...] [--out FILE.csv]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

TEST_STAGE = "test"


def subtask_goal(metrics: pd.DataFrame) -> dict[str, float]:
    """Goal % of the test stage's epochs of one run's ``metrics``: ``goal`` over all of them, and
    ``<subtask>_present`` / ``<subtask>_absent`` over those with and without that subtask's vehicle
    (NaN where a split is empty), for every subtask with a ``<subtask>_present`` column; ``epochs`` counts
    them."""
    test = metrics[metrics["stage"] == TEST_STAGE]
    row: dict[str, float] = {"epochs": len(test), "goal": 100.0 * test["goal"].mean()}
    for name in [c.removesuffix("_present") for c in metrics.columns if c.endswith("_present")]:
        present = test[f"{name}_present"].astype(bool)
        row[f"{name}_present"] = 100.0 * test.loc[present, "goal"].mean()
        row[f"{name}_absent"] = 100.0 * test.loc[~present, "goal"].mean()
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="also write the table as CSV")
    args = parser.parse_args(argv)
    rows = []
    for run in args.runs:
        path = run / "metrics.csv"
        if not path.is_file():
            print(f"error: {run} has no metrics.csv", file=sys.stderr)
            return 2
        metrics = pd.read_csv(path)
        if not (metrics["stage"] == TEST_STAGE).any():
            print(f"error: {run} has no test-stage epochs yet", file=sys.stderr)
            return 2
        rows.append({"run": run.name, **subtask_goal(metrics)})
    table = pd.DataFrame(rows).set_index("run")
    print("test-stage goal %, over all its epochs and by whether each subtask's vehicle was present")
    print(table.round(1).to_string())
    if args.out is not None:
        table.round(2).to_csv(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
