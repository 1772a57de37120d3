"""Forgetting and reuse, measured (DESIGN §6): the retention matrix, forgetting per subtask, and the reuse
numbers at the start of the test stage, from saved run directories only.

- **Retention** ``R[stage, probe]``: the goal rate of probe task ``probe`` (the empty road, or one subtask
  alone with its vehicle moving; :mod:`hmp.experiments.probes`) after learning stage ``stage``, mean
  over seeds with a 95% bootstrap interval.
- **Forgetting** of subtask k, as Continual World defines it (Wolczyk et al., NeurIPS 2021): its goal
  rate right after its own stage minus the goal rate at the end of offline learning (the last offline
  stage), and minus the goal rate at the end of the test stage; per seed, then mean and interval;
  also the mean over the subtasks.
- **Reuse**: goal rate and mean return over the first 50 and the first 100 test epochs, and the test
  epoch at which each method's return curve (EMA 0.95, mean over seeds, as in Fig. 5) first reaches the
  MPs' mean return over their first 100 test epochs (the paper: DDPG needs about 500).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from .figures import ema
from .table import METHOD_LABELS, METHOD_ORDER, mean_ci, seeds_label

__all__ = ["forgetting", "load_probes", "retention", "retention_markdown", "reuse", "reuse_markdown",
           "subtask_stages"]

EMPTY = "empty"


def load_probes(runs: list[Path]) -> pd.DataFrame:
    """Every run's probes.csv with ``method`` and ``seed`` (runs without probes are skipped)."""
    frames = []
    for r in runs:
        f = r / "probes.csv"
        if not f.is_file():
            continue
        cfg = json.loads((r / "config.json").read_text())
        df = pd.read_csv(f)
        df["method"], df["seed"] = cfg["method"], int(cfg["seed"])
        frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def subtask_stages(stages: list[dict]) -> tuple[dict[str, str], str | None, str | None]:
    """From a profile's stages (``config.json``'s ``profile.stages``): each subtask's own stage (the learning
    stage in which it alone is present), the end of offline learning (the last learning stage before the
    first stage in which several subtasks appear) and the test stage (that stage)."""
    learning = [s for s in stages if s["learn"]]
    own, offline_end, test = {}, None, None
    for s in learning:
        on = [k for k, p in s["presence"].items() if p > 0]
        if len(on) > 1:
            test = s["name"]
            break
        offline_end = s["name"]
        if len(on) == 1 and s["presence"][on[0]] == 1.0:
            own.setdefault(on[0], s["name"])
    return own, offline_end, test


def _per_seed(probes: pd.DataFrame, value: str) -> pd.DataFrame:
    return probes.groupby(["method", "seed", "after_stage", "probe"], sort=False)[value].mean().reset_index()


def retention(probes: pd.DataFrame) -> pd.DataFrame:
    """Tidy: method, after_stage, probe, goal (mean), ci_low, ci_high, seeds, mean_return."""
    g = _per_seed(probes, "goal")
    ret = _per_seed(probes, "return")
    rows = []
    for (method, stage, probe), grp in g.groupby(["method", "after_stage", "probe"], sort=False):
        m, lo, hi = mean_ci(grp["goal"].to_numpy())
        r = ret[(ret["method"] == method) & (ret["after_stage"] == stage) & (ret["probe"] == probe)]["return"]
        rows.append({"method": method, "after_stage": stage, "probe": probe, "goal": m, "ci_low": lo, "ci_high": hi,
                     "seeds": len(grp), "mean_return": float(r.mean())})
    return pd.DataFrame(rows)


