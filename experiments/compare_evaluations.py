"""Compare two copies of the same runs' robustness evaluations, episode by episode (e.g. the committed
runs, evaluated on the machine that trained them, against a copy evaluated on another CPU).

Usage (repository root, with the venv)::

    cp -r experiments/results/runs COPY && rm -r COPY/*/*/robustness
    hmp robustness COPY --background none --record 0 --out OUTDIR
    python experiments/compare_evaluations.py experiments/results/runs COPY [--background none]

Prints per run: episodes, how many end differently (goal, collision, time-out), how many differ in
length, the largest return difference and both goal rates; then the totals.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

OUTCOME = ["goal", "collision", "timeout"]


def compare(a_root: Path, b_root: Path, background: str = "none") -> pd.DataFrame:
    rows = []
    for a_csv in sorted(a_root.rglob(f"robustness/{background}.csv")):
        run = a_csv.parent.parent.relative_to(a_root)
        b_csv = b_root / run / "robustness" / f"{background}.csv"
        if not b_csv.is_file():
            continue
        a, b = pd.read_csv(a_csv), pd.read_csv(b_csv)
        if len(a) != len(b):
            raise SystemExit(f"{run}: {len(a)} episodes against {len(b)}; not the same evaluation")
        rows.append({
            "run": str(run), "episodes": len(a),
            "outcome_differs": int((a[OUTCOME] != b[OUTCOME]).any(axis=1).sum()),
            "length_differs": int((a["steps"] != b["steps"]).sum()),
            "max_return_diff": float((a["return"] - b["return"]).abs().max()),
            "goal_a": float(a["goal"].mean()), "goal_b": float(b["goal"].mean()),
        })
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--background", default="none")
    args = ap.parse_args(argv)
    d = compare(args.a, args.b, args.background)
    if d.empty:
        print(f"no run has robustness/{args.background}.csv under both {args.a} and {args.b}", file=sys.stderr)
        return 1
    print(d.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    print(f"total: {d.episodes.sum()} episodes in {len(d)} runs; {d.outcome_differs.sum()} end differently, "
          f"{d.length_differs.sum()} differ in length; largest return difference {d.max_return_diff.max():.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
