"""The ``hmp policy`` and ``hmp robustness`` commands, and ``hmp eval --run RUN --background DENSITY``:
trained agents as artefacts (hmp.experiments.policy_artefact) and their evaluation under SUMO's own traffic
(hmp.experiments.robustness_eval, hmp.analysis.robustness_table, imported when the table is written).
Registered in :mod:`hmp.cli`."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Optional

import typer

from hmp.input_errors import CheckpointError, NetworkError, NoRunsError, ScenarioError, SumoError
from hmp.experiments.numerics import machine_line
from hmp.experiments.policy_artefact import POLICY_DIR, PolicyError, export_run, verify
from hmp.experiments.robustness_eval import evaluate_all, evaluate_run
from hmp.experiments.rundir import RunDirError
from hmp.paths import repo_relative, resolve_stored

from .errors import fail

policy_app = typer.Typer(no_args_is_help=True, help="Trained agents as artefacts: export and inspect a run's policy.")


def _errors():
    return (PolicyError, RunDirError, CheckpointError, ScenarioError, NetworkError, SumoError, NoRunsError,
            FileNotFoundError, ValueError, KeyError)


def _runs(paths: list[Path], finished_only: bool = False) -> list[Path]:
    """Run directories: each path is a run directory or a folder searched for them."""
    from hmp.analysis.table import find_runs

    out: list[Path] = []
    for p in paths:
        if (p / "config.json").is_file():
            out.append(p)
        else:
            out += find_runs(p, finished_only=finished_only)
    return out


def _mb(n: int) -> str:
    return f"{n / 1e6:.2f} MB"


@policy_app.command("export")
def policy_export(paths: list[Path] = typer.Argument(..., help="Run directories, or folders holding them."),
                  all_runs: bool = typer.Option(False, "--unfinished", help="Also export runs that have not finished.")):
    """Write RUN/policy/ from each run's latest checkpoint: what acting needs, no replay memories, no
    optimiser state (finished runs write it themselves since this version)."""

    try:
        runs = _runs(paths)
        done = [r for r in runs if all_runs or (r / "DONE").is_file()]
        if not done:
            fail(f"no finished run under {', '.join(map(str, paths))} (--unfinished exports the others)")
        total = 0
        for r in done:
            m = export_run(r)
            total += m["bytes"]
            typer.echo(f"{r}/policy: {m['method']} seed {m['seed']}, {_mb(m['bytes'])} ({len(m['files'])} files) from "
                       f"{m['checkpoint']} (next epoch {m['next_epoch']}){'' if m['run_finished'] else ', run unfinished'}")
        typer.echo(f"{len(done)} policies, {_mb(total)} in all")
    except typer.Exit:
        raise
    except _errors() as exc:
        fail(str(exc))


@policy_app.command("show")
def policy_show(path: Path = typer.Argument(..., help="A policy directory, or a run directory holding policy/.")):
    """The manifest of a policy: method, where it came from, its files and sizes (checked against it)."""

    d = path / POLICY_DIR if (path / POLICY_DIR / "policy.json").is_file() else path
    try:
        m = verify(d)
    except _errors() as exc:
        fail(str(exc))
    typer.echo(f"{d}: {m['method']} ({m['kind']}) seed {m['seed']}, {m.get('env')}, scenario {m.get('scenario')}")
    typer.echo(f"from {m.get('run')} {m.get('checkpoint')} (next epoch {m.get('next_epoch')}, run "
               f"{'finished' if m.get('run_finished') else 'unfinished'}), exported {m['exported']} by {m.get('exported_by')}")
    for name, f in m["files"].items():
        typer.echo(f"  {name:<18} {_mb(f['bytes']):>10}  sha256 {f['sha256'][:16]}")
    typer.echo(f"  {'total':<18} {_mb(m['bytes']):>10}  (files verified)")


def robustness_one(run: Path, density: str, episodes: int | None, record: int, force: bool,
                   out_dir: Path | None = None) -> Path:
    """`hmp eval --run RUN --background DENSITY`: one run, one density, into ``out_dir`` (default
    RUN/robustness/); returns the result file."""

    def show(k: int, n: int) -> None:
        if k % max(1, n // 10) == 0 or k == n:
            typer.echo(f"  {k}/{n} episodes", err=True)

    try:
        out = evaluate_run(run, density, episodes, record, force, show, out_dir=out_dir)
    except typer.Exit:
        raise
    except _errors() as exc:
        fail(str(exc))
    return out


def write_robustness(runs: list[Path], out: Path, provenance: str) -> bool:
    """robustness.md/csv from the runs' robustness files, if any run has them; returns whether it wrote."""
    from hmp.analysis.robustness_table import load_robustness, robustness_markdown, robustness_table

    episodes = load_robustness(runs)
    if episodes.empty:
        return False
    t = robustness_table(episodes)
    t.to_csv(out / "robustness.csv", index=False)
    (out / "robustness.md").write_text(robustness_markdown(t, provenance))
    return True


def _check_densities(runs: list[Path], densities: list[str]) -> None:
    """Every density exists in every scenario the runs used (before any process starts)."""
    from hmp.env import load_scenario

    if not densities:
        fail("--background: name at least one density, e.g. none,light,dense")
    for stored in sorted({json.loads((r / "config.json").read_text())["scenario"] for r in runs}):
        sc = load_scenario(resolve_stored(stored))
        for d in densities:
            sc.background_density(d)


def robustness(runs_root: Path = typer.Argument(..., help="Folder holding finished run directories (searched recursively)."),
               background: str = typer.Option("none,light,dense", help="Comma-separated densities."),
               jobs: int = typer.Option(os.cpu_count() or 1, min=1, help="Parallel evaluations (one process each)."),
               episodes: Optional[int] = typer.Option(None, min=1, help="First N evaluation epochs (default: all)."),
               record: int = typer.Option(1, min=0, help="Episodes saved per run and density for `hmp replay`."),
               force: bool = typer.Option(False, help="Evaluate again what is already evaluated."),
               out: Optional[Path] = typer.Option(None, help="Where robustness.md/csv go (default: RUNS_ROOT/..).")):
    """Every finished run's policy under each density (RUN/robustness/; done ones are kept), then
    robustness.md and robustness.csv."""

    densities = [d.strip() for d in background.split(",") if d.strip()]
    try:
        runs = _runs([runs_root], finished_only=True)
        _check_densities(runs, densities)
        t0 = time.time()
        typer.echo(f"robustness: {len(runs)} finished runs x {densities}, {jobs} job(s)", err=True)

        def report(run: str, density: str, error: str) -> None:
            typer.echo(f"  {'FAILED ' if error else ''}{run} {density}{': ' + error.splitlines()[0] if error else ''}",
                       err=True)

        results = evaluate_all(runs, densities, jobs, episodes, record, force, report)
        failed = [r for r in results if r[2]]
        where = repo_relative(runs_root)
        prov = (f"Produced by `hmp robustness {where} --background {','.join(densities)}` on {time.strftime('%Y-%m-%d')}"
                f" ({len(results)} evaluations in {(time.time() - t0) / 60:.1f} min, {jobs} job(s)); machine: {machine_line()}")
        dest = out or runs_root.parent
        dest.mkdir(parents=True, exist_ok=True)
        if write_robustness(runs, dest, prov):
            typer.echo((dest / "robustness.md").read_text())
        if failed:
            fail(f"{len(failed)} evaluation(s) failed; rerun the command to retry them", 1)
    except typer.Exit:
        raise
    except _errors() as exc:
        fail(str(exc))
