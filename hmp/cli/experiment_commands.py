"""The experiment commands of the ``hmp`` CLI: train, test, eval, reproduce, table, figures.

They drive :mod:`hmp.experiments` (runs, sweeps) and :mod:`hmp.analysis` (Table II, figures: imported
when a command writes them). Progress is shown with rich: stage, epoch, a moving average (EMA 0.95) of
the return and the goal rate so far, per run.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from hmp.experiments.executors import plan, run_pool, run_ray
from hmp.experiments.methods import LEARNERS, METHODS, REFERENCES
from hmp.experiments.numerics import machine_line
from hmp.experiments.profile import Profile, ProfileError, load_profile
from hmp.experiments.rundir import RunDirError
from hmp.experiments.runner import run_one
from hmp.paths import repo_relative, resolve_stored
from hmp.replay.run_episodes import eval_episode_files

from .artefact_commands import robustness_one, write_robustness
from .errors import fail

console = Console(stderr=True)
RESULTS_DIR = Path(__file__).resolve().parents[2] / "experiments" / "results"


def _errors():
    from hmp.analysis.table import NoRunsError
    from hmp.baselines import CheckpointError
    from hmp.env import ScenarioError
    from hmp.sumo import NetworkError, SumoError

    return (ProfileError, RunDirError, CheckpointError, ScenarioError, NetworkError, SumoError, NoRunsError,
            FileNotFoundError, ValueError, KeyError, RuntimeError)


def _progress() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TextColumn("{task.fields[stage]:<18} return(EMA) {task.fields[ema]:>8} goal {task.fields[goal]:>5}"),
                    TimeElapsedColumn(), console=console, refresh_per_second=2, disable=not console.is_terminal
                    and os.environ.get("HMP_PROGRESS") != "1")


class _Bars:
    """One rich task per run; also prints a plain line every 10% when stderr is not a terminal."""

    def __init__(self, progress: Progress) -> None:
        self.p, self.tasks, self._last_pct = progress, {}, {}

    def __call__(self, pr) -> None:
        key = (pr.method, pr.seed)
        if key not in self.tasks:
            self.tasks[key] = self.p.add_task(f"{pr.method:<9} seed {pr.seed}", total=pr.total, stage="", ema="", goal="")
        self.p.update(self.tasks[key], completed=pr.epoch, stage=pr.stage, ema=f"{pr.return_ema:.1f}",
                      goal=f"{100 * pr.success_so_far:.0f}%")
        pct = int(10 * pr.epoch / pr.total)
        if self.p.disable and self._last_pct.get(key) != pct:
            self._last_pct[key] = pct
            console.print(f"[{pr.method} seed {pr.seed}] epoch {pr.epoch}/{pr.total} {pr.stage} "
                          f"return(EMA) {pr.return_ema:.1f} goal so far {100 * pr.success_so_far:.0f}%", markup=False,
                          highlight=False)


def _run_phase(run: Path, phase: str, method: str | None, seed: int, profile: str, resume: bool, force: bool,
               scenario: str | None) -> None:
    try:
        if phase == "train" or method is not None:  # a new run: `hmp train`, or `hmp eval` of a reference driver
            if method not in METHODS:
                fail(f"unknown method {method!r}; choose one of {list(METHODS)}")
            if phase == "train" and method in REFERENCES:
                fail(f"{method} is a reference driver: it does not learn; run `hmp eval --method {method} --out DIR`")
            if phase == "eval" and method in LEARNERS:
                fail(f"{method} learns: `hmp train --method {method}` first, then `hmp eval --run DIR`")
            prof = load_profile(profile)
            fresh = not resume
        else:
            cfg_file = run / "config.json"
            if not cfg_file.is_file():
                fail(f"{run}: not a run directory (no config.json); start one with `hmp train`")
            cfg = json.loads(cfg_file.read_text())
            prof, method, seed = Profile.from_dict(cfg["profile"]), cfg["method"], cfg["seed"]
            scenario = str(resolve_stored(cfg["scenario"]))  # stored relative to the repository root
            fresh = False
        names = [s.name for s in prof.stages]
        until = {"train": prof.stage_start("test") if "test" in names else None,
                 "test": prof.stage_start(names[-1]) if len(names) > 1 else None, "eval": None}[phase]
        with _progress() as p:
            run_one(method, seed, prof, run, resume=not fresh, force=force, scenario=scenario, until_epoch=until,
                    on_epoch=_Bars(p))
    except typer.Exit:
        raise
    except _errors() as exc:
        fail(str(exc))
    typer.echo(f"{phase}: {method} seed {seed} -> {run}")
    if phase == "train" and until == 0:
        typer.echo(f"profile {prof.name} has no offline stages: nothing to train; `hmp test --run {run}` learns")


def train(out: Path = typer.Option(..., "--out", help="Run directory to create."),
          method: str = typer.Option("mps", help=f"One of {', '.join(METHODS)}."),
          seed: int = typer.Option(0, help="Run seed."),
          profile: str = typer.Option("full", help="Profile name in experiments/profiles/ or a YAML file."),
          scenario: Optional[str] = typer.Option(None, help="Scenario YAML (default: the paper's intersection)."),
          resume: bool = typer.Option(False, help="Continue a killed run in OUT."),
          force: bool = typer.Option(False, help="Overwrite a non-empty OUT.")):
    """Offline learning: stage 0 (empty road), then each subtask alone (paper III.B)."""
    _run_phase(out, "train", method, seed, profile, resume, force, scenario)


def test(run: Path = typer.Option(..., "--run", help="A run directory made by `hmp train`.")):
    """Test stage: all subtasks, each present with probability 0.5; learning continues (Fig. 5)."""
    _run_phase(run, "test", None, 0, "", True, False, None)


def evaluate(run: Optional[Path] = typer.Option(None, "--run", help="A run directory that finished `hmp test`."),
             method: Optional[str] = typer.Option(None, help=f"A reference driver ({', '.join(REFERENCES)}) instead "
                                                             "of --run: it needs no training."),
             out: Optional[Path] = typer.Option(None, "--out", help="With --method: the run directory to create."),
             seed: int = typer.Option(0, help="With --method: run seed (the evaluation epochs' seeds follow from it)."),
             profile: str = typer.Option("full", help="With --method: profile name or YAML file."),
             scenario: Optional[str] = typer.Option(None, help="With --method: scenario YAML (default: the profile's env)."),
             force: bool = typer.Option(False, help="With --method: overwrite a non-empty OUT; with --background: "
                                                    "evaluate again."),
             background: Optional[str] = typer.Option(None, help="With --run (a finished run): a robustness evaluation "
                                                                 "of its policy under this background density (none, "
                                                                 "light, dense) into RUN/robustness/; metrics.csv is "
                                                                 "not touched."),
             episodes: Optional[int] = typer.Option(None, min=1, help="With --background: the first N evaluation "
                                                                      "epochs (default: all of the profile's)."),
             record: int = typer.Option(1, min=0, help="With --background: episodes saved for `hmp replay`.")):
    """Evaluation: greedy, no learning; the epochs Table II is computed from. A learner is evaluated from its
    run (--run); a reference driver runs the same evaluation epochs from scratch (--method, --out). A
    finished run's policy drives its evaluation epochs again into RUN/robustness/ (metrics.csv is not
    touched): with --background in SUMO's own traffic (`hmp table` adds it to robustness.md), without it
    under none, which reproduces the run's own evaluation."""
    if (run is None) == (method is None):
        fail("give either --run DIR (a learner's run) or --method NAME --out DIR (a reference driver)")
    if run is not None and background is None and (run / "DONE").is_file():
        background = "none"  # a finished run (e.g. a committed one): its policy drives the evaluation epochs again
    if background is not None:
        if run is None:
            fail("--background evaluates a finished run: give --run DIR")
        robustness_one(run, background, episodes, record, force)
        return
    if method is not None:
        if out is None:
            fail("--method needs --out DIR, the run directory to create")
        _run_phase(out, "eval", method, seed, profile, False, force, scenario)
    else:
        _run_phase(run, "eval", None, 0, "", True, False, None)


