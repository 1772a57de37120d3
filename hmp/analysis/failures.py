"""Where each method falls short of the ceiling (issue 40): the evaluation epochs split by subtask x (its
vehicle moves, it stays), with the goal, collision and time-out rate of each cell, which vehicle the host
hit, and how fast the host entered each conflict zone.

Read from a run's saved files only:

- ``metrics.csv`` (the evaluation epochs): presence, moved, outcome;
- ``robustness/none.csv`` (``hmp robustness``: the same episodes, replayed from the policy): the vehicle
  each collision was with, where it exists;
- ``failures/conflict_entry.csv`` (``python experiments/conflict_entry.py``: the same episodes again): the
  host's speed when its front came within :data:`hmp.env.sensed.CONFLICT_ENTRY_M` of each subtask's
  conflict point, where it exists.

Every rate is the mean over seeds of each seed's rate, with a 95% bootstrap interval (``table.mean_ci``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from hmp.env.sensed import CONFLICT_ENTRY_M

from .table import METHOD_LABELS, METHOD_ORDER, SUBTASKS, mean_ci

HIT = ("lane_change", "left_turn", "u_turn", "offroad", "background")
SITUATION_LABELS = {"lane_change": "lane change", "left_turn": "left turn", "u_turn": "U-turn"}


def _eval_rows(metrics: pd.DataFrame) -> pd.DataFrame:
    return metrics[metrics["stage"] == "eval"]


def _extra(runs: list[Path], rel: str, columns: list[str], names: dict[Path, str]) -> pd.DataFrame:
    """One per-episode file of each run (``rel`` under the run), keyed by method (``names``: a variant's runs
    go by the variant's name, as in the metrics), seed and epoch."""
    frames = []
    for r in runs:
        f = r / rel
        if not f.is_file():
            continue
        cfg = json.loads((r / "config.json").read_text())
        df = pd.read_csv(f, keep_default_na=False)
        keep = [c for c in columns if c in df.columns]
        frames.append(df[["epoch", *keep]].assign(method=names.get(r, cfg["method"]), seed=int(cfg["seed"])))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["method", "seed", "epoch"])


def episode_table(runs: list[Path], metrics: pd.DataFrame, names: dict[Path, str] | None = None) -> pd.DataFrame:
    """The evaluation epochs with the collided vehicle (``hit``; "" for none, "unknown" where the run has
    no replay of its evaluation) and the entry speeds where they were measured; ``names``: the method name
    of runs that go by another one in ``metrics`` (a variant's)."""
    ev = _eval_rows(metrics).copy()
    hits = _extra(runs, "robustness/none.csv", ["collided_with"], names or {})
    entry_cols = [f"{n}_entry_speed_mps" for n in SUBTASKS]
    entries = _extra(runs, "failures/conflict_entry.csv", entry_cols, names or {})
    ev = ev.merge(hits, on=["method", "seed", "epoch"], how="left")
    ev = ev.merge(entries, on=["method", "seed", "epoch"], how="left")
    if "collided_with" not in ev:
        ev["collided_with"] = np.nan
    known = ev["collided_with"].notna()  # the run has a replay of its evaluation epochs
    hit = ev["collided_with"].astype(object).fillna("").astype(str)
    hit = hit.where(~hit.str.startswith("bg"), "background")
    hit = hit.where(ev["collision_kind"].astype(object).fillna("").astype(str) != "offroad", "offroad")
    ev["hit"] = hit.where(ev["collision"] == 1, "").where(known, "unknown")
    for c in entry_cols:
        if c not in ev:
            ev[c] = np.nan
    return ev


def failure_table(episodes: pd.DataFrame) -> pd.DataFrame:
    """Tidy: method, subtask, vehicle ("moves"/"stays"), statistic, mean, ci_low, ci_high, seeds, episodes."""
    out = []
    for (method, n, moved), g in _cells(episodes):
        per_seed = g.groupby("seed")
        stats = {"goal": per_seed["goal"].mean(), "collision": per_seed["collision"].mean(),
                 "timeout": per_seed["timeout"].mean(), "passed": per_seed[f"{n}_passed"].mean()}
        known = g[g["hit"] != "unknown"]
        if len(known):
            ks = known.groupby("seed")
            for v in HIT:
                stats[f"hit_{v}"] = ks["hit"].apply(lambda h, v=v: float((h == v).mean()))
        speed = pd.to_numeric(g[f"{n}_entry_speed_mps"], errors="coerce")
        if speed.notna().any():
            stats["entry_speed_mps"] = g.assign(s=speed).groupby("seed")["s"].mean()
        for stat, values in stats.items():
            m, lo, hi = mean_ci(values.to_numpy())
            out.append({"method": method, "subtask": n, "vehicle": "moves" if moved else "stays", "statistic": stat,
                        "mean": m, "ci_low": lo, "ci_high": hi, "seeds": int(values.notna().sum()), "episodes": len(g)})
    return pd.DataFrame(out)


def _cells(episodes: pd.DataFrame):
    for method, gm in episodes.groupby("method"):
        for n in SUBTASKS:
            present = gm[gm[f"{n}_present"] == 1]
            for moved in (1, 0):
                g = present[present[f"{n}_moved"] == moved]
                if len(g):
                    yield (method, n, moved), g


def _ordered(methods) -> list[str]:
    present = set(methods)
    return [m for m in METHOD_ORDER if m in present] + sorted(present - set(METHOD_ORDER))


