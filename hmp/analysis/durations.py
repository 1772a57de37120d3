"""How long the protocol takes, from saved run directories: each run's ``timing.csv`` (wall seconds per
epoch, kept apart from the deterministic ``metrics.csv``) and its env steps. The stage-end probes
(``probe_timing.csv``) and the greedy checkpoint evaluations of the test stage (``greedy_eval_timing.csv``)
run between epochs and count in the run's wall time; their shares are shown beside it; so does the
imitation bound's DAgger fit before its evaluation epochs (``imitation/fit.json``). A greedy
evaluation episode costs what an evaluation epoch costs (no learning, the evaluation setting), so the mean
wall time of a run's evaluation epochs (``eval_epoch_s``) sizes the checkpoint evaluations (docs/protocol.md).

The sweep estimate is simple arithmetic: the mean wall time of one run of each method, summed over the
methods (run-minutes per seed), times the seeds, over the parallel jobs. It assumes the jobs stay busy
(a lower bound when the runs do not pack evenly) and that the runs were timed as the sweep runs them
(``--jobs 2`` on a 2-core machine: two runs sharing the cores). Each row names the machine the run
recorded in ``config.json`` (``hmp.experiments.numerics``; "not recorded" for runs made before that).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

__all__ = ["run_durations", "sweep_estimate", "durations_markdown"]

COLUMNS = ["method", "seed", "epochs", "wall_min", "env_steps", "ms_per_step", "probe_min", "probe_share", "greedy_min",
           "greedy_share", "fit_min", "eval_epoch_s", "machine"]


def machine_of(cfg: dict) -> str:
    """The CPU and torch's CPU capability a run recorded, e.g. ``AMD EPYC, AVX2``."""
    numerics = cfg.get("numerics")
    if not numerics:
        return "not recorded"
    return f"{numerics.get('cpu', {}).get('model_name', '?')}, {numerics.get('torch_cpu_capability', '?')}"


def _timing_s(path: Path) -> float:
    return float(pd.read_csv(path)["wall_s"].sum()) if path.is_file() else 0.0


def _fit_s(run: Path) -> float:
    """The imitation bound's DAgger fit before its evaluation epochs (``imitation/fit.json``), else 0."""
    f = run / "imitation" / "fit.json"
    return float(sum(r["wall_s"] for r in json.loads(f.read_text())["rounds"])) if f.is_file() else 0.0


def _eval_epoch_s(cfg: dict, timing: pd.DataFrame, metrics: pd.DataFrame) -> float:
    """Mean wall seconds of the run's evaluation epochs (its profile's last stage, when that stage does not
    learn); NaN where the run has none or its files do not say."""
    stages = (cfg.get("profile") or {}).get("stages") or []
    if not stages or stages[-1].get("learn", True) or not {"epoch", "stage"} <= set(metrics) or "epoch" not in timing:
        return float("nan")
    epochs = metrics.loc[metrics["stage"] == stages[-1]["name"], "epoch"]
    wall = timing.loc[timing["epoch"].isin(epochs), "wall_s"]
    return float(wall.mean()) if len(wall) else float("nan")


def run_durations(runs: list[Path]) -> pd.DataFrame:
    """One row per run: method, seed, epochs, wall_min, env_steps, ms_per_step (the epochs' only), probes
    and greedy checkpoint evaluations (minutes and share of the run), machine."""
    rows = []
    for r in runs:
        cfg = json.loads((r / "config.json").read_text())
        timing = r / "timing.csv"
        if not timing.is_file():
            continue
        timing_rows = pd.read_csv(timing)
        wall = timing_rows["wall_s"]
        probe_s, greedy_s = _timing_s(r / "probe_timing.csv"), _timing_s(r / "greedy_eval_timing.csv")
        fit_s = _fit_s(r)
        wall_s = float(wall.sum()) + probe_s + greedy_s + fit_s
        metrics = pd.read_csv(r / "metrics.csv")
        steps = int(metrics["steps"].sum())
        rows.append({"method": cfg["method"], "seed": int(cfg["seed"]), "epochs": len(wall),
                     "wall_min": wall_s / 60.0, "env_steps": steps,
                     "ms_per_step": 1e3 * (wall_s - probe_s - greedy_s - fit_s) / steps if steps else float("nan"),
                     "probe_min": probe_s / 60.0, "probe_share": probe_s / wall_s if wall_s else float("nan"),
                     "greedy_min": greedy_s / 60.0, "greedy_share": greedy_s / wall_s if wall_s else float("nan"),
                     "fit_min": fit_s / 60.0,
                     "eval_epoch_s": _eval_epoch_s(cfg, timing_rows, metrics),
                     "machine": machine_of(cfg)})
    return pd.DataFrame(rows, columns=COLUMNS)


