"""Compare committed MP-manager pilots (issue 12): per seed and on average, the test stage's goal rate over
its first and last 100 epochs, the greedy probes after the test stage, the library size and who drove
the recorded evaluation episodes, and each subtask's probe after its own offline stage beside its probe after
the test stage (retention), read from the summaries ``mp_pilot.py`` printed
(``experiments/results/pilots/mp_pilot_<variant>[_seed<N>].txt``; flat DDPG is ``ddpg``).

The evaluation epochs are not compared: a pilot chooses on the test stage and the probes.

Beneath the table, every variant against the flat-DDPG pilot (``--against``, default ``ddpg``) on
**paired seeds**: seed s of the variant against seed s of DDPG (the same environment seeds and schedule),
over the seeds both have. For each statistic (``PAIRED``): the mean paired difference in points,
P(variant > DDPG) = the share of those seeds on which the variant scores higher (ties one half) with its
95% bootstrap interval (the seeds resampled together; ``hmp.analysis.stats.paired_improvement``), a
verdict ("beats" only where that interval excludes 0.5, else "not separable with N seeds (smallest
detectable difference: X points)") and the power statement of the paired t-test on the per-seed
differences (``hmp.analysis.stats``). ``--all``: every variant with a summary in the directory.

The rule a pilot decides by is fixed before it runs (``../results/pilots/README.md``, "How a pilot
decides"): the statistic ``test_all`` (the test stage's goal over all its epochs; the summaries written
before 2026-12-18 have ``test_last100`` instead), at least ``MIN_PAIRED_SEEDS`` paired seeds, and a
verdict only where the interval of P(variant > DDPG) excludes 0.5.

Usage (repository root, with the venv)::

    python experiments/pilots/compare.py rest-grow-shared-critic-4 rsc4-two-class ddpg [--seeds 0 1 2 3 4 5 6 7 8 9]
    python experiments/pilots/compare.py --all
    python experiments/pilots/compare.py critic-reuse ddpg --per-seed   # + the per-seed Markdown table
    python experiments/pilots/compare.py --write-readme   # the README's tables from the summaries

``--write-readme`` rewrites the tables of ``../results/pilots/README.md`` that sit between a marker pair
``<!-- compare.py ARGS -->`` ... ``<!-- end of compare.py ARGS -->``: ARGS ``--all`` is the paired table of
every variant, ``--per-seed VARIANT`` that variant's per-seed table against flat DDPG (the rule's 10 seeds,
the summaries in ``RESULTS``). Only the table rows change; the prose in a block stays as written.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from hmp.analysis.comparisons import verdict
from hmp.analysis.stats import detectable_difference, paired_improvement, seeds_needed
from hmp.files import atomic_write

RESULTS = Path(__file__).resolve().parents[1] / "results" / "pilots"
PROBES = ("lane_change", "left_turn", "u_turn")
# the offline stage that teaches each subtask: its probe after that stage is what retention starts from
OWN_STAGE = {"lane_change": "stage1_lane_change", "left_turn": "stage2_left_turn", "u_turn": "stage3_u_turn"}
# the paired statistics, goal % per seed: the test stage over all its epochs (summaries from 2026-12-18 on,
# the rule's deciding statistic), its first 100 epochs (reuse, issue 30's second test-stage target), its last
# 100 epochs, and the mean of the three subtask probes after it
PAIRED = {"test_all": "test goal, all epochs", "test_first100": "test goal, first 100 epochs",
          "test_last100": "test goal, last 100 epochs",
          "probe_subtasks": "subtask probes after the test stage (mean of 3)"}
# the fewest paired seeds on which a clean sweep is significant (exact sign test, two-sided 5%: 2 / 2^6 = 0.031;
# with 5 seeds 2 / 2^5 = 0.0625): below it no verdict (hmp.analysis.stats.enough_seeds)
MIN_PAIRED_SEEDS = 6
# the seeds read by default: the 10 the rule decides on (a missing summary is skipped)
DEFAULT_SEEDS = 10


def pilot_file(variant: str, seed: int, directory: Path = RESULTS) -> Path:
    return directory / (f"mp_pilot_{variant}.txt" if seed == 0 else f"mp_pilot_{variant}_seed{seed}.txt")


def probe_row(text: str, after_stage: str) -> dict[str, float] | None:
    """The probe goal % (empty road and each subtask) of the summary's row for ``after_stage``; None if absent."""
    m = re.search(rf"^{after_stage}\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s*$", text, re.M)
    return dict(zip(("empty", *PROBES), map(float, m.groups()))) if m else None


