"""How far each learner stays from what the task allows (issue 40): Table II's goal rate against the causal
rule (both settings) and the imitation bound, in points, on paired seeds.

Seed ``k``'s evaluation epochs are the same episodes for every method (the same epoch seeds), so the
difference is taken seed by seed and its 95% interval is the percentile bootstrap of the mean paired
difference (:func:`hmp.analysis.stats.interval`). Written by ``hmp table`` as ``ceiling.md`` and ``.csv``.
"""

from __future__ import annotations

import pandas as pd

from .stats import interval
from .table import METHOD_LABELS, METHOD_ORDER

CEILINGS = ("causal", "causal-nearest", "imitation")  # what a learner is measured against
NOT_LEARNERS = ("blind", "privileged", *CEILINGS)


def ceiling_gaps(per_seed: pd.DataFrame) -> pd.DataFrame:
    """Tidy: learner, ceiling, learner's goal, ceiling's goal, gap (points, ceiling - learner) with its
    interval, paired seeds. Only ceilings and learners that have runs appear."""
    goal = per_seed.pivot_table(index="seed", columns="method", values="goal")
    learners = [m for m in goal.columns if m not in NOT_LEARNERS]
    out = []
    for ref in [c for c in CEILINGS if c in goal.columns]:
        for m in learners:
            pair = goal[[m, ref]].dropna()
            if pair.empty:
                continue
            gap, lo, hi = interval(100 * (pair[ref] - pair[m]).to_numpy())
            out.append({"learner": m, "ceiling": ref, "seeds": len(pair), "learner_goal": 100 * pair[m].mean(),
                        "ceiling_goal": 100 * pair[ref].mean(), "gap_points": gap, "gap_low": lo, "gap_high": hi})
    return pd.DataFrame(out)


def ceiling_markdown(t: pd.DataFrame, labels: dict[str, str] | None = None, provenance: str = "") -> str:
    names = {**METHOD_LABELS, **(labels or {})}
    refs = [c for c in CEILINGS if c in set(t["ceiling"])]
    order = [m for m in METHOD_ORDER if m in set(t["learner"])] + sorted(set(t["learner"]) - set(METHOD_ORDER))
    lines = ["## How far each learner stays from what the task allows", "",
             "Table II's goal rate; each gap is the ceiling's goal minus the learner's, in points, mean over paired "
             "seeds (the same evaluation episodes) [95% bootstrap CI].", "",
             "| learner | Table II goal | " + " | ".join(f"gap to {names.get(r, r)}" for r in refs) + " |",
             "|---" * (len(refs) + 2) + "|"]
    for m in order:
        rows = t[t["learner"] == m].set_index("ceiling")
        first = rows.iloc[0]
        cells = []
        for r in refs:
            if r not in rows.index:
                cells.append("–")
                continue
            g = rows.loc[r]
            cells.append(f"{g['gap_points']:.1f} [{g['gap_low']:.1f}, {g['gap_high']:.1f}] ({int(g['seeds'])} seeds)")
        lines.append(f"| {names.get(m, m)} | {first['learner_goal']:.1f}% | " + " | ".join(cells) + " |")
    goals = t.drop_duplicates("ceiling").set_index("ceiling")["ceiling_goal"]
    lines += ["", "The ceilings' own goal rates: " + ", ".join(f"{names.get(r, r)} {goals[r]:.1f}%" for r in refs) + "."]
    if provenance:
        lines += ["", provenance]
    return "\n".join(lines) + "\n"


def write_ceiling(per_seed: pd.DataFrame, out, provenance: str = "", labels: dict[str, str] | None = None) -> pd.DataFrame:
    t = ceiling_gaps(per_seed)
    if t.empty:
        return t
    t.to_csv(out / "ceiling.csv", index=False)
    (out / "ceiling.md").write_text(ceiling_markdown(t, labels, provenance))
    return t


__all__ = ["CEILINGS", "ceiling_gaps", "ceiling_markdown", "write_ceiling"]