def sweep_estimate(d: pd.DataFrame, seeds: int = 5, jobs: int = 2) -> dict:
    """``{"per_method_min", "per_seed_min", "run_min", "sweep_min"}`` for ``seeds`` seeds on ``jobs`` jobs."""
    per_method = d.groupby("method")["wall_min"].mean().to_dict()
    per_seed = float(sum(per_method.values()))
    return {"per_method_min": per_method, "per_seed_min": per_seed, "run_min": per_seed * seeds,
            "sweep_min": per_seed * seeds / jobs, "seeds": seeds, "jobs": jobs}


def durations_markdown(d: pd.DataFrame, seeds: int = 5, jobs: int = 2, provenance: str = "") -> str:
    est = sweep_estimate(d, seeds, jobs)
    lines = ["## Duration of the runs (from each run's timing.csv, probe_timing.csv, greedy_eval_timing.csv and imitation/fit.json)", "",
             "| run | epochs | wall time | env steps | ms per step | probes | probe share | greedy evals | greedy share "
             "| machine |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in d.sort_values(["method", "seed"]).itertuples():
        lines.append(f"| {r.method} seed {r.seed} | {r.epochs} | {r.wall_min:.1f} min | {r.env_steps:,} | "
                     f"{r.ms_per_step:.2f} | {r.probe_min:.1f} min | {100 * r.probe_share:.1f}% | {r.greedy_min:.1f} min | "
                     f"{100 * r.greedy_share:.1f}% | {r.machine} |")
    terms = " + ".join(f"{v:.1f} ({k})" for k, v in sorted(est["per_method_min"].items()))
    lines += ["", f"Mean run-minutes per seed: {terms} = {est['per_seed_min']:.1f}. {seeds} seeds: "
              f"{est['run_min']:.0f} run-minutes; on {jobs} parallel jobs about {est['sweep_min']:.0f} minutes "
              f"= {est['sweep_min'] / 60:.2f} hours (if the jobs stay busy)."]
    for col, what in (("probe_min", "Probes"), ("greedy_min", "Greedy checkpoint evaluations"),
                      ("fit_min", "The imitation bound's DAgger fits (imitation/fit.json, before its evaluation epochs)")):
        if len(d) and d[col].sum() > 0:
            per_method = d.groupby("method")[[col, "wall_min"]].sum()
            shares = ", ".join(f"{k} {100 * r[col] / r.wall_min:.1f}%" for k, r in per_method.iterrows() if r[col] > 0)
            lines.append(f"{what} over all {len(d)} runs: {d[col].sum():.1f} of {d['wall_min'].sum():.0f} "
                         f"run-minutes ({100 * d[col].sum() / d['wall_min'].sum():.1f}%); by method: {shares}.")
    ev = d.dropna(subset=["eval_epoch_s"]).groupby("method")["eval_epoch_s"].agg(["mean", "min", "max"])
    if len(ev):
        lines.append("Evaluation epochs (greedy, no learning: what one greedy checkpoint-evaluation episode costs), "
                     "wall seconds each, mean (range over runs): "
                     + ", ".join(f"{k} {r['mean']:.3f} ({r['min']:.3f}-{r['max']:.3f})" for k, r in ev.iterrows()) + ".")
    if provenance:
        lines += ["", provenance]
    return "\n".join(lines) + "\n"