_VARIANT_HELP = ("NAME=DIR: a variant's finished runs under DIR (one method) as a labelled extra column of Table II "
                 "and the comparisons; repeatable.")


def reproduce(profile: str = typer.Option("full", help="full (the paper's schedule), quick (minutes), direct (no "
                                                      "curriculum: the test stage from epoch 0) or a YAML file."),
              out: Optional[Path] = typer.Option(None, help="Where runs and results go (default: experiments/results for "
                                                             "full, experiments/results/<profile> otherwise)."),
              jobs: int = typer.Option(os.cpu_count() or 1, min=1, help="Parallel runs (local pool)."),
              executor: str = typer.Option("pool", help="pool (local processes) or ray."),
              address: Optional[str] = typer.Option(None, help="Ray cluster address (with --executor ray)."),
              seeds: Optional[int] = typer.Option(None, min=1, help="Override the profile's seed count."),
              methods: Optional[str] = typer.Option(None, help="Comma-separated subset of methods."),
              resume: bool = typer.Option(False, help="Continue unfinished runs; finished ones are kept."),
              force: bool = typer.Option(False, help="Overwrite existing runs."),
              variant: Optional[list[str]] = typer.Option(None, help=_VARIANT_HELP)):
    """All methods x seeds through the whole protocol in parallel, then Table II and Figs. 4-6."""
    from hmp.analysis.comparison_report import parse_variants

    try:
        variants = parse_variants(variant)
        prof = load_profile(profile)
        chosen = prof.methods if methods is None else tuple(m.strip() for m in methods.split(","))
        bad = set(chosen) - set(METHODS)
        if bad:
            fail(f"unknown method(s) {sorted(bad)}; choose from {list(METHODS)}")
        if executor not in ("pool", "ray"):
            fail(f"unknown executor {executor!r}; choose pool or ray")
        root = out or (RESULTS_DIR if prof.name == "full" else RESULTS_DIR / prof.name)
        runs_root = root / "runs"
        specs = plan(prof, runs_root, chosen, range(seeds or prof.seeds))
        existing = [s for s in specs if Path(s.run_dir).exists() and any(Path(s.run_dir).iterdir())]
        if existing and not (resume or force):
            fail(f"{runs_root}: {len(existing)} run(s) already exist; use --resume to continue or --force to overwrite")
        t0 = time.time()
        console.print(f"reproduce: {len(specs)} runs ({', '.join(chosen)} x {seeds or prof.seeds} seeds), profile "
                      f"{prof.name} ({prof.total_epochs} epochs each), {executor} with {jobs} job(s) -> {root}")

        def report(r):
            if not r.ok:
                console.print(f"[red]run failed[/red] {r.spec.method} seed {r.spec.seed}: {r.error.splitlines()[0]}")

        if executor == "pool":
            with _progress() as p:
                results = run_pool(specs, prof, jobs, resume, force, None, _Bars(p), report)
        else:
            results = run_ray(specs, prof, address, jobs, resume, force, None, report)
        failed = [r for r in results if not r.ok]
        kept = sum(r.skipped for r in results)
        elapsed = time.time() - t0
        if kept:
            console.print(f"kept {kept} run(s) that had finished before (under {runs_root}); --force reruns them")
        console.print(f"{len(results) - kept} run(s) finished in {elapsed / 60:.1f} min; {len(failed)} failed")
        if len(failed) == len(results):
            fail("every run failed; see the messages above", 1)
        _write_results(runs_root, root, prof.name, elapsed, jobs, executor, ran=len(results) - kept, kept=kept,
                       variants=variants)
        if failed:
            fail(f"{len(failed)} run(s) failed; rerun with --resume to retry them", 1)
    except typer.Exit:
        raise
    except _errors() as exc:
        fail(str(exc))


