"""The robustness table: each method and reference driver under no, light and dense background traffic
(``<run>/robustness/<density>.csv``, written by ``hmp eval --run RUN --background DENSITY`` or
``hmp robustness``): goal, collision (and the share with a background vehicle), time-out, mean speed and
return over the evaluation episodes, mean over seeds with a 95% percentile-bootstrap interval, as Table II."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from .table import METHOD_LABELS, METHOD_ORDER, mean_ci

DENSITY_ORDER = ("none", "light", "dense")
ROWS = {"goal": "Goal", "collision": "Collision", "background_collision": "Collision with background traffic",
        "timeout": "Time-out", "mean_speed_mps": "Mean speed (m/s)", "return": "Mean return"}


def load_robustness(runs: list[Path]) -> pd.DataFrame:
    """Every run's robustness episodes in one table with ``method`` and ``seed`` columns (empty if none)."""
    frames = []
    for r in runs:
        files = sorted((Path(r) / "robustness").glob("*.csv"))
        if not files:
            continue
        cfg = json.loads((Path(r) / "config.json").read_text())
        for f in files:
            df = pd.read_csv(f, keep_default_na=False, na_values=[""])
            df["method"], df["seed"] = cfg["method"], int(cfg["seed"])
            frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def robustness_table(episodes: pd.DataFrame) -> pd.DataFrame:
    """Tidy: method, background, row, mean, ci_low, ci_high, seeds, episodes (per seed: the mean of its
    episodes; then the mean over seeds and its bootstrap interval)."""
    per_seed = episodes.groupby(["method", "background", "seed"]).agg(
        episodes=("goal", "size"), **{k: (k, "mean") for k in ROWS}).reset_index()
    out = []
    for (method, density), g in per_seed.groupby(["method", "background"]):
        for row in ROWS:
            m, lo, hi = mean_ci(g[row].to_numpy())
            out.append({"method": method, "background": density, "row": row, "mean": m, "ci_low": lo, "ci_high": hi,
                        "seeds": len(g), "episodes": int(g["episodes"].sum())})
    return pd.DataFrame(out)


def _order(values, order) -> list:
    return [v for v in order if v in set(values)] + sorted(set(values) - set(order))


def robustness_markdown(t: pd.DataFrame, provenance: str = "") -> str:
    methods = _order(t["method"], METHOD_ORDER)
    densities = _order(t["background"], DENSITY_ORDER)
    pct = lambda x: "–" if np.isnan(x) else f"{100 * x:.0f}%"  # noqa: E731
    fmt = {"mean_speed_mps": lambda x: "–" if np.isnan(x) else f"{x:.2f}",
           "return": lambda x: "–" if np.isnan(x) else f"{x:.1f}"}
    lines = ["## Robustness: evaluation under SUMO's own background traffic (mean [95% bootstrap CI] over seeds)", "",
             "| method | traffic | seeds x episodes | " + " | ".join(ROWS.values()) + " |",
             "|---" * (3 + len(ROWS)) + "|"]
    for m in methods:
        for d in densities:
            g = t[(t["method"] == m) & (t["background"] == d)]
            if g.empty:
                continue
            cells = []
            for row in ROWS:
                r = g[g["row"] == row].iloc[0]
                f = fmt.get(row, pct)
                cells.append(f"{f(r['mean'])} [{f(r['ci_low'])}, {f(r['ci_high'])}]")
            n = g.iloc[0]
            lines.append(f"| {METHOD_LABELS.get(m, m)} | {d} | {int(n['seeds'])} x {int(n['episodes']) // int(n['seeds'])} | "
                         + " | ".join(cells) + " |")
    lines += ["", "Each run's policy (`<run>/policy/`) drives the run's own evaluation epochs (the same seeds as "
              "Table II) greedily; `none` reproduces Table II's evaluation, `light` and `dense` add the scenario "
              "file's background flows, which SUMO drives itself (docs/scenario.md#background-traffic). "
              "\"Collision with background traffic\": the share of episodes that ended in a collision with a "
              "SUMO-driven vehicle (part of \"Collision\")."]
    if provenance:
        lines += ["", provenance]
    return "\n".join(lines) + "\n"


__all__ = ["DENSITY_ORDER", "ROWS", "load_robustness", "robustness_markdown", "robustness_table"]