def _cell(t: pd.DataFrame, method: str, n: str, vehicle: str, stat: str, pct: bool = True) -> str:
    r = t[(t["method"] == method) & (t["subtask"] == n) & (t["vehicle"] == vehicle) & (t["statistic"] == stat)]
    if r.empty or np.isnan(r["mean"].iloc[0]):
        return "–"
    m, lo, hi = (float(r[c].iloc[0]) for c in ("mean", "ci_low", "ci_high"))
    if pct:
        return f"{100 * m:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]"
    return f"{m:.2f} [{lo:.2f}, {hi:.2f}]"


def failures_markdown(t: pd.DataFrame, labels: dict[str, str] | None = None, provenance: str = "") -> str:
    names = {**METHOD_LABELS, **(labels or {})}
    methods = _ordered(t["method"].unique())
    head = "| situation | " + " | ".join(names.get(m, m) for m in methods) + " |"
    sep = "|---" * (len(methods) + 1) + "|"
    lines = ["## Where each method fails: the evaluation epochs by subtask x (its vehicle moves, it stays)", "",
             "Goal rate in the evaluation epochs where the subtask is present and its vehicle moves (or stays), mean "
             "over seeds [95% bootstrap CI]; the other subtasks are drawn as in the test setting. The causal rule is "
             "the ceiling a learner can reach; the gap in each row is where a learner falls short.", "", head, sep]
    rows = [(n, v) for n in SUBTASKS for v in ("moves", "stays")]
    for n, v in rows:
        lines.append(f"| {SITUATION_LABELS[n]}, vehicle {v} | "
                     + " | ".join(_cell(t, m, n, v, "goal") for m in methods) + " |")
    lines += ["", "### Collision and time-out rate in the same cells", "", head, sep]
    for n, v in rows:
        lines.append(f"| {SITUATION_LABELS[n]}, vehicle {v}: collision | "
                     + " | ".join(_cell(t, m, n, v, "collision") for m in methods) + " |")
    for n, v in rows:
        lines.append(f"| {SITUATION_LABELS[n]}, vehicle {v}: time-out | "
                     + " | ".join(_cell(t, m, n, v, "timeout") for m in methods) + " |")
    if (t["statistic"] == "hit_left_turn").any():
        lines += ["", "### Which vehicle the host hit, where this subtask's vehicle moves (share of those episodes)",
                  "", "From `robustness/none.csv`, the run's evaluation epochs replayed from its policy.", "",
                  head, sep]
        for n in SUBTASKS:
            for v in HIT:
                stat = f"hit_{v}"
                if not ((t["statistic"] == stat) & (t["mean"] > 0)).any():
                    continue
                lines.append(f"| {SITUATION_LABELS[n]} moves: hit {SITUATION_LABELS.get(v, v)} | "
                             + " | ".join(_cell(t, m, n, "moves", stat) for m in methods) + " |")
    if (t["statistic"] == "entry_speed_mps").any():
        lines += ["", f"### The host's speed (m/s) when its front comes within {CONFLICT_ENTRY_M:g} m of the conflict point",
                  "", "From `failures/conflict_entry.csv` (`python experiments/conflict_entry.py`); episodes that "
                  "ended before it count as not reached and are left out.", "", head, sep]
        for n, v in rows:
            lines.append(f"| {SITUATION_LABELS[n]}, vehicle {v} | "
                         + " | ".join(_cell(t, m, n, v, "entry_speed_mps", pct=False) for m in methods) + " |")
    if provenance:
        lines += ["", provenance]
    return "\n".join(lines) + "\n"


def failures_figure(t: pd.DataFrame, path: Path, labels: dict[str, str] | None = None) -> None:
    """Goal rate per situation (subtask x moves/stays), one bar per method, with the interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = {**METHOD_LABELS, **(labels or {})}
    methods = _ordered(t["method"].unique())
    rows = [(n, v) for n in SUBTASKS for v in ("moves", "stays")]
    goal = t[t["statistic"] == "goal"].set_index(["method", "subtask", "vehicle"])
    fig, ax = plt.subplots(figsize=(11, 4.2))
    w = 0.8 / max(len(methods), 1)
    x = np.arange(len(rows))
    for i, m in enumerate(methods):
        vals = [goal.loc[(m, n, v)] if (m, n, v) in goal.index else None for n, v in rows]
        mean = np.array([np.nan if r is None else 100 * r["mean"] for r in vals])
        lo = np.array([np.nan if r is None else 100 * r["ci_low"] for r in vals])
        hi = np.array([np.nan if r is None else 100 * r["ci_high"] for r in vals])
        ax.bar(x + (i - (len(methods) - 1) / 2) * w, mean, w, yerr=[mean - lo, hi - mean], capsize=2,
               label=names.get(m, m))
    ax.set_xticks(x, [f"{SITUATION_LABELS[n]}\nvehicle {v}" for n, v in rows])
    ax.set_ylabel("goal in these evaluation epochs (%)")
    ax.set_xlabel("situation (the subtask present, its vehicle moving or staying)")
    ax.set_ylim(0, 105)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_title("Where each method fails (bars: mean over seeds; whiskers: 95% bootstrap CI)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_failures(runs: list[Path], metrics: pd.DataFrame, out: Path, provenance: str = "",
                   labels: dict[str, str] | None = None, names: dict[Path, str] | None = None) -> pd.DataFrame:
    """failures.csv (tidy), failures.md and fig_failures.png under ``out``; returns the table."""
    t = failure_table(episode_table(runs, metrics, names))
    if t.empty:
        return t
    t.to_csv(out / "failures.csv", index=False)
    (out / "failures.md").write_text(failures_markdown(t, labels, provenance))
    failures_figure(t, out / "fig_failures.png", labels)
    return t


__all__ = ["episode_table", "failure_table", "failures_figure", "failures_markdown", "write_failures"]
