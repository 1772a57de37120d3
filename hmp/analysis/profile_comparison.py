"""What the curriculum buys (issue 32): each learner's runs through the staged profile (``full``: 1600 offline
epochs, then 1000 test epochs, then 200 evaluation epochs) beside its runs through ``direct`` (1000 learning
epochs on the test setting, then the same 200 evaluation epochs), on **paired seeds**.

The inputs are two score tables (``run_scores.csv`` of ``hmp table``, :func:`hmp.analysis.comparisons.run_scores`:
one row per run, goal rates 0-1). Seed s of ``direct`` plays the episodes of seed s's test stage in ``full``
(``epoch_seed_offset``), so seed s of one profile is paired with seed s of the other, over the seeds both
have. Per learner and statistic: the means over those seeds, their difference in points, P(staged > direct)
= the share of those seeds on which the staged run scores higher (ties one half) with its 95% bootstrap
interval (:func:`hmp.analysis.stats.paired_improvement`), the smallest difference the seeds detect (paired
t-test, :func:`hmp.analysis.stats.detectable_difference`) and the verdict of
:func:`hmp.analysis.comparisons.verdict` ("beats" only where the interval excludes 0.5 with seeds enough,
else "not separable with N seeds ...").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .comparisons import STATISTICS, method_label, ordered_methods, verdict
from .stats import POWER, detectable_difference, paired_improvement

__all__ = ["COMPARED", "SCORES_FILE", "read_scores", "staged_scores", "paired_scores", "profile_comparison",
           "profile_comparison_markdown"]

COMPARED = ("test_goal", "test_first100_goal", "table2_goal", "late_greedy_goal")  # in this order
SCORES_FILE = "run_scores.csv"
COLUMNS = ["method", "statistic", "staged_seeds", "direct_seeds", "paired_seeds", "seed_ids", "staged_mean",
           "direct_mean", "difference_points", "sd_difference_points", "p_staged_better", "p_low", "p_high",
           "separable", "detectable_points", "verdict"]


def read_scores(folder: str | Path) -> pd.DataFrame:
    """``folder/run_scores.csv``; ``FileNotFoundError`` naming what is missing (the folder or the file)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no results folder {folder}")
    f = folder / SCORES_FILE
    if not f.is_file():
        raise FileNotFoundError(f"no {SCORES_FILE} in {folder} (`hmp table` writes it beside the runs folder it reads)")
    return pd.read_csv(f)


def staged_scores(tables: list[pd.DataFrame], direct: pd.DataFrame) -> pd.DataFrame:
    """One staged score table from several (folders of staged runs made at different times: reruns with greedy
    checkpoints for some seeds of some learners, a sweep for the rest): each (learner, seed) comes from the
    first table that has it, so no seed is scored twice. The first table gives all its rows; a later one only
    learners the ``direct`` table has (a sweep's other learners have nothing to pair with)."""
    if not tables:
        raise ValueError("no staged score table")
    pairable = set(direct["method"])
    later = [t.loc[t["method"].isin(pairable)] for t in tables[1:]]
    return (pd.concat([tables[0], *later], ignore_index=True)
            .drop_duplicates(["method", "seed"], keep="first").reset_index(drop=True))


def compared_statistics(staged: pd.DataFrame, direct: pd.DataFrame) -> list[str]:
    """The statistics of :data:`COMPARED` that both tables have a column for."""
    return [s for s in COMPARED if s in staged.columns and s in direct.columns]


def paired_scores(staged: pd.DataFrame, direct: pd.DataFrame, method: str, statistic: str) -> pd.DataFrame:
    """Index seed, columns staged and direct: ``method``'s ``statistic`` on the seeds both tables score."""
    def side(t: pd.DataFrame, name: str) -> pd.Series:
        return t.loc[t["method"] == method].set_index("seed")[statistic].rename(name)

    return pd.concat([side(staged, "staged"), side(direct, "direct")], axis=1, join="inner").dropna().sort_index()