def parse(text: str) -> dict:
    """The numbers of one ``mp_pilot.py`` summary (``ValueError`` naming what is missing)."""
    out: dict = {}
    m = re.search(r"^test: first 100 goal (\d+)%.*; last 100 goal (\d+)%", text, re.M)
    if not m:
        raise ValueError("no 'test: first 100 goal' line")
    out["test_first100"], out["test_last100"] = int(m[1]), int(m[2])
    m = re.search(r"^test: .*; all \d+ goal ([\d.]+)%", text, re.M)
    out["test_all"] = float(m[1]) if m else np.nan
    after_test = probe_row(text, "test")
    if after_test is None:
        raise ValueError("no probe row after the test stage")
    for name, v in after_test.items():
        out[f"probe_{name}"] = v
    out["probe_subtasks"] = float(np.mean([out[f"probe_{p}"] for p in PROBES]))
    for probe, stage in OWN_STAGE.items():
        own = probe_row(text, stage)
        out[f"own_{probe}"] = own[probe] if own else np.nan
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
    own = df.groupby("variant")[[f"own_{p}" for p in PROBES]].mean().round(1)
    own.columns = list(PROBES)
    lines.append("retention: each subtask's probe after its own offline stage -> after the test stage, goal %, "
                 "mean over the seeds\n" + (own.astype(str) + " -> " + probes.astype(str)).to_string())
    def span(x: pd.Series) -> str:
        x = x.dropna()
        return "-" if x.empty else f"{int(x.min())}-{int(x.max())}"

    lib = df.groupby("variant").agg(n_mps=("n_mps", span), mp_steps=("mp_steps", span),
                                    mp_vehicle_steps=("mp_vehicle_steps", span))
    lines.append("MPs; % of recorded eval steps the MPs drove (all / vehicle nearest), range over seeds\n"
                 + lib.to_string())
    return "\n\n".join(lines)


def paired(df: pd.DataFrame, against: str = "ddpg") -> pd.DataFrame:
    """Every other variant against ``against`` on paired seeds: one row per (variant, statistic) with
    seeds, difference (mean of the per-seed differences, points), sd (of those differences), p, low,
    high, detectable (points, paired t-test at 80% power, two-sided 5%), needed (seeds for the observed
    difference) and verdict."""
    rows = []
    base = df[df.variant == against].set_index("seed")
    for v in [v for v in dict.fromkeys(df.variant) if v != against]:
        mine = df[df.variant == v].set_index("seed")
        for stat in PAIRED:
            both = mine[[stat]].join(base[[stat]].rename(columns={stat: "base"}), how="inner").dropna()
            a, b = both[stat].to_numpy(float), both["base"].to_numpy(float)
            if len(a) == 0:
                continue
            imp = paired_improvement(a, b)
            d = a - b
            sd = float(np.std(d, ddof=1)) if len(d) > 1 else np.nan
            need = seeds_needed(float(d.mean()), sd, paired=True)
            det = detectable_difference(sd, len(d), paired=True)
            said = verdict({"method": v, "baseline": against, "seeds": len(d), "baseline_seeds": len(d),
                            "separable": imp.separable, "p_low": imp.low, "detectable_points": det},
                           labels={v: v, against: against})
            rows.append({"variant": v, "statistic": stat, "seeds": len(d), "difference": float(d.mean()), "sd": sd,
                         "p": imp.p, "low": imp.low, "high": imp.high, "detectable": det,
                         "needed": float(np.ceil(need)) if np.isfinite(need) else np.nan, "verdict": said})
    return pd.DataFrame(rows)