def _write_results(runs_root: Path, out: Path, profile: str, elapsed_s: float | None = None, jobs: int | None = None,
                   executor: str | None = None, ran: int | None = None, kept: int = 0,
                   variants: dict[str, Path] | None = None) -> None:
    """Table II, durations, drivers and figures from the finished runs under ``runs_root``. With
    ``elapsed_s`` (a sweep just ran) the provenance gives its wall time and, when ``kept`` of its runs
    had finished before and were not rerun, for how many (``ran``) it stands; ``ran == 0``: the call
    only rebuilt the tables."""
    from hmp.analysis.drivers import driver_shares, drivers_markdown
    from hmp.analysis.durations import durations_markdown, run_durations
    import pandas as pd

    from hmp.analysis.comparison_report import load_variants, write_comparisons
    from hmp.analysis.ceiling import write_ceiling
    from hmp.analysis.failures import write_failures
    from hmp.analysis.table import find_runs, load_metrics, per_seed_rates, table2, to_markdown

    out.mkdir(parents=True, exist_ok=True)
    runs = find_runs(runs_root, finished_only=True)  # Table II and figures from finished runs only
    metrics = load_metrics(runs)
    v_all, v_metrics, v_runs, labels = load_variants(variants or {})  # Table II's extra columns
    both = pd.concat([metrics, v_metrics], ignore_index=True) if len(v_metrics) else metrics
    t = table2(both)
    t.to_csv(out / "table2.csv", index=False)
    per_seed = per_seed_rates(both)
    per_seed.to_csv(out / "table2_seeds.csv", index=False)
    where = repo_relative(runs_root)  # no path of this machine in files that may be committed
    extra = "".join(f" --variant {n}={repo_relative(d)}" for n, d in (variants or {}).items())
    made_by = f"`hmp reproduce --profile {profile}{extra}`" if elapsed_s is not None else f"`hmp table {where}{extra}`"

    def provenance(rs: list[Path], beside: str = "") -> str:
        versions = sorted({json.loads((r / "config.json").read_text())["code_version"] for r in rs})
        return (f"Produced by {made_by} from {len(runs)} finished runs under `{where}`{beside}, code version(s) "
                f"{', '.join(versions)}, on {time.strftime('%Y-%m-%d')}; machine: {machine_line()}"
                + _sweep_note(elapsed_s, jobs, executor, ran, kept))

    prov = provenance(runs)  # the files without the variants' columns
    prov_v = provenance(runs + v_all, "".join(f" and {len(rs)} of variant {n} under `{repo_relative(variants[n])}`"
                                              for n, rs in v_runs.items()))
    (out / "table2.md").write_text(to_markdown(t, prov_v, per_seed, labels))
    decisive = write_comparisons(runs, metrics, out, prov_v, v_runs, labels)
    d = run_durations(runs)
    if not d.empty:
        d.to_csv(out / "durations.csv", index=False)
        (out / "durations.md").write_text(durations_markdown(d, provenance=prov))
    drivers = driver_shares(runs)
    if not drivers.empty:
        drivers.to_csv(out / "drivers.csv", index=False)
        (out / "drivers.md").write_text(drivers_markdown(drivers, prov))
    _write_zone_usage(runs, out, prov)
    _write_retention(runs, metrics, out, prov)
    write_failures(runs + v_all, both, out, prov_v, labels)
    write_ceiling(per_seed, out, prov_v, labels)
    write_robustness(runs, out, prov)
    _write_figures(metrics, runs, out)
    console.print(f"wrote {out / 'table2.md'}, {out / 'table2.csv'}, comparisons, durations, drivers, zones, retention, "
                  "reuse, robustness, failures, ceiling and figures")
    typer.echo((out / "table2.md").read_text())
    typer.echo(decisive)



