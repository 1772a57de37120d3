"""Table II from saved run directories (DESIGN §6): success per subtask (cumulative, as the paper's
decreasing columns imply) and at the goal over the evaluation epochs, mean over seeds with a 95%
bootstrap interval (scipy.stats.bootstrap), the paper's number beside each; beneath it, success
conditional on the subtask being present, and the collision and time-out rates."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import bootstrap

from hmp.input_errors import NoRunsError

SUBTASKS = ("lane_change", "left_turn", "u_turn")
ROW_LABELS = {"lane_change": "Other vehicles change lane", "left_turn": "Unprotected left turn",
              "u_turn": "Other vehicles turn around", "goal": "Goal", "return": "Mean return (eqs. 9-13)"}
METHOD_LABELS = {"mps": "MPs", "ddpg": "DDPG", "qlearning": "Q Learning", "td3": "TD3 (reference learner)",
                 "sac": "SAC (reference learner)",
                 "blind": "Blind cruise (reference)", "privileged": "Privileged yielding (reference)",
                 "causal": "Causal yielding (reference, sees all)",
                 "causal-nearest": "Causal yielding (reference, sees the nearest)",
                 "imitation": "Imitation of the causal rule (DAgger; not a learner)"}
REFERENCE_DRIVERS = ("blind", "privileged", "causal", "causal-nearest")
# the learners, then the reference drivers, then the imitation bound
METHOD_ORDER = ("mps", "ddpg", "qlearning", "td3", "sac", *REFERENCE_DRIVERS, "imitation")
PAPER_TABLE2 = {  # He et al., ITSC 2022, Table II (3 runs, 200 evaluation epochs)
    "mps": {"lane_change": 0.71, "left_turn": 0.68, "u_turn": 0.40, "goal": 0.40},
    "ddpg": {"lane_change": 0.50, "left_turn": 0.49, "u_turn": 0.28, "goal": 0.28},
    "qlearning": {"lane_change": 0.58, "left_turn": 0.55, "u_turn": 0.27, "goal": 0.27},
}


REFERENCE_NOTE = (
    "The reference columns are not learners; they drive the same evaluation epochs (seeds) and bracket the table: "
    "*blind cruise* holds a set speed (5 m/s unless the profile says otherwise; config.json records it) and perceives "
    "nothing, the floor; *privileged yielding* reads every vehicle's true path, speed and trigger state from the "
    "simulation, which no learner sees, and yields by gap acceptance; *causal yielding* is the same rule from what is "
    "public or sensed (the map, the scripted paths, the scenario's ranges and trigger distances, poses and speeds; "
    "never an episode's draw), the ceiling a learner is measured against, reading every vehicle or only the nearest "
    "one, as the 8-d observation does (`hmp.reference`). The *imitation* column is Table I's actor trained by "
    "DAgger on the causal rule (sees the nearest), evaluated greedily: whether the network and the observation can "
    "express the ceiling, not a learner (docs/scenario.md).")


def seeds_label(n: int) -> str:
    """``"1 seed"``, ``"5 seeds"``: the count in a column head."""
    return f"{n} seed{'' if n == 1 else 's'}"


def find_runs(root: str | Path, finished_only: bool = False) -> list[Path]:
    """Run directories (config.json + metrics.csv) under ``root``; with ``finished_only`` those with DONE."""
    root = Path(root)
    if not root.is_dir():
        raise NoRunsError(f"{root}: no such directory")
    runs = sorted(p.parent for p in root.rglob("config.json") if (p.parent / "metrics.csv").is_file()
                  and (not finished_only or (p.parent / "DONE").is_file()))
    if not runs:
        raise NoRunsError(f"{root}: no {'finished ' if finished_only else ''}run directories (config.json + "
                          f"metrics.csv{' + DONE' if finished_only else ''}) under it")
    return runs


def load_metrics(runs: list[Path]) -> pd.DataFrame:
    """All runs' metrics in one table with ``method`` and ``seed`` columns; two runs of the same
    (method, seed) are an error (they would be averaged as if they were one)."""
    frames, seen = [], {}
    for r in runs:
        cfg = json.loads((r / "config.json").read_text())
        key = (cfg["method"], int(cfg["seed"]))
        if key in seen:
            raise ValueError(f"two runs of {key[0]} seed {key[1]}: {seen[key]} and {r}; point at one sweep")
        seen[key] = r
        df = pd.read_csv(r / "metrics.csv")
        df["method"], df["seed"] = cfg["method"], int(cfg["seed"])
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def per_seed_rates(metrics: pd.DataFrame, eval_stage: str = "eval") -> pd.DataFrame:
    """One row per (method, seed): the evaluation-epoch rates."""
    ev = metrics[metrics["stage"] == eval_stage]
    if ev.empty:
        raise NoRunsError(f"no '{eval_stage}' epochs in the metrics: have the runs finished?")
    rows = []
    for (method, seed), g in ev.groupby(["method", "seed"]):
        reached = g[g["goal"] == 1]
        row = {"method": method, "seed": seed, "epochs": len(g), "goal": g["goal"].mean(), "return": g["return"].mean(),
               "collision": g["collision"].mean(), "timeout": g["timeout"].mean(),
               "mean_speed_mps": g["mean_speed_mps"].mean(),
               "goal_steps": reached["steps"].mean() if len(reached) else np.nan}
        for n in SUBTASKS:
            row[n] = g[f"{n}_passed"].mean()
            pres = g[g[f"{n}_present"] == 1]
            row[f"{n}_given_present"] = pres[f"{n}_passed"].mean() if len(pres) else np.nan
        rows.append(row)
    return pd.DataFrame(rows)


def mean_ci(values: np.ndarray, seed: int = 0) -> tuple[float, float, float]:
    v = np.asarray(values, float)
    v = v[~np.isnan(v)]
    if len(v) == 0:
        return np.nan, np.nan, np.nan
    if len(v) < 2 or np.all(v == v[0]):
        return float(v.mean()), float(v.mean()), float(v.mean())
    res = bootstrap((v,), np.mean, confidence_level=0.95, n_resamples=10_000, method="percentile",
                    random_state=np.random.default_rng(seed))
    return float(v.mean()), float(res.confidence_interval.low), float(res.confidence_interval.high)


def table2(metrics: pd.DataFrame) -> pd.DataFrame:
    """Tidy long table: method, row, mean, ci_low, ci_high, seeds, paper."""
    rates = per_seed_rates(metrics)
    out = []
    cols = [*SUBTASKS, "goal", "return", *[f"{n}_given_present" for n in SUBTASKS], "collision", "timeout",
            "mean_speed_mps", "goal_steps"]
    for method, g in rates.groupby("method"):
        for c in cols:
            m, lo, hi = mean_ci(g[c].to_numpy())
            out.append({"method": method, "row": c, "mean": m, "ci_low": lo, "ci_high": hi, "seeds": len(g),
                        "eval_epochs": int(g["epochs"].sum()), "paper": PAPER_TABLE2.get(method, {}).get(c, np.nan)})
    return pd.DataFrame(out)


def _pct(x: float) -> str:
    return "–" if np.isnan(x) else f"{100 * x:.0f}%"


def to_markdown(t: pd.DataFrame, provenance: str = "", per_seed: pd.DataFrame | None = None,
                labels: dict[str, str] | None = None) -> str:
    """Table II as markdown; with ``per_seed`` (:func:`per_seed_rates`) also each seed's goal rate;
    ``labels`` names further columns (a variant's, ``hmp.analysis.comparison_report``)."""
    present = set(t["method"])  # the learners, then other columns (variants), then the reference drivers
    methods = ([m for m in METHOD_ORDER[:3] if m in present] + sorted(present - set(METHOD_ORDER))
               + [m for m in METHOD_ORDER[3:] if m in present])
    names = {**METHOD_LABELS, **(labels or {})}

    def cell(method, row, with_paper=True, fmt=_pct):
        r = t[(t["method"] == method) & (t["row"] == row)].iloc[0]
        s = f"{fmt(r['mean'])} [{fmt(r['ci_low'])}, {fmt(r['ci_high'])}]"
        return s + (f" (paper {_pct(r['paper'])})" if with_paper and not np.isnan(r["paper"]) else "")

    seeds = {m: int(t[t["method"] == m]["seeds"].iloc[0]) for m in methods}
    head = "| | " + " | ".join(f"{names.get(m, m)} ({seeds_label(seeds[m])})"
                               for m in methods) + " |"
    sep = "|---" * (len(methods) + 1) + "|"
    lines = ["## Table II: success rates in evaluation (cumulative; mean [95% bootstrap CI] over seeds)", "",
             head, sep]
    num = lambda x, d: "–" if np.isnan(x) else f"{x:.{d}f}"  # noqa: E731
    for row in (*SUBTASKS, "goal"):
        lines.append(f"| {ROW_LABELS[row]} | " + " | ".join(cell(m, row) for m in methods) + " |")
    if "return" in set(t["row"]):
        lines.append(f"| {ROW_LABELS['return']} | " + " | ".join(cell(m, "return", False, lambda x: num(x, 1))
                                                             for m in methods) + " |")
    lines += ["", "### Beneath it: success given the subtask is present, and failure modes", "", head, sep]
    for n in SUBTASKS:
        lines.append(f"| {ROW_LABELS[n]}, given present | " + " | ".join(cell(m, f"{n}_given_present", False) for m in methods) + " |")
    lines.append("| Collision rate | " + " | ".join(cell(m, "collision", False) for m in methods) + " |")
    lines.append("| Time-out rate | " + " | ".join(cell(m, "timeout", False) for m in methods) + " |")
    if "mean_speed_mps" in set(t["row"]):
        lines.append("| Mean speed (m/s) | " + " | ".join(cell(m, "mean_speed_mps", False, lambda x: num(x, 2))
                                                       for m in methods) + " |")
        lines.append("| Steps to the goal (0.1 s), goal episodes | " + " | ".join(
            cell(m, "goal_steps", False, lambda x: num(x, 0)) for m in methods) + " |")
    if per_seed is not None and len(per_seed):
        by = {m: g.sort_values("seed") for m, g in per_seed.groupby("method")}
        lines.append("| Goal per seed (seed: rate) | " + " | ".join(
            ", ".join(f"{int(r.seed)}: {100 * r.goal:.0f}%" for r in by[m].itertuples()) if m in by else "–"
            for m in methods) + " |")
    if any(m in REFERENCE_DRIVERS or m == "imitation" for m in methods):
        lines += ["", REFERENCE_NOTE]
    if provenance:
        lines += ["", provenance]
    return "\n".join(lines) + "\n"