def paired_report(p: pd.DataFrame, against: str = "ddpg") -> str:
    """The paired comparisons as a Markdown table."""
    if p.empty:
        return f"no variant shares a seed with {against}"
    num = lambda x, f: "–" if np.isnan(x) else f.format(x)  # noqa: E731
    lines = [f"against {against} on paired seeds (seed s of both): P(variant > {against}) = share of seeds won, "
             "ties one half, 95% bootstrap CI over seeds; power: paired t-test, 80%, two-sided 5%", "",
             "| variant | statistic | seeds | mean difference (points) | P(variant > ddpg) [95% CI] | verdict | "
             "SD of differences | detectable with these seeds | seeds for the observed difference |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in p.itertuples():
        lines.append(f"| {r.variant} | {PAIRED[r.statistic]} | {r.seeds} | {r.difference:+.1f} | {r.p:.2f} "
                     f"[{r.low:.2f}, {r.high:.2f}] | {r.verdict} | {num(r.sd, '{:.1f}')} | "
                     f"{num(r.detectable, '{:.1f}')} | {num(r.needed, '{:.0f}')} |")
    return "\n".join(lines)


def per_seed(df: pd.DataFrame, variant: str, against: str = "ddpg") -> str:
    """One variant beside ``against`` seed by seed, as a Markdown table (the pilots README's per-design
    tables): test_all of both and their difference, first / last 100, the three probes after the test,
    the variant's library size and MP share of the recorded evaluation steps, and both wall times."""
    mine, base = df[df.variant == variant].set_index("seed"), df[df.variant == against].set_index("seed")
    seeds = sorted(set(mine.index) & set(base.index))
    if not seeds:
        return f"no seed has summaries of both {variant} and {against}"
    pct = lambda x: "–" if pd.isna(x) else f"{x:.1f}%"  # noqa: E731
    wall = lambda x: "–" if x is None or pd.isna(x) else f"{x:.1f}"  # noqa: E731
    probes = lambda r: " / ".join(f"{r[f'probe_{p}']:.0f}" for p in PROBES)  # noqa: E731
    lines = [f"| seed | test_all: {variant} | {against} | difference | first / last 100: {variant} | {against} "
             f"| probes after the test (lane / left / U): {variant} | {against} | MPs | MPs drove (eval steps) "
             f"| wall min: {variant} / {against} |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in seeds:
        a, b = mine.loc[s], base.loc[s]
        diff = "–" if pd.isna(a.test_all) or pd.isna(b.test_all) else f"{a.test_all - b.test_all:+.1f}"
        drove = "–" if a.mp_steps is None or pd.isna(a.mp_steps) else f"{int(a.mp_steps)}%"
        lines.append(f"| {s} | {pct(a.test_all)} | {pct(b.test_all)} | {diff} | {a.test_first100} / {a.test_last100} "
                     f"| {b.test_first100} / {b.test_last100} | {probes(a)} | {probes(b)} | {a.n_mps} | {drove} "
                     f"| {wall(a.wall_min)} / {wall(b.wall_min)} |")
    return "\n".join(lines)


def all_variants(directory: Path = RESULTS) -> list[str]:
    """Every variant with a summary for seed 0 in ``directory`` (``ddpg`` last)."""
    names = sorted(f.stem.removeprefix("mp_pilot_") for f in directory.glob("mp_pilot_*.txt")
                   if "_seed" not in f.stem)
    return [n for n in names if n != "ddpg"] + (["ddpg"] if "ddpg" in names else [])


README = RESULTS / "README.md"
BLOCK = re.compile(r"(<!-- compare\.py (?P<args>[^>]*?) -->\n)(?P<body>.*?)(<!-- end of compare\.py (?P=args) -->)", re.S)


def block_table(args: str, directory: Path = RESULTS) -> list[str]:
    """The Markdown table rows a README block ``<!-- compare.py ARGS -->`` holds."""
    seeds = list(range(DEFAULT_SEEDS))
    if args == "--all":
        text = paired_report(paired(table(all_variants(directory), seeds, directory)))
    elif args.startswith("--per-seed ") and len(args.split()) == 2:
        variant = args.split()[1]
        text = per_seed(table([variant, "ddpg"], seeds, directory), variant)
    else:
        raise ValueError(f"unknown README block <!-- compare.py {args} --> (known: --all, --per-seed VARIANT)")
    return [line for line in text.splitlines() if line.startswith("|")]


def write_tables(text: str, directory: Path = RESULTS) -> str:
    """``text`` with the table of every ``compare.py`` block rewritten from the summaries in ``directory``:
    the block's first run of table rows is replaced (or, where it has none, the table opens the block)."""
    def one(m: re.Match) -> str:
        lines = m["body"].split("\n")
        rows = [i for i, line in enumerate(lines) if line.startswith("|")]
        first = rows[0] if rows else 0
        last = first
        while last + 1 < len(lines) and lines[last + 1].startswith("|"):
            last += 1
        lines[first:last + 1 if rows else first] = block_table(m["args"], directory)
        return m.group(1) + "\n".join(lines) + m.group(4)

    return BLOCK.sub(one, text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variants", nargs="*")
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(DEFAULT_SEEDS)),
                    help=f"the seeds to read (default 0-{DEFAULT_SEEDS - 1}: the rule's 10; a missing summary is skipped)")
    ap.add_argument("--dir", type=Path, default=RESULTS, help="where the pilot summaries are")
    ap.add_argument("--against", default="ddpg", help="the paired baseline (default: the flat-DDPG pilot)")
    ap.add_argument("--all", action="store_true", help="every variant with a summary in --dir")
    ap.add_argument("--per-seed", action="store_true",
                    help="also each variant beside --against seed by seed, as a Markdown table")
    ap.add_argument("--write-readme", action="store_true",
                    help="rewrite the tables of the pilots README (experiments/results/pilots/README.md) from the summaries")
    args = ap.parse_args(argv)
    if args.write_readme:
        try:
            text = README.read_text()
            new = write_tables(text)
        except (OSError, ValueError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        if new != text:
            atomic_write(README, lambda f: f.write(new.encode()))
        n = len(BLOCK.findall(text))
        print(f"{README}: {n} tables, {'rewritten' if new != text else 'already what the summaries give'}")
        return 0
    if args.all:
        args.variants = list(dict.fromkeys([*args.variants, *all_variants(args.dir)]))
    if not args.variants:
        print("error: name the variants to compare, or give --all", file=sys.stderr)
        return 2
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
    if args.against in set(df.variant) and len(set(df.variant)) > 1:
        print("\n" + paired_report(paired(df, args.against), args.against))
        if args.per_seed:
            for v in [v for v in dict.fromkeys(df.variant) if v != args.against]:
                print("\n" + per_seed(df, v, args.against))
    return 0


if __name__ == "__main__":
    sys.exit(main())