def _write_zone_usage(runs, out: Path, prov: str) -> None:
    """zones.md/csv (which MP drove which share of each zone's steps in the recorded evaluation episodes,
    with each MP's creation stage from the run's ``mp_library.json``) and fig_route_mps.png."""
    from hmp.analysis.drivers import (figure_route_drivers, library_markdown, library_summary, mp_libraries,
                                      zone_usage, zone_usage_markdown)

    z = zone_usage(runs)
    if z.empty:
        return
    libraries = mp_libraries(runs)
    library = {int(cfg["seed"]): {int(m["id"]): m for m in desc["mps"]} for cfg, desc in libraries}
    z.to_csv(out / "zones.csv", index=False)
    lib = library_summary(libraries)
    if not lib.empty:
        lib.to_csv(out / "libraries.csv", index=False)
    (out / "zones.md").write_text(zone_usage_markdown(z, library) + ("" if lib.empty else "\n" + library_markdown(lib))
                                  + "\n" + prov + "\n")
    figure_route_drivers(runs, out / "fig_route_mps.png")


def _write_retention(runs, metrics, out: Path, prov: str) -> None:
    """retention.md/csv, forgetting.csv and fig_retention.png from the runs' probes; reuse.md/csv from the
    test stage's metrics (hmp.analysis.retention)."""
    from hmp.analysis.figures import figure_retention
    from hmp.analysis.retention import (forgetting, load_probes, retention, retention_markdown, reuse, reuse_markdown,
                                        subtask_stages)

    stages = json.loads((runs[0] / "config.json").read_text())["profile"]["stages"]
    own, offline_end, _ = subtask_stages(stages)
    probes = load_probes(runs)
    if not probes.empty:
        ret, forg = retention(probes), forgetting(probes, stages)
        ret.to_csv(out / "retention.csv", index=False)
        forg.to_csv(out / "forgetting.csv", index=False)
        text = retention_markdown(ret, forg, prov)
        if not own:
            text += ("\nForgetting does not apply to these runs: their profile has no learning stage with one subtask "
                     "alone, so there is nothing learnt earlier to forget.\n")
        (out / "retention.md").write_text(text)
        figure_retention(ret, out / "fig_retention.png")
    r = reuse(metrics)
    if not r.empty:
        r.to_csv(out / "reuse.csv", index=False)
        text = reuse_markdown(r, prov)
        if offline_end is None:
            text = ("Reuse does not apply to these runs: their profile has no offline stage before the test stage, so "
                    "every learner starts the test stage from scratch, and the numbers below describe learning from "
                    "scratch, not reuse.\n\n" + text)
        (out / "reuse.md").write_text(text)


