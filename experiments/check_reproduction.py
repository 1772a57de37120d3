"""Does this machine reproduce committed runs? Rerun the first epochs of each and compare metrics.csv.

    python experiments/check_reproduction.py experiments/results/runs/ddpg/seed0 --epochs 20

Each run is rerun from scratch with its recorded method, seed, profile and scenario, for ``--epochs``
epochs, into a scratch folder, by the code of this working tree; its rows are then compared with the
committed ``metrics.csv``, value for value. A difference has two possible causes, and the output names
both: the code (the run's recorded code version against this tree's) and the machine (the CPU, torch's
CPU capability, the kernel variables and the library versions, ``hmp.experiments.numerics``; runs made
before hmp recorded them say "not recorded"). On one machine a rerun is identical bit for bit
(tests/experiments/test_runs.py); on another the float kernels round differently from the first
gradient step on, and learning diverges from there.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import pandas as pd

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hmp.experiments.numerics import machine_line  # noqa: E402
from hmp.experiments.numerics import differences  # noqa: E402
from hmp.experiments.profile import Profile  # noqa: E402
from hmp.experiments.rundir import code_version  # noqa: E402
from hmp.experiments.runner import run_one  # noqa: E402


def check(run: Path, epochs: int, scratch: Path) -> dict:
    """One row: the run, its code version and numerics against these, and where the rerun first differs."""
    cfg = json.loads((run / "config.json").read_text())
    changed = differences(cfg.get("numerics"))
    row = {"run": str(run), "method": cfg["method"], "seed": cfg["seed"], "run_code": cfg.get("code_version"),
           "numerics": "not recorded" if "numerics" not in cfg else "; ".join(changed) or "same"}
    if cfg.get("agent_factory"):
        return {**row, "epochs": 0, "result": "skipped: made with a custom agent factory"}
    committed = pd.read_csv(run / "metrics.csv")
    n = min(epochs, len(committed))
    scenario = cfg.get("scenario")
    scenario = str(REPO / scenario) if scenario and not Path(scenario).is_absolute() else scenario
    out = run_one(cfg["method"], int(cfg["seed"]), Profile.from_dict(cfg["profile"]),
                  scratch / f"{cfg['method']}_{run.name}", force=True, scenario=scenario, stop_after=n)
    rerun = pd.read_csv(out / "metrics.csv").head(n)
    committed = committed.head(n)
    same = committed.eq(rerun) | (committed.isna() & rerun.isna())
    bad = ~same.all(axis=1)
    if not bad.any():
        return {**row, "epochs": n, "result": f"identical over {n} epochs"}
    e = int(bad.idxmax())
    return {**row, "epochs": n, "result": f"differs from epoch {e}: return {committed['return'][e]} committed, "
                                           f"{rerun['return'][e]} here"}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run directories (with config.json and metrics.csv)")
    ap.add_argument("--epochs", type=int, default=20, help="epochs to rerun and compare per run (default 20)")
    args = ap.parse_args(argv)
    if args.epochs < 1:
        ap.error("--epochs must be at least 1")
    for run in args.runs:
        if not (run / "config.json").is_file() or not (run / "metrics.csv").is_file():
            ap.error(f"{run}: not a run directory (config.json and metrics.csv are needed)")
    print(f"machine: {machine_line()}; this tree's code: {code_version()}")
    failed = 0
    with tempfile.TemporaryDirectory(prefix="hmp-check-") as scratch:
        for run in args.runs:
            try:
                r = check(run, args.epochs, Path(scratch))
            except Exception as exc:  # a damaged config.json or metrics.csv, a profile this code refuses
                print(f"{run}: cannot be rerun ({type(exc).__name__}: {exc})", file=sys.stderr)
                failed += 1
                continue
            print(f"{r['run']} ({r['method']} seed {r['seed']}, code {r['run_code']}): {r['result']}; "
                  f"numerics against the run's: {r['numerics']}")
    return 2 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
