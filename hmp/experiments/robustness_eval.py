"""Robustness evaluation: a finished run's policy under SUMO's own background traffic (issue 14).

``evaluate_run(run, "dense")`` drives the run's policy (``<run>/policy/``, exported from its latest
checkpoint first if the run has none) greedily, without learning, through the run's evaluation epochs:
the same epoch seeds (:func:`hmp.experiments.epoch.evaluation_epochs`), the same stage setting, the same
episode loop as the run's own evaluation, with the scenario's background density switched on. Under
``none`` it therefore reproduces the run's evaluation rows of ``metrics.csv`` exactly (tested); under
``light``/``dense`` the same episodes meet SUMO-driven traffic as well. The run's own files are never
touched: results go to

    <run>/robustness/<density>.csv    one row per episode: the metrics.csv columns, plus the density,
                                      the vehicle collided with and whether it was a background one
    <run>/robustness/<density>.json   episodes, wall time, the policy's sha256s, code version, machine
    <run>/robustness/episodes/        the first ``record`` episodes, for `hmp replay`

:func:`evaluate_all` runs every (finished run, density) of a sweep on a process pool, skipping those
already done; ``hmp.analysis.robustness_table`` makes the table.
"""

from __future__ import annotations

import csv
import io
import json
import multiprocessing as mp
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Callable

from .epoch import evaluation_epochs, metric_columns, new_recorder
from .numerics import machine_line
from .policy_artefact import POLICY_DIR, export_run, load_policy, verify
from .profile import Profile
from .rundir import RunDirError, atomic_write_text, code_version, eval_env

ROBUSTNESS_DIR = "robustness"
EXTRA_COLUMNS = ("collided_with", "background_collision")


def result_path(run_dir: Path, density: str) -> Path:
    return Path(run_dir) / ROBUSTNESS_DIR / f"{density}.csv"


def robustness_columns(subtasks) -> list[str]:
    cols = metric_columns(subtasks)
    i = cols.index("goal")
    return ["background", *cols[:i], *EXTRA_COLUMNS, *cols[i:]]


def done_episodes(path: Path) -> int:
    """Episodes in a finished result file (0 if there is none)."""
    if not path.is_file() or not path.with_suffix(".json").is_file():
        return 0
    return int(json.loads(path.with_suffix(".json").read_text())["episodes"])


def evaluate_run(run_dir: str | Path, density: str, episodes: int | None = None, record: int = 1,
                 force: bool = False, on_episode: Callable[[int, int], None] | None = None,
                 out_dir: str | Path | None = None) -> Path:
    """Evaluate one finished run under ``density``; returns the result file (module docstring), written
    into ``out_dir`` instead of ``<run>/robustness/`` where given (nothing is then written inside the run)."""
    import torch

    torch.set_num_threads(1)
    run_dir = Path(run_dir)
    if not (run_dir / "config.json").is_file():
        raise RunDirError(f"{run_dir}: not a run directory (no config.json)")
    if not (run_dir / "DONE").is_file():
        raise RunDirError(f"{run_dir}: the run has not finished (no DONE); a robustness evaluation needs its final "
                          "policy")
    cfg = json.loads((run_dir / "config.json").read_text())
    prof = Profile.from_dict(cfg["profile"])
    stage = prof.stages[-1]
    n = stage.epochs if episodes is None else min(int(episodes), stage.epochs)
    if n < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    out = result_path(run_dir, density) if out_dir is None else Path(out_dir) / f"{density}.csv"
    if out.exists() and not force:
        raise RunDirError(f"{out}: exists; use --force to evaluate again")
    env = eval_env(cfg, background=density)
    try:
        if not (run_dir / POLICY_DIR / "policy.json").is_file():
            export_run(run_dir)
        manifest = verify(run_dir / POLICY_DIR)
        policy = load_policy(run_dir / POLICY_DIR, env)
        method, seed = cfg["method"], int(cfg["seed"])
        start = prof.stage_start(stage.name)
        episodes_dir = out.parent / "episodes"
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=robustness_columns(env.subtask_names), extrasaction="raise")
        writer.writeheader()
        t0 = time.perf_counter()

        def recording(k: int, epoch: int):
            path = episodes_dir / f"{method}_seed{seed}_{density}_epoch{epoch:05d}.npz"
            return (new_recorder() if k < record else None), path

        for k, epoch, row, last in evaluation_epochs(env, policy, cfg, n, recording):
            hit = str(last.get("collided_with", "")) if row["collision"] else ""
            row.update(background=density, epoch=epoch, stage=stage.name, stage_epoch=k, collided_with=hit,
                       background_collision=int(hit.startswith("bg")))
            writer.writerow(row)
            if on_episode:
                on_episode(k + 1, n)
        wall = time.perf_counter() - t0
    finally:
        env.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, buf.getvalue())
    atomic_write_text(out.with_suffix(".json"), json.dumps({
        "background": density, "episodes": n, "first_epoch": start, "wall_s": round(wall, 2), "method": method,
        "seed": seed, "policy_files": {k: v["sha256"] for k, v in manifest["files"].items()},
        "code_version": code_version(), "machine": machine_line(), "date": time.strftime("%Y-%m-%d")}, indent=2))
    return out


def _task(run_dir: str, density: str, episodes: int | None, record: int) -> tuple[str, str, str]:
    try:
        evaluate_run(run_dir, density, episodes, record, force=True)
        return run_dir, density, ""
    except Exception as exc:  # reported, never fatal to the sweep
        return run_dir, density, f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}"


def evaluate_all(runs: list[Path], densities: list[str], jobs: int = 1, episodes: int | None = None,
                 record: int = 1, force: bool = False,
                 on_result: Callable[[str, str, str], None] | None = None) -> list[tuple[str, str, str]]:
    """Every (run, density) not yet evaluated (all of them with ``force``), ``jobs`` at a time, one fresh
    process each (libsumo runs one simulation per process); returns (run, density, error or "")."""
    todo = []
    for r in runs:
        n_eval = json.loads((Path(r) / "config.json").read_text())["profile"]["stages"][-1]["epochs"]
        want = n_eval if episodes is None else min(int(episodes), n_eval)
        for d in densities:
            if force or done_episodes(result_path(r, d)) < want:
                todo.append((str(r), d))
    ctx = mp.get_context("spawn")
    results = []
    with ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=ctx, max_tasks_per_child=1) as pool:
        futures = [pool.submit(_task, r, d, episodes, record) for r, d in todo]
        for f in as_completed(futures):
            res = f.result()
            results.append(res)
            if on_result:
                on_result(*res)
    return results


__all__ = ["EXTRA_COLUMNS", "ROBUSTNESS_DIR", "done_episodes", "evaluate_all", "evaluate_run", "result_path",
           "robustness_columns"]