def _paired_row(both: pd.DataFrame) -> dict:
    """The numbers of one comparison from its paired scores (rates 0-1 in, points out where named so)."""
    imp = paired_improvement(both["staged"].to_numpy(), both["direct"].to_numpy())
    d_points = 100 * (both["staged"] - both["direct"]).to_numpy()
    sd = float(np.std(d_points, ddof=1)) if len(d_points) > 1 else np.nan
    return {"paired_seeds": len(both), "seed_ids": " ".join(str(int(s)) for s in both.index),
            "staged_mean": both["staged"].mean(), "direct_mean": both["direct"].mean(),
            "difference_points": float(d_points.mean()) if len(both) else np.nan, "sd_difference_points": sd,
            "p_staged_better": imp.p, "p_low": imp.low, "p_high": imp.high, "separable": imp.separable,
            "detectable_points": detectable_difference(sd, len(both), paired=True)}


def _verdict(row: dict) -> str:
    """:func:`hmp.analysis.comparisons.verdict` of staged against direct, or why there is none."""
    if not row["staged_seeds"] or not row["direct_seeds"]:
        return f"only {'staged' if row['staged_seeds'] else 'direct'} runs: no comparison"
    if not row["paired_seeds"]:
        return "no seed scored in both: no comparison"
    m = method_label(row["method"])
    labels = {"staged": f"staged {m}", "direct": f"direct {m}"}
    return verdict({**row, "method": "staged", "baseline": "direct", "seeds": row["paired_seeds"],
                    "baseline_seeds": row["paired_seeds"]}, labels)


def profile_comparison(staged: pd.DataFrame, direct: pd.DataFrame) -> pd.DataFrame:
    """Tidy, one row per learner (in either table, hmp's order) and statistic (:func:`compared_statistics`): the runs
    of each side, the paired seeds and their ids, the means over them (rates 0-1), the difference of means
    and the SD of the per-seed differences (points, staged - direct), P(staged > direct) with its
    interval and separability, the smallest detectable difference (points) and the verdict. A learner in
    one table only keeps its rows, with NaN numbers and a verdict saying so."""
    rows = []
    methods = ordered_methods(pd.concat([staged[["method"]], direct[["method"]]]))
    for m in methods:
        for stat in compared_statistics(staged, direct):
            row = {"method": m, "statistic": stat,
                   "staged_seeds": int(staged.loc[staged["method"] == m, stat].notna().sum()),
                   "direct_seeds": int(direct.loc[direct["method"] == m, stat].notna().sum())}
            row.update(_paired_row(paired_scores(staged, direct, m, stat)))
            row["verdict"] = _verdict(row)
            rows.append(row)
    return pd.DataFrame(rows, columns=COLUMNS)


def _points(rate: float) -> str:
    return "–" if np.isnan(rate) else f"{100 * rate:.1f}"


def _p_cell(r) -> str:
    return "–" if np.isnan(r.p_staged_better) else f"{r.p_staged_better:.2f} [{r.p_low:.2f}, {r.p_high:.2f}]"


def profile_comparison_markdown(comp: pd.DataFrame, provenance: str = "") -> str:
    """``staged_vs_direct.md``: the rows of :func:`profile_comparison` as one table, then the provenance."""
    lines = ["## Staged (`full`) beside direct, per learner, on paired seeds", "",
             "Goal rates in points (0-100), means over the paired seeds (seed s of both profiles: the same test "
             "episodes). *P(staged > direct)*: the share of those seeds on which the staged run scores higher "
             "(ties one half), 95% bootstrap interval over seeds. \"Beats\" only where that interval excludes 0.5 "
             "with 6 paired seeds or more; the detectable difference: paired t-test, two-sided 5%, "
             f"{POWER:.0%} power, from the SD of the per-seed differences.", "",
             "| learner | statistic | runs staged / direct | paired seeds | staged | direct | "
             "staged − direct (points) | P(staged > direct) [95% CI] | verdict |", "|---" * 9 + "|"]
    for r in comp.itertuples():
        seeds = f"{r.paired_seeds} ({r.seed_ids})" if r.paired_seeds else "0"
        diff = "–" if np.isnan(r.difference_points) else f"{r.difference_points:+.1f}"
        lines.append(f"| {method_label(r.method)} | {STATISTICS[r.statistic]} | {r.staged_seeds} / {r.direct_seeds} | "
                     f"{seeds} | {_points(r.staged_mean)} | {_points(r.direct_mean)} | {diff} | {_p_cell(r)} | "
                     f"{r.verdict} |")
    if provenance:
        lines += ["", provenance]
    return "\n".join(lines) + "\n"
