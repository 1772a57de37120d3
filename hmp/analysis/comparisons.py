"""Which learners the saved runs separate (issue 28): per run four goal rates, their mean and IQM over runs
with bootstrap intervals, each learner's probability of improvement over flat DDPG, and a power statement
under every comparison (:mod:`hmp.analysis.stats` holds the definitions).

The four scores of a run (goal rates, 0-1):

- ``table2_goal``: Table II's, the greedy evaluation epochs after learning (one snapshot of the final policy);
- ``test_goal``: the mean over every epoch of the test stage (learning goes on; ``metrics.csv``);
- ``test_first100_goal``: the mean over the first 100 test epochs (reuse, ``reuse.md``);
- ``late_greedy_goal``: the mean ``goal`` of the greedy checkpoint evaluations (``RUN/greedy_evals.csv``)
  with ``test_epochs_done > T - 500``, T the test stage's epochs: the checkpoints of its last 500 epochs.
  Runs without that file have none (NaN) and the statistic is left out for them, saying so.

A comparison's verdict: "A beats B" only where the 95% interval of P(A > B) excludes 0.5; otherwise "not
separable with N seeds (smallest detectable difference: X points)".
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from .stats import (ALPHA, POWER, detectable_difference, improvement_probability, interval, pooled_sd,
                    seeds_needed)
from .table import METHOD_LABELS, METHOD_ORDER, seeds_label

__all__ = ["STATISTICS", "LATE_WINDOW_EPOCHS", "GREEDY_EVALS", "late_greedy_goal", "run_scores", "aggregates",
           "comparisons", "ordered_methods", "method_label", "verdict", "power_sentence", "comparisons_markdown"]

STATISTICS = {
    "table2_goal": "Table II goal (greedy evaluation epochs after learning)",
    "test_goal": "Test-stage goal (mean over every test epoch, learning)",
    "test_first100_goal": "Goal over the first 100 test epochs (reuse)",
    "late_greedy_goal": "Late-test greedy goal (greedy checkpoints of the last 500 test epochs)",
}
LATE_WINDOW_EPOCHS = 500
GREEDY_EVALS = "greedy_evals.csv"
BASELINE = "ddpg"


def _test_epochs(cfg: dict, test_stage: str = "test") -> int:
    for s in cfg["profile"]["stages"]:
        if s["name"] == test_stage:
            return int(s["epochs"])
    raise ValueError(f"the run's profile has no '{test_stage}' stage")


def late_greedy_goal(run: str | Path, test_stage: str = "test") -> float:
    """The run's late-test greedy goal (module docstring); NaN if the run has no ``greedy_evals.csv``.
    Raises ``ValueError`` for a file without the columns it needs or without a late checkpoint."""
    run = Path(run)
    f = run / GREEDY_EVALS
    if not f.is_file():
        return np.nan
    g = pd.read_csv(f)
    missing = {"test_epochs_done", "goal"} - set(g.columns)
    if missing:
        raise ValueError(f"{f}: no column(s) {sorted(missing)}")
    t = _test_epochs(json.loads((run / "config.json").read_text()), test_stage)
    late = g[g["test_epochs_done"] > t - LATE_WINDOW_EPOCHS]
    if late.empty:
        raise ValueError(f"{f}: no checkpoint after test epoch {t - LATE_WINDOW_EPOCHS} (the test stage has {t})")
    return float(late["goal"].mean())


def run_scores(runs: list[Path], metrics: pd.DataFrame, method: str | None = None) -> pd.DataFrame:
    """One row per run of a learner (a method with test-stage epochs): method, seed and the four scores.
    ``metrics`` is :func:`hmp.analysis.table.load_metrics` of ``runs``; ``method`` renames every run's
    method (a variant's column)."""
    where = {}
    for r in runs:
        cfg = json.loads((r / "config.json").read_text())
        where[(cfg["method"], int(cfg["seed"]))] = r
    rows = []
    for (m, seed), g in metrics.groupby(["method", "seed"]):
        test = g[g["stage"] == "test"].sort_values("stage_epoch")
        if test.empty:
            continue  # a reference driver: evaluation epochs only
        ev = g[g["stage"] == "eval"]
        rows.append({"method": method or m, "seed": int(seed),
                     "table2_goal": ev["goal"].mean() if len(ev) else np.nan,
                     "test_goal": test["goal"].mean(),
                     "test_first100_goal": test[test["stage_epoch"] < 100]["goal"].mean(),
                     "late_greedy_goal": late_greedy_goal(where[(m, seed)])})
    return pd.DataFrame(rows, columns=["method", "seed", *STATISTICS])


def ordered_methods(scores: pd.DataFrame) -> list[str]:
    present = list(dict.fromkeys(scores["method"]))
    return [m for m in METHOD_ORDER if m in present] + [m for m in present if m not in METHOD_ORDER]


def aggregates(scores: pd.DataFrame) -> pd.DataFrame:
    """Tidy: statistic, method, seeds, mean, mean_low, mean_high, iqm, iqm_low, iqm_high, sd (over seeds;
    rates 0-1)."""
    rows = []
    for stat in STATISTICS:
        for m in ordered_methods(scores):
            v = scores.loc[scores["method"] == m, stat].dropna().to_numpy()
            mean, iqm = interval(v, "mean"), interval(v, "iqm")
            rows.append({"statistic": stat, "method": m, "seeds": len(v), "mean": mean[0], "mean_low": mean[1],
                         "mean_high": mean[2], "iqm": iqm[0], "iqm_low": iqm[1], "iqm_high": iqm[2],
                         "sd": float(np.std(v, ddof=1)) if len(v) > 1 else np.nan})
    return pd.DataFrame(rows)


def comparisons(scores: pd.DataFrame, baseline: str = BASELINE) -> pd.DataFrame:
    """Tidy: every other learner against ``baseline`` on each statistic: P(method > baseline) with its
    interval, the difference of means and, in points (0-100), the pooled seed SD, the smallest difference
    the present seeds detect at 80% power and the seeds per learner the observed difference needs."""
    rows = []
    if baseline not in set(scores["method"]):
        return pd.DataFrame()
    for stat in STATISTICS:
        y = scores.loc[scores["method"] == baseline, stat].dropna().to_numpy()
        for m in ordered_methods(scores):
            if m == baseline:
                continue
            x = scores.loc[scores["method"] == m, stat].dropna().to_numpy()
            imp = improvement_probability(x, y)
            row = {"statistic": stat, "method": m, "baseline": baseline, "seeds": len(x), "baseline_seeds": len(y),
                   "p_improvement": imp.p, "p_low": imp.low, "p_high": imp.high, "separable": imp.separable,
                   "difference_points": np.nan, "sd_points": np.nan, "detectable_points": np.nan,
                   "seeds_needed": np.nan}
            if len(x) > 1 and len(y) > 1:
                sd = 100 * pooled_sd(np.std(x, ddof=1), np.std(y, ddof=1), len(x), len(y))
                diff = 100 * (x.mean() - y.mean())
                need = seeds_needed(diff, sd)
                row.update(difference_points=diff, sd_points=sd,
                           detectable_points=detectable_difference(sd, len(x), len(y)),
                           seeds_needed=float(math.ceil(need)) if np.isfinite(need) else np.nan)
            rows.append(row)
    return pd.DataFrame(rows)


def method_label(m: str, labels: dict | None = None) -> str:
    return (labels or {}).get(m, METHOD_LABELS.get(m, m))


def verdict(row, labels: dict | None = None) -> str:
    """"A beats B" where the interval of P(A > B) excludes 0.5, else "not separable with N seeds (smallest
    detectable difference: X points)"."""
    a, b = method_label(row["method"], labels), method_label(row["baseline"], labels)
    if row["seeds"] == 0 or row["baseline_seeds"] == 0:
        return "no scores"
    if row["separable"]:
        return f"{a} beats {b}" if row["p_low"] > 0.5 else f"{b} beats {a}"
    n = min(int(row["seeds"]), int(row["baseline_seeds"]))
    x = row["detectable_points"]
    return f"not separable with {seeds_label(n)} (smallest detectable difference: " + (
        "none from one seed" if np.isnan(x) else "over 100 points" if x > 100 else f"{x:.0f} points") + ")"


def power_sentence(row) -> str:
    """The power statement of one comparison, in words."""
    if np.isnan(row["sd_points"]):
        return "too few seeds for a power statement"
    need = row["seeds_needed"]
    return (f"pooled seed SD {row['sd_points']:.1f} points: {row['seeds']} and {row['baseline_seeds']} seeds detect "
            f"{row['detectable_points']:.1f} points at {POWER:.0%} power (two-sided t-test, {ALPHA:.0%}); "
            f"the observed {row['difference_points']:+.1f} needs "
            + ("–" if np.isnan(need) else "more than 10,000 seeds per learner" if need > 10_000
               else f"{need:.0f} seeds per learner"))


def _ci(v, lo, hi) -> str:
    return "–" if np.isnan(v) else f"{100 * v:.1f} [{100 * lo:.1f}, {100 * hi:.1f}]"


def comparisons_markdown(agg: pd.DataFrame, comp: pd.DataFrame, provenance: str = "",
                         labels: dict | None = None) -> str:
    """``comparisons.md``: for each statistic, the aggregates per learner and the comparisons with DDPG."""
    lines = ["## Decisive comparisons: IQM, mean and the probability of improvement over flat DDPG", "",
             "Goal rates in points (0-100); 95% percentile bootstrap intervals over runs (rliable's definitions, "
             "`hmp.analysis.stats`). *P(A > DDPG)*: the chance that a random run of A scores above a random run of "
             "DDPG (ties one half). \"A beats B\" only where its interval excludes 0.5. Power: two-sided t-test at "
             f"5%, {POWER:.0%} power, from the pooled seed SD.", ""]
    for stat, title in STATISTICS.items():
        a = agg[agg["statistic"] == stat]
        lines += [f"### {title}", ""]
        if a.empty or a["seeds"].sum() == 0:
            lines += [f"Left out: no run has it (`RUN/{GREEDY_EVALS}`: the runs predate the greedy checkpoint "
                      "evaluations of the test stage)." if stat == "late_greedy_goal" else "Left out: no run has it.",
                      ""]
            continue
        without = [m for m in a[a["seeds"] == 0]["method"]]
        lines += ["| | seeds | mean | IQM | seed SD |", "|---|---|---|---|---|"]
        for r in a[a["seeds"] > 0].itertuples():
            lines.append(f"| {method_label(r.method, labels)} | {r.seeds} | {_ci(r.mean, r.mean_low, r.mean_high)} | "
                         f"{_ci(r.iqm, r.iqm_low, r.iqm_high)} | "
                         + ("–" if np.isnan(r.sd) else f"{100 * r.sd:.1f}") + " |")
        if without:
            lines.append("")
            reason = f": no run of it has `{GREEDY_EVALS}`." if stat == "late_greedy_goal" else ": no scores."
            lines.append("Left out for " + ", ".join(method_label(m, labels) for m in without) + reason)
        c = comp[(comp["statistic"] == stat) & (comp["seeds"] > 0) & (comp["baseline_seeds"] > 0)] \
            if not comp.empty else comp
        if len(c):
            lines += ["", "| | P(A > DDPG) [95% CI] | difference of means (points) | verdict | power |",
                      "|---|---|---|---|---|"]
            for _, r in c.iterrows():
                lines.append(f"| {method_label(r['method'], labels)} | {r['p_improvement']:.2f} [{r['p_low']:.2f}, "
                             f"{r['p_high']:.2f}] | " + ("–" if np.isnan(r["difference_points"])
                                                        else f"{r['difference_points']:+.1f}")
                             + f" | {verdict(r, labels)} | {power_sentence(r)} |")
        lines.append("")
    if provenance:
        lines.append(provenance)
    return "\n".join(lines) + "\n"
