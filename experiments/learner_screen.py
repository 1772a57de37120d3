"""The learner screen of issue 41 (its rule: experiments/learner_screen/README.md).

    python experiments/learner_screen.py run ddpg nstep5 [...] [--seeds 6] [--jobs 2]
    python experiments/learner_screen.py table

``run``: each named variant's runs through ``hmp reproduce --resume`` (finished runs are kept, unfinished
ones continue from their last checkpoint), into ``experiments/results/learner_screen/<variant>/``. The
variant ``ddpg`` is the baseline (``experiments/profiles/screen-lane-change.yaml``, hmp's default DDPG); any
other is ``experiments/learner_screen/<variant>.yaml``, a setting of DDPG's or, where the file names its own
``methods`` (``sac.yaml``), another learner. The direct stage's variants (README, "The direct
stage") are named ``direct-<variant>`` (``experiments/learner_screen/direct-<variant>.yaml``, into
``.../learner_screen/direct/<variant>/``); ``direct-ddpg`` is its baseline, the direct profile's DDPG in
``experiments/results/direct/``. ``table``: ``screen.md``, ``screen.csv`` and
``screen_seeds.csv`` there, from the finished runs (``hmp.analysis.screen``), ``screen_failures.md`` (where
each variant fails: the vehicle moved or stayed), and ``budget.md``/``.csv``: the
committed full runs' test-stage goal per 200 epochs (does a learner still improve at the end?), the
direct stage's ``direct/direct.md``, each combination's ``combination_<name>.md`` (against the baseline and each
of its parts) and the 3000-epoch budget runs' ``budget/budget3000.md``. It learns nothing.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE / "results" / "learner_screen"
BASELINE = "ddpg"
# Combinations of variants (README, "The combination") -> their parts, each judged inside the combination
COMBINATIONS = {"layernorm-nstep5": ("layernorm", "nstep5"), "layernorm-utd1": ("layernorm", "utd1"),
                "layernorm-nstep10": ("layernorm", "nstep10")}


def profile_of(variant: str) -> str:
    """The baseline's profile, or the variant's file; ``SystemExit`` naming the file when there is none."""
    if variant == f"direct-{BASELINE}":
        return "direct"
    path = HERE / "profiles" / "screen-lane-change.yaml" if variant == BASELINE else HERE / "learner_screen" / f"{variant}.yaml"
    if not path.is_file():
        raise SystemExit(f"learner_screen: variant {variant!r}: no profile {path}")
    return str(path)


def methods_of(variant: str) -> str:
    """The method(s) a variant runs: ``ddpg`` (the screen is of DDPG's settings), unless the variant's own
    file names ``methods`` (a learner of its own, as ``sac.yaml``)."""
    path = Path(profile_of(variant))
    if path.suffix == ".yaml" and path.parent == HERE / "learner_screen":
        import yaml

        own = (yaml.safe_load(path.read_text()) or {}).get("methods")
        if own:
            return ",".join(own)
    return BASELINE


def out_of(variant: str) -> Path:
    """Where a variant's runs go: the direct stage's under ``direct/``, its baseline with the direct profile's."""
    if variant == f"direct-{BASELINE}":
        return HERE / "results" / "direct"
    if variant.startswith("direct-budget"):  # the budget question (README, "The budget"): not a variant
        return ROOT / "budget" / variant.removeprefix("direct-budget")
    if variant.startswith("direct-"):
        return ROOT / "direct" / variant.removeprefix("direct-")
    return ROOT / variant


def run(variants: list[str], seeds: int, jobs: int) -> int:
    for v in variants:
        profile_of(v)  # every name checked before the first run starts
    for v in variants:
        cmd = [sys.executable, "-m", "hmp.cli", "reproduce", "--profile", profile_of(v), "--methods", methods_of(v),
               "--seeds", str(seeds), "--jobs", str(jobs), "--resume", "--out", str(out_of(v))]
        print(f"learner_screen: {v}: hmp {' '.join(cmd[3:])}", flush=True)
        rc = subprocess.call(cmd)
        if rc:
            return rc
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("run", help="the variants' runs (resumable)")
    r.add_argument("variants", nargs="+")
    r.add_argument("--seeds", type=int, default=6)
    r.add_argument("--jobs", type=int, default=2)
    sub.add_parser("table", help="screen.md / screen.csv from the finished runs")
    args = ap.parse_args(argv)
    if args.what == "run":
        return run(args.variants, args.seeds, args.jobs)
    from hmp.analysis.screen import (write_budget, write_budget_beyond, write_combination, write_direct, write_failures,
                                     write_screen)
    from hmp.analysis.table import NoRunsError

    try:
        table = write_screen(ROOT, BASELINE)
        write_failures(ROOT, BASELINE)  # where each variant fails: the vehicle moved or stayed
        write_budget(HERE / "results" / "runs", ROOT)
        if (ROOT / "direct").is_dir():  # the direct stage of the promising variants (README, "The direct stage")
            write_direct(ROOT / "direct", HERE / "results" / "direct" / "runs", BASELINE)
        budget_runs = ROOT / "budget" / "3000" / "runs"  # README, "The budget": once a run of it has finished
        if budget_runs.is_dir() and any(budget_runs.glob("*/seed*/DONE")):
            write_budget_beyond(budget_runs, ROOT / "budget", reference_epoch=800)
        for combination, parts in COMBINATIONS.items():  # each part inside it (README, "The combination")
            if (ROOT / combination / "runs").is_dir():
                write_combination(ROOT, combination, parts, BASELINE)
    except (NoRunsError, ValueError, FileNotFoundError) as exc:
        print(f"learner_screen: {exc}", file=sys.stderr)
        return 2
    print((ROOT / "screen.md").read_text())
    return 0 if len(table) else 2


if __name__ == "__main__":
    sys.exit(main())
