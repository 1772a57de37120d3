"""Compare committed MP-manager pilots (issue 12): per seed and on average, the test stage's goal rate over
its first and last 100 epochs, the greedy probes after the test stage, the library size and who drove
the recorded evaluation episodes, read from the summaries ``mp_pilot.py`` printed
(``experiments/results/pilots/mp_pilot_<variant>[_seed<N>].txt``; flat DDPG is ``ddpg``).

The evaluation epochs are not compared: a pilot chooses on the test stage and the probes.

Usage (repository root, with the venv)::

    python experiments/pilots/compare.py rest-grow-shared-critic-4 rsc4-two-class ddpg [--seeds 0 1 2 3 4]
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import pandas as pd

RESULTS = Path(__file__).resolve().parents[1] / "results" / "pilots"
PROBES = ("lane_change", "left_turn", "u_turn")


def pilot_file(variant: str, seed: int, directory: Path = RESULTS) -> Path:
    return directory / (f"mp_pilot_{variant}.txt" if seed == 0 else f"mp_pilot_{variant}_seed{seed}.txt")


def parse(text: str) -> dict:
    """The numbers of one ``mp_pilot.py`` summary (``ValueError`` naming what is missing)."""
    out: dict = {}
    m = re.search(r"^test: first 100 goal (\d+)%.*; last 100 goal (\d+)%", text, re.M)
    if not m:
        raise ValueError("no 'test: first 100 goal' line")
    out["test_first100"], out["test_last100"] = int(m[1]), int(m[2])
    m = re.search(r"^test\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s*$", text, re.M)
    if not m:
        raise ValueError("no probe row after the test stage")
    for name, v in zip(("empty", *PROBES), m.groups()):
        out[f"probe_{name}"] = float(v)
    m = re.search(r"^MPs: (\d+)", text, re.M)
    out["n_mps"] = int(m[1]) if m else 0
    m = re.search(r"MPs drove (\d+)% of \d+ steps and (\d+)% of the", text)
    out["mp_steps"], out["mp_vehicle_steps"] = (int(m[1]), int(m[2])) if m else (None, None)
    m = re.search(r"^wall ([\d.]+) min", text, re.M)
    out["wall_min"] = float(m[1]) if m else None
    return out


def table(variants: list[str], seeds: list[int], directory: Path = RESULTS) -> pd.DataFrame:
    rows = []
    for v in variants:
        for s in seeds:
            f = pilot_file(v, s, directory)
            if not f.exists():
                continue
            try:
                rows.append({"variant": v, "seed": s, **parse(f.read_text())})
            except ValueError as exc:
                raise ValueError(f"{f}: {exc}") from None
    return pd.DataFrame(rows)


def report(df: pd.DataFrame) -> str:
    lines = []
    first_last = df.assign(cell=df.test_first100.astype(str) + " / " + df.test_last100.astype(str))
    wide = first_last.pivot(index="variant", columns="seed", values="cell")
    wide.columns = [f"seed {c}" for c in wide.columns]
    means = df.groupby("variant")[["test_first100", "test_last100"]].mean()
    wide["mean"] = [f"{means.loc[v, 'test_first100']:.1f} / {means.loc[v, 'test_last100']:.1f}" for v in wide.index]
    wide["seeds"] = df.groupby("variant").seed.count()
    lines.append("test goal %, first / last 100 epochs\n" + wide.to_string())
    probes = df.groupby("variant")[[f"probe_{p}" for p in PROBES]].mean().round(1)
    probes.columns = list(PROBES)
    lines.append("greedy probes after the test stage, goal %, mean over the seeds\n" + probes.to_string())
    def span(x: pd.Series) -> str:
        x = x.dropna()
        return "-" if x.empty else f"{int(x.min())}-{int(x.max())}"

    lib = df.groupby("variant").agg(n_mps=("n_mps", span), mp_steps=("mp_steps", span),
                                    mp_vehicle_steps=("mp_vehicle_steps", span))
    lines.append("MPs; % of recorded eval steps the MPs drove (all / vehicle nearest), range over seeds\n"
                 + lib.to_string())
    return "\n\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variants", nargs="+")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--dir", type=Path, default=RESULTS, help="where the pilot summaries are")
    args = ap.parse_args(argv)
    try:
        df = table(args.variants, args.seeds, args.dir)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    missing = sorted(set(args.variants) - set(df.get("variant", pd.Series(dtype=str))))
    if missing:
        print(f"error: no pilot summaries for {missing} in {args.dir}", file=sys.stderr)
        return 2
    print(report(df))
    return 0


if __name__ == "__main__":
    sys.exit(main())
