"""The host's speed at each conflict zone in every finished run's evaluation epochs (issue 40).

    python experiments/conflict_entry.py experiments/results/runs [MORE_RUNS_DIRS] [--jobs 2] [--force]

For each finished run under the folders (``hmp.experiments.conflict_entry.entry_speeds``): replays its
evaluation epochs from its policy, checks they reproduce ``metrics.csv``, writes
``<run>/failures/conflict_entry.csv``. Runs that have the file are skipped unless ``--force``. ``hmp table``
then puts the speeds in ``failures.md``. One fresh process per run (libsumo: one simulation a process).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path


def _one(run: str) -> tuple[str, str]:
    from hmp.experiments.conflict_entry import entry_speeds

    try:
        entry_speeds(run)
        return run, ""
    except Exception as exc:  # reported; the others go on
        return run, f"{type(exc).__name__}: {exc}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("roots", nargs="+", type=Path)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args(argv)
    from hmp.analysis.table import NoRunsError, find_runs

    try:
        runs = [r for root in args.roots for r in find_runs(root, finished_only=True)]
    except NoRunsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    todo = [str(r) for r in runs if args.force or not (r / "failures" / "conflict_entry.csv").is_file()]
    print(f"{len(todo)} of {len(runs)} runs to replay")
    bad = 0
    with ProcessPoolExecutor(max_workers=max(1, args.jobs), mp_context=mp.get_context("spawn"),
                             max_tasks_per_child=1) as pool:
        for k, fut in enumerate(as_completed([pool.submit(_one, r) for r in todo]), 1):
            run, err = fut.result()
            bad += bool(err)
            print(f"[{k}/{len(todo)}] {run}: {err or 'ok'}", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