def _sweep_note(elapsed_s: float | None, jobs: int | None, executor: str | None, ran: int | None, kept: int) -> str:
    if elapsed_s is None:
        return "."
    if ran == 0:
        return f"; this call ran no run ({kept} had finished before) and only rebuilt the tables."
    of = f" for the {ran} run(s) it ran ({kept} had finished before)" if kept else ""
    return f"; sweep wall time {elapsed_s / 60:.1f} min with {jobs} {executor} job(s){of}."


def _write_figures(metrics, runs, out: Path) -> None:
    from hmp.analysis.figures import OFFLINE_TITLES, figure4, figure5, figure6

    if set(OFFLINE_TITLES) & set(metrics["stage"]):  # a profile without offline stages (direct) has no Fig. 4
        figure4(metrics, out / "fig4_offline.png")
    figure5(metrics, out / "fig5_test.png")

    episodes = [f for r in runs for f in eval_episode_files(r)[:1]]
    if episodes:
        figure6(episodes, out / "fig6_kinematics.png")


def table(runs: Path = typer.Argument(..., help="Directory holding run directories (searched recursively)."),
          out: Optional[Path] = typer.Option(None, help="Where to write table2.md/csv and figures (default: RUNS/..)"),
          variant: Optional[list[str]] = typer.Option(None, help=_VARIANT_HELP)):
    """Table II (Markdown + CSV), the decisive comparisons (IQM, P(improvement) over DDPG, power) and
    Figs. 4-6 from saved run directories."""
    from hmp.analysis.comparison_report import parse_variants

    try:
        _write_results(runs, out or runs.parent, "", variants=parse_variants(variant))
    except typer.Exit:
        raise
    except _errors() as exc:
        fail(str(exc))


def figures(runs: Path = typer.Argument(..., help="Directory holding run directories."),
            out: Path = typer.Option(Path("."), help="Output directory for the PNGs."),
            variant: Optional[list[str]] = typer.Option(None, help=_VARIANT_HELP)):
    """Figs. 4, 5 and 6, the performance profiles and the goal per seed as PNG from saved files only."""
    from hmp.analysis.comparison_report import all_scores, load_variants, parse_variants, write_figures
    from hmp.analysis.table import find_runs, load_metrics

    try:
        variants = parse_variants(variant)
        rs = find_runs(runs, finished_only=True)
        out.mkdir(parents=True, exist_ok=True)
        metrics = load_metrics(rs)
        _write_figures(metrics, rs, out)
        _, _, v_runs, labels = load_variants(variants)
        write_figures(all_scores(rs, metrics, v_runs), out, labels)
    except typer.Exit:
        raise
    except _errors() as exc:
        fail(str(exc))
    typer.echo(f"figures written to {out}")