def forgetting(probes: pd.DataFrame, stages: list[dict]) -> pd.DataFrame:
    """Tidy: method, subtask (or ``mean``), against (``offline_end`` | ``test_end``), forgetting (mean
    over seeds, in goal-rate points as a fraction), ci_low, ci_high, seeds; empty when no stage has a
    subtask alone (a profile without offline stages, e.g. ``direct``)."""
    own, offline_end, test = subtask_stages(stages)
    if not own:
        return pd.DataFrame()
    g = _per_seed(probes, "goal").set_index(["method", "seed", "after_stage", "probe"])["goal"]
    rows = []
    for method in probes["method"].unique():
        seeds = sorted(probes[probes["method"] == method]["seed"].unique())
        for against, end in (("offline_end", offline_end), ("test_end", test)):
            if end is None:
                continue
            per_sub = {}
            for sub, stage in own.items():
                vals = [g.get((method, s, stage, sub), np.nan) - g.get((method, s, end, sub), np.nan) for s in seeds]
                per_sub[sub] = np.asarray(vals, float)
            for sub, vals in [*per_sub.items(), ("mean", np.nanmean(np.vstack(list(per_sub.values())), 0))]:
                m, lo, hi = mean_ci(vals)
                rows.append({"method": method, "subtask": sub, "against": against, "forgetting": m, "ci_low": lo,
                             "ci_high": hi, "seeds": int(np.sum(~np.isnan(vals)))})
    return pd.DataFrame(rows)


def _methods(df: pd.DataFrame) -> list[str]:
    present = set(df["method"])
    return [m for m in METHOD_ORDER if m in present] + sorted(present - set(METHOD_ORDER))


def _pct(m, lo, hi) -> str:
    return "–" if np.isnan(m) else f"{100 * m:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]"


def _pts(m, lo, hi) -> str:
    return "–" if np.isnan(m) else f"{100 * m:+.0f} [{100 * lo:+.0f}, {100 * hi:+.0f}]"


def retention_markdown(ret: pd.DataFrame, forg: pd.DataFrame, provenance: str = "") -> str:
    lines = ["## Retention: goal rate of each probe after each learning stage (mean [95% bootstrap CI] over seeds)", "",
             "Probes: greedy, no learning, the same fixed-seed episodes for every run and stage; *empty* is the empty "
             "road, each subtask probe has that subtask alone with its vehicle moving.", ""]
    probes = list(dict.fromkeys(ret["probe"]))
    for method in _methods(ret):
        r = ret[ret["method"] == method]
        lines += [f"### {METHOD_LABELS.get(method, method)} ({seeds_label(int(r['seeds'].max()))})", "",
                  "| after stage | " + " | ".join(probes) + " |", "|---" * (len(probes) + 1) + "|"]
        for stage in dict.fromkeys(r["after_stage"]):
            cells = []
            for p in probes:
                c = r[(r["after_stage"] == stage) & (r["probe"] == p)]
                cells.append("–" if c.empty else _pct(*c[["goal", "ci_low", "ci_high"]].iloc[0]))
            lines.append(f"| {stage} | " + " | ".join(cells) + " |")
        lines.append("")
    if not forg.empty:
        subs = list(dict.fromkeys(forg["subtask"]))
        lines += ["## Forgetting (Continual World): goal rate right after the subtask's own stage minus later, in points",
                  "", "Positive = forgotten. *offline end*: after the last offline stage; *test end*: after the test "
                  "stage (which learns online on all subtasks).", "",
                  "| method | against | " + " | ".join(subs) + " |", "|---|---" + "|---" * len(subs) + "|"]
        for method in _methods(forg):
            for against in ("offline_end", "test_end"):
                f = forg[(forg["method"] == method) & (forg["against"] == against)]
                if f.empty:
                    continue
                cells = [_pts(*f[f["subtask"] == s][["forgetting", "ci_low", "ci_high"]].iloc[0]) for s in subs]
                lines.append(f"| {METHOD_LABELS.get(method, method)} | {against.replace('_', ' ')} | " + " | ".join(cells) + " |")
        lines.append("")
    if provenance:
        lines += [provenance, ""]
    return "\n".join(lines)


