"""The figures of the decisive comparisons (issue 28), from :func:`hmp.analysis.comparisons.run_scores`:
performance profiles (rliable's score distributions) and a per-seed strip plot beside Table II."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .comparisons import STATISTICS, method_label, ordered_methods  # noqa: E402
from .stats import iqm, performance_profile  # noqa: E402

__all__ = ["figure_profiles", "figure_seeds"]

COLORS = {"mps": "tab:red", "ddpg": "tab:blue", "qlearning": "tab:green"}
EXTRA_COLORS = ("tab:purple", "tab:orange", "tab:brown", "tab:gray")
SHORT = {"table2_goal": "Table II goal", "test_goal": "test-stage goal (all epochs)",
         "test_first100_goal": "first 100 test epochs", "late_greedy_goal": "late-test greedy goal"}


def _colors(methods: list[str]) -> dict[str, str]:
    extra = iter(EXTRA_COLORS * 4)
    return {m: COLORS.get(m) or next(extra) for m in methods}


def _short(m: str, labels: dict | None) -> str:
    return method_label(m, labels).split(" (")[0]  # a variant's without its note


def _present(scores: pd.DataFrame) -> list[str]:
    return [s for s in STATISTICS if scores[s].notna().any()]


def figure_profiles(scores: pd.DataFrame, path: Path, labels: dict | None = None) -> Path:
    """One panel per statistic that some run has: the share of runs whose goal rate exceeds tau, with its
    95% bootstrap band over runs."""
    stats_ = _present(scores)
    methods = ordered_methods(scores)
    col = _colors(methods)
    taus = np.linspace(0, 1, 101)
    fig, axes = plt.subplots(1, len(stats_), figsize=(3.6 * len(stats_), 3.2), squeeze=False, sharey=True)
    handles = {}
    for ax, s in zip(axes[0], stats_):
        missing = []
        for m in methods:
            v = scores.loc[scores["method"] == m, s].dropna().to_numpy()
            if not len(v):
                missing.append(_short(m, labels))
                continue
            prof, lo, hi = performance_profile(v, taus)
            (line,) = ax.plot(100 * taus, prof, color=col[m])
            handles.setdefault(m, (line, f"{_short(m, labels)} ({len(v)} runs)"))
            ax.fill_between(100 * taus, lo, hi, color=col[m], alpha=0.15)
        ax.set(xlabel="goal rate tau (%)", title=SHORT[s], xlim=(30, 100))
        ax.grid(alpha=0.3)
        if missing:  # a statistic some runs lack (e.g. greedy checkpoint evaluations, made only since issue 28)
            why = ("their runs made no greedy checkpoint\nevaluations" if s == "late_greedy_goal" else "not in their runs")
            ax.text(0.03, 0.03, f"not shown ({why}):\n" + "; ".join(missing), transform=ax.transAxes, fontsize=6,
                    va="bottom", ha="left", color="0.3", bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
    axes[0][0].set_ylabel("share of runs with goal > tau")
    ordered = [handles[m] for m in methods if m in handles]
    fig.legend([h for h, _ in ordered], [t for _, t in ordered], fontsize=7, loc="lower center",
               ncol=min(len(ordered), 6), frameon=False)  # outside the panels: it covers no curve
    fig.suptitle("Performance profiles over runs (95% bootstrap bands; rliable's score distributions)", fontsize=10)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def figure_seeds(scores: pd.DataFrame, path: Path, labels: dict | None = None) -> Path:
    """Each seed's goal rate per learner, one panel per statistic, with the mean (bar) and the IQM (diamond)."""
    stats_ = _present(scores)
    methods = ordered_methods(scores)
    col = _colors(methods)
    fig, axes = plt.subplots(1, len(stats_), figsize=(3.6 * len(stats_), 3.4), squeeze=False, sharey=True)
    for ax, s in zip(axes[0], stats_):
        for i, m in enumerate(methods):
            g = scores[scores["method"] == m].dropna(subset=[s]).sort_values("seed")
            if g.empty:
                continue
            v = 100 * g[s].to_numpy()
            jitter = np.linspace(-0.15, 0.15, len(v)) if len(v) > 1 else np.zeros(1)
            ax.scatter(i + jitter, v, color=col[m], s=18, zorder=3)
            for x, y, seed in zip(i + jitter, v, g["seed"]):
                ax.annotate(str(int(seed)), (x, y), fontsize=6, xytext=(3, 0), textcoords="offset points")
            ax.hlines(v.mean(), i - 0.3, i + 0.3, color=col[m], lw=2)
            ax.scatter([i], [iqm(v)], marker="D", facecolor="none", edgecolor="k", s=30, zorder=4)
        ax.set_xticks(range(len(methods)), [_short(m, labels) for m in methods], rotation=25, ha="right", fontsize=7)
        ax.set_title(SHORT[s], fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    axes[0][0].set_ylabel("goal rate (%)")
    fig.suptitle("Goal per seed (numbers: seeds; bar: mean; diamond: IQM)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