def reuse(metrics: pd.DataFrame, test_stage: str = "test", reference: str = "mps", windows=(50, 100)) -> pd.DataFrame:
    """Tidy: method, quantity, mean, ci_low, ci_high, seeds. Quantities: ``goal_first<N>``,
    ``return_first<N>``, ``reach_epoch`` (the first test epoch at which the method's mean EMA return curve
    reaches ``reference``'s mean return over its first ``windows[-1]`` test epochs; NaN if it never does)
    and ``reach_epoch_seeds`` (per seed, mean over the seeds that reach it; ``seeds`` counts them)."""
    t = metrics[metrics["stage"] == test_stage]
    if t.empty:
        return pd.DataFrame()
    t = t.sort_values(["method", "seed", "stage_epoch"])
    rows = []
    n_last = windows[-1]
    level = np.nan
    if reference in set(t["method"]):
        ref = t[t["method"] == reference]
        level = float(ref[ref["stage_epoch"] < n_last].groupby("seed")["return"].mean().mean())
    for method, g in t.groupby("method"):
        for n in windows:
            first = g[g["stage_epoch"] < n].groupby("seed")
            for q, col in ((f"goal_first{n}", "goal"), (f"return_first{n}", "return")):
                vals = first[col].mean().to_numpy()
                m, lo, hi = mean_ci(vals)
                rows.append({"method": method, "quantity": q, "mean": m, "ci_low": lo, "ci_high": hi, "seeds": len(vals)})
        curves = [ema(s["return"].to_numpy()) for _, s in g.groupby("seed")]
        n = min(len(c) for c in curves)
        mean_curve = np.mean([c[:n] for c in curves], 0)
        hit = np.flatnonzero(mean_curve >= level) if not np.isnan(level) else []
        rows.append({"method": method, "quantity": "reach_epoch", "mean": float(hit[0]) if len(hit) else np.nan,
                     "ci_low": np.nan, "ci_high": np.nan, "seeds": len(curves), "level": level})
        per_seed = [np.flatnonzero(c >= level) for c in curves] if not np.isnan(level) else []
        reached = np.asarray([h[0] for h in per_seed if len(h)], float)
        m, lo, hi = mean_ci(reached)
        rows.append({"method": method, "quantity": "reach_epoch_seeds", "mean": m, "ci_low": lo, "ci_high": hi,
                     "seeds": len(reached), "level": level})
    return pd.DataFrame(rows)


def reuse_markdown(r: pd.DataFrame, provenance: str = "") -> str:
    methods = _methods(r)
    seeds = {m: int(r[(r["method"] == m) & (r["quantity"] == "goal_first50")]["seeds"].iloc[0]) for m in methods}
    head = "| | " + " | ".join(f"{METHOD_LABELS.get(m, m)} ({seeds_label(seeds[m])})" for m in methods) + " |"
    lines = ["## Reuse at the start of the test stage (mean [95% bootstrap CI] over seeds)", "", head,
             "|---" * (len(methods) + 1) + "|"]

    def cell(m, q, fmt):
        c = r[(r["method"] == m) & (r["quantity"] == q)]
        return "–" if c.empty else fmt(*c[["mean", "ci_low", "ci_high"]].iloc[0])

    num = lambda m, lo, hi: "–" if np.isnan(m) else f"{m:.1f} [{lo:.1f}, {hi:.1f}]"  # noqa: E731
    for n in (50, 100):
        lines.append(f"| Goal, first {n} test epochs | " + " | ".join(cell(m, f"goal_first{n}", _pct) for m in methods) + " |")
        lines.append(f"| Return, first {n} test epochs | " + " | ".join(cell(m, f"return_first{n}", num) for m in methods) + " |")
    level = r[r["quantity"] == "reach_epoch"]["level"].dropna()
    if len(level):
        reach = lambda m, lo, hi: "not reached" if np.isnan(m) else f"{m:.0f}"  # noqa: E731
        lines.append("| Test epoch at which the EMA return (mean curve) first reaches the MPs' first-100 return "
                     f"({level.iloc[0]:.1f}) | " + " | ".join(cell(m, "reach_epoch", reach) for m in methods) + " |")
        per = []
        for m in methods:
            c = r[(r["method"] == m) & (r["quantity"] == "reach_epoch_seeds")].iloc[0]
            per.append("none" if c["seeds"] == 0 else f"{c['mean']:.0f} [{c['ci_low']:.0f}, {c['ci_high']:.0f}] "
                       f"({int(c['seeds'])} of {seeds[m]} seeds reach it)")
        lines.append("| ... per seed (mean over the seeds that reach it) | " + " | ".join(per) + " |")
        lines += ["", "The paper (Fig. 5): DDPG needs about 500 test epochs to regain what the MPs keep."]
    if provenance:
        lines += ["", provenance]
    return "\n".join(lines) + "\n"
