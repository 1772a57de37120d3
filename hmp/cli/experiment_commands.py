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
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)

from hmp.input_errors import CheckpointError, NetworkError, NoRunsError, ScenarioError, SumoError
from hmp.experiments.executors import plan, run_pool, run_ray
from hmp.experiments.methods import BOUNDS, LEARNERS, METHODS, REFERENCES
from hmp.experiments.numerics import machine_line
from hmp.experiments.profile import Profile, ProfileError, load_profile
from hmp.experiments.rundir import RunDirError
from hmp.experiments.runner import check_resume, resumable_epoch, run_one
from hmp.paths import repo_relative, resolve_stored
from hmp.replay.run_episodes import eval_episode_files

from .artefact_commands import robustness_one, write_robustness
from .errors import fail

console = Console(stderr=True, soft_wrap=True)  # a piped line is not wrapped at 80 columns
RESULTS_DIR = Path(__file__).resolve().parents[2] / "experiments" / "results"


def _errors():
    return (ProfileError, RunDirError, CheckpointError, ScenarioError, NetworkError, SumoError, NoRunsError,
            FileNotFoundError, ValueError, KeyError, RuntimeError)


def _progress() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TextColumn("{task.fields[stage]:<18} return(EMA) {task.fields[ema]:>8} goal {task.fields[goal]:>5}"),
                    TimeElapsedColumn(), TimeRemainingColumn(), console=console, refresh_per_second=2, disable=not console.is_terminal
                    and os.environ.get("HMP_PROGRESS") != "1")


class _Bars:
    """One rich task per run; also prints a plain line every 10% when stderr is not a terminal. For a sweep
    (``n_runs``), one more task above them: "run k of n" with the time left, from the epochs this call ran."""

    def __init__(self, progress: Progress, n_runs: int | None = None, epochs_per_run: int = 0) -> None:
        self.p, self.tasks, self._last_pct = progress, {}, {}
        self.last_epoch = None  # the epochs done when the last report came (the Ctrl-C message names it)
        self.n_runs, self.per_run = n_runs, epochs_per_run
        self._epoch, self._first, self._finished, self._t0 = {}, {}, set(), time.time()
        self._overall_pct = None
        self.overall = None
        if n_runs:
            self.overall = progress.add_task(f"run 0 of {n_runs}", total=n_runs * epochs_per_run, stage="", ema="",
                                             goal="")

    def run_done(self, key) -> None:
        """A run finished (or was kept as finished before): it counts whole in the overall figures."""
        self._finished.add(key)
        self._epoch[key] = self.per_run
        self._overall()

    def eta_s(self) -> float | None:
        ran = sum(self._epoch[k] - self._first.get(k, self._epoch[k]) for k in self._epoch)
        left = self.n_runs * self.per_run - sum(self._epoch.values())
        return None if ran <= 0 else (time.time() - self._t0) / ran * left

    def _overall(self) -> None:
        if self.overall is None:
            return
        k = min(self.n_runs, len(set(self._epoch) | self._finished))
        done = sum(self._epoch.values())
        self.p.update(self.overall, completed=done, description=f"run {k} of {self.n_runs}")
        pct = int(10 * done / max(1, self.n_runs * self.per_run))
        if self.p.disable and pct != self._overall_pct:
            self._overall_pct = pct
            eta = self.eta_s()
            console.print(f"run {k} of {self.n_runs} started, {len(self._finished)} finished, {10 * pct}% of the "
                          f"sweep's epochs; ETA {'unknown' if eta is None else _duration(eta)}", markup=False,
                          highlight=False)

    def __call__(self, pr) -> None:
        self.last_epoch = pr.epoch
        key = (pr.method, pr.seed)
        if key not in self.tasks:
            self.tasks[key] = self.p.add_task(f"{pr.method:<9} seed {pr.seed}", total=pr.total, stage="", ema="", goal="")
            self._first[key] = pr.epoch - 1
        self._epoch[key] = pr.epoch
        self.p.update(self.tasks[key], completed=pr.epoch, stage=pr.stage, ema=f"{pr.return_ema:.1f}",
                      goal=f"{100 * pr.success_so_far:.0f}%")
        pct = int(10 * pr.epoch / pr.total)
        if self.p.disable and self._last_pct.get(key) != pct:
            self._last_pct[key] = pct
            console.print(f"[{pr.method} seed {pr.seed}] epoch {pr.epoch}/{pr.total} {pr.stage} "
                          f"return(EMA) {pr.return_ema:.1f} goal so far {100 * pr.success_so_far:.0f}%", markup=False,
                          highlight=False)
        self._overall()


_SET_HELP = ("KEY=VALUE: change one profile setting, a dotted path into the profile, e.g. seeds=3, epoch_scale=0.1, "
             "agents.ddpg.ddpg.actor_lr=3e-4; checked against the settings' types and recorded in config.json; "
             "repeatable.")


def _phase_ranges(prof: Profile) -> dict[str, tuple[int, int]]:
    """The global epochs [start, end) of each phase: train the offline stages, test the test stage, eval the last."""
    names = [s.name for s in prof.stages]
    eval_start = prof.stage_start(names[-1]) if len(names) > 1 else 0
    test_start = prof.stage_start("test") if "test" in names else eval_start
    return {"train": (0, test_start), "test": (test_start, eval_start), "eval": (eval_start, prof.total_epochs)}


def _phase_of(ranges: dict[str, tuple[int, int]], epoch: int) -> str:
    return next((ph for ph, (a, b) in ranges.items() if a <= epoch < b), "eval")


def _command(phase: str, run: Path) -> str:
    return f"`hmp train --resume --out {run}`" if phase == "train" else f"`hmp {phase} --run {run}`"


def _check_out(out: Path | None, option: str = "--out") -> None:
    if out is not None and out.exists() and not out.is_dir():
        fail(f"{option} {out}: exists and is not a directory; give a directory (a new one, or a run's)")


def _check_seed(seed: int | None) -> None:
    if seed is not None and seed < 0:
        fail(f"--seed: expected a non-negative integer, got {seed}")


def _pace_s(method: str, prof: Profile) -> tuple[float, str] | None:
    """Seconds per epoch of ``method`` at the pace of the committed full runs (durations.csv), scaled by the
    profile's episode cap; None where they did not time it."""
    import csv

    f = RESULTS_DIR / "durations.csv"
    if not f.is_file():
        return None
    rows = [r for r in csv.DictReader(f.open()) if r["method"] == method and float(r["epochs"]) > 0]
    if not rows:
        return None
    per_epoch = sum(60 * float(r["wall_min"]) / float(r["epochs"]) for r in rows) / len(rows)
    machine = rows[0].get("machine", "")
    return per_epoch * min(1.0, prof.max_steps / 1000), (f"the pace of the committed full runs"
                                                          f"{' on ' + machine if machine and machine != 'not recorded' else ''}"
                                                          " (experiments/results/durations.csv)")


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 90 else (f"{seconds / 60:.0f} min" if seconds < 5400 else
                                                     f"{seconds / 3600:.1f} h")


def _plan_line(phase: str, method: str, seed: int, prof: Profile, start: int, end: int, learns: bool) -> str:
    stages, e = [], 0
    for st in prof.stages:
        a, b = max(start, e), min(end, e + st.epochs)
        if a < b:
            stages.append(f"{st.name} {b - a}")
        e += st.epochs
    sets = "".join(f" --set {o}" for o in prof.overrides)
    pace = _pace_s(method, prof)
    est = "" if pace is None else f"; about {_duration(pace[0] * (end - start))} at {pace[1]}"
    return (f"{phase}: {method} seed {seed}, profile {prof.name}{sets}: epochs {start}..{end - 1} of "
            f"{prof.total_epochs} ({', '.join(stages)}), {'learning' if learns else 'greedy, no learning'}{est}")


class _Interrupted(Exception):
    pass


def _run_phase(run: Path, phase: str, method: str | None, seed: int | None, profile: str | None, resume: bool,
               force: bool, scenario: str | None, sets: list[str] | None = None) -> None:
    """One phase of one run. ``train`` (and ``eval --method``) make a run or, with ``resume``, continue the
    one in ``run`` after checking that it is the same run; ``test`` and ``eval --run`` continue a run and
    never run an earlier phase: they refuse, naming the phase that is missing and the command that runs it."""
    _check_out(run)
    _check_seed(seed)
    bars = None
    try:
        if phase == "train" or (phase == "eval" and method is not None):  # `hmp train`, or `hmp eval --method`
            method, prof, seed, scenario, fresh = _new_run(run, phase, method, seed, profile, resume, scenario, sets)
        else:
            method, prof, seed, scenario, fresh = _started_run(run, sets)
        ranges = _phase_ranges(prof)
        start, end = ranges[phase]
        if method in REFERENCES:
            start = ranges["eval"][0]
        elif method in BOUNDS and phase == "train":  # the imitation bound: its fit, then the evaluation epochs
            start, end = ranges["eval"]
        if not fresh:
            start = _resume_at(run, phase, method, seed, prof, scenario, ranges, start, end)
            if start is None:  # the phase has finished
                return
        if phase == "train" and start >= end and not fresh:
            typer.echo(f"profile {prof.name} has no offline stages: nothing to train; `hmp test --run {run}` learns")
            return
        plan_line = _plan_line(phase, method, seed, prof, start, end, phase != "eval") if start < end else None

        def announce() -> None:  # once the env and the run directory are ready: bad input has been refused
            if plan_line is not None:
                console.print(plan_line, markup=False, highlight=False)
        with _progress() as p:
            bars = _Bars(p)
            try:
                run_one(method, seed, prof, run, resume=not fresh, force=force, scenario=scenario,
                        until_epoch=None if end >= prof.total_epochs else end, on_epoch=bars, on_start=announce)
            except KeyboardInterrupt:
                raise _Interrupted() from None
    except typer.Exit:
        raise
    except _Interrupted:
        at = bars.last_epoch if bars is not None and bars.last_epoch is not None else start
        _say_interrupted(run, phase, prof, ranges, at)
    except _errors() as exc:
        fail(str(exc))
    typer.echo(f"{phase}: {method} seed {seed} -> {run}")
    if phase == "eval":
        _print_eval(run / "metrics.csv", prof.stages[-1].name, f"{method} seed {seed}")
    if phase == "train" and end == 0:
        typer.echo(f"profile {prof.name} has no offline stages: nothing to train; `hmp test --run {run}` learns")


def _new_run(run: Path, phase: str, method: str | None, seed: int | None, profile: str | None, resume: bool,
             scenario: str | None, sets: list[str] | None) -> tuple[str, Profile, int, str | None, bool]:
    """Method, profile, seed, scenario and whether it starts afresh, for `hmp train` and `hmp eval --method`:
    from the options, and with ``resume`` from the run's config.json where an option is not given."""
    cfg_file = run / "config.json"
    stored = json.loads(cfg_file.read_text()) if resume and cfg_file.is_file() else None
    method = method or (stored["method"] if stored else "mps")
    _check_method(phase, method)
    if stored is not None and profile is None and not sets:
        prof = Profile.from_dict(stored["profile"])  # resume what the run is
    else:
        prof = load_profile(profile or (stored["profile"]["name"] if stored else "full"), sets)
    seed = seed if seed is not None else (int(stored["seed"]) if stored else 0)
    if stored is not None and scenario is None:
        scenario = str(resolve_stored(stored["scenario"]))
    fresh = not resume
    if resume and not run.is_dir():
        fail(f"--out {run}: no run to resume here (drop --resume to start one)")
    if stored is None and resume and run.is_dir() and any(run.iterdir()):
        fail(f"--out {run}: not a run directory (no config.json); nothing to resume")
    return method, prof, seed, scenario, fresh


def _check_method(phase: str, method: str) -> None:
    """Refuse a method that is unknown or that ``phase`` does not run (a reference driver does not train, a
    learner or the imitation bound is not evaluated from scratch)."""
    if method not in METHODS:
        fail(f"unknown method {method!r}; choose one of {list(METHODS)}")
    if phase == "train" and method in REFERENCES:
        fail(f"{method} is a reference driver: it does not learn; run `hmp eval --method {method} --out DIR`")
    if phase == "eval" and method in LEARNERS:
        fail(f"{method} learns: `hmp train --method {method}` first, then `hmp eval --run DIR`")
    if phase == "eval" and method in BOUNDS:
        fail(f"{method} fits by DAgger before its evaluation epochs (learning): `hmp train --method {method} "
             "--out DIR` fits it and drives them")


def _started_run(run: Path, sets: list[str] | None) -> tuple[str, Profile, int, str, bool]:
    """Method, profile, seed and scenario of the run that `hmp test` and `hmp eval --run` continue (its config.json)."""
    cfg_file = run / "config.json"
    if not cfg_file.is_file():
        fail(f"{run}: not a run directory (no config.json); start one with `hmp train`")
    if sets:
        fail(f"--set changes a profile, and {run} has its own (config.json): `hmp train --set ...` makes a "
             "run with it")
    cfg = json.loads(cfg_file.read_text())
    prof, method, seed = Profile.from_dict(cfg["profile"]), cfg["method"], cfg["seed"]
    scenario = str(resolve_stored(cfg["scenario"]))  # stored relative to the repository root
    return method, prof, seed, scenario, False


def _resume_at(run: Path, phase: str, method: str, seed: int, prof: Profile, scenario: str | None,
               ranges: dict[str, tuple[int, int]], start: int, end: int) -> int | None:
    """The epoch a started run continues ``phase`` from, once it is checked to be the same run; None (said so)
    where the phase has finished. Refuses a run whose earlier phase has not finished."""
    if phase == "train" or method in REFERENCES:
        check_resume(run, method, seed, prof, None if scenario is None else repo_relative(Path(scenario)))
    done = resumable_epoch(run, prof)
    if done < start and method not in REFERENCES + BOUNDS:
        before = _phase_of(ranges, done)
        fail(f"{run}: `{before}` has not finished ({done - ranges[before][0]} of its "
             f"{ranges[before][1] - ranges[before][0]} epochs done); `hmp {phase}` runs only its own phase: "
             f"{_command(before, run)} runs `{before}` first")
    if done >= end:
        nxt = _phase_of(ranges, done)
        typer.echo(f"{phase}: {method} seed {seed} in {run}: already finished (epochs {start}..{end - 1}), "
                   f"nothing to do" + (f"; next: {_command(nxt, run)}" if done < prof.total_epochs
                                       else "; the run is finished"))
        return None
    return max(start, done)


def _say_interrupted(run: Path, phase: str, prof: Profile, ranges: dict[str, tuple[int, int]], at: int) -> None:
    """Ctrl-C during a phase: where it stopped, what the last checkpoint keeps and the command that continues."""
    kept = resumable_epoch(run, prof) if (run / "config.json").is_file() else 0
    cont = "train" if kept < ranges["test"][0] else phase
    console.print(f"interrupted at epoch {at} of {prof.total_epochs} ({prof.stage_at(min(at, prof.total_epochs - 1))[0].name}); "
                  f"the last checkpoint keeps epochs 0..{kept - 1}; {_command(cont, run)} continues from epoch "
                  f"{kept}", markup=False, highlight=False)
    raise typer.Exit(130)


def _wilson(k: int, n: int) -> tuple[float, float]:
    import math

    if n == 0:
        return (math.nan, math.nan)
    z, p = 1.96, k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, c - h), min(1.0, c + h)


def _mean_ci(xs: list[float]) -> tuple[float, float, float]:
    import math

    n = len(xs)
    m = sum(xs) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1)) if n > 1 else math.nan
    h = 1.96 * sd / math.sqrt(n) if n > 1 else math.nan
    return m, m - h, m + h


def eval_summary(rows: list[dict], what: str) -> str:
    """goal, collision, time-out, return and speed of evaluation episodes with 95% intervals (Wilson for the
    rates, normal for the means), one line."""
    n = len(rows)
    parts = []
    for col in ("goal", "collision", "timeout"):
        k = sum(int(r[col]) for r in rows)
        lo, hi = _wilson(k, n)
        parts.append(f"{col.replace('timeout', 'time-out')} {100 * k / n:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]")
    for col, name, fmt in (("return", "return", ".1f"), ("mean_speed_mps", "speed", ".2f")):
        m, lo, hi = _mean_ci([float(r[col]) for r in rows])
        ci = f"[{lo:{fmt}}, {hi:{fmt}}]" if n > 1 else "[no interval from one episode]"
        parts.append(f"{name} {m:{fmt}}{' m/s' if name == 'speed' else ''} {ci}")
    return f"{what}: {n} evaluation episodes: " + ", ".join(parts) + " (95% intervals)"


def _print_eval(metrics_file: Path, stage: str, what: str) -> None:
    import csv

    with open(metrics_file, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["stage"] == stage]
    if rows:
        typer.echo(eval_summary(rows, what))


def train(out: Path = typer.Option(..., "--out", help="Run directory to create (or, with --resume, to continue)."),
          method: Optional[str] = typer.Option(None, help=f"One of {', '.join(METHODS)} (default: mps; with --resume: "
                                                          "the run's)."),
          seed: Optional[int] = typer.Option(None, help="Run seed (default: 0; with --resume: the run's)."),
          profile: Optional[str] = typer.Option(None, help="Profile name in experiments/profiles/ or a YAML file "
                                                           "(default: full, the paper's schedule, hours; tiny and "
                                                           "quick are short; with --resume: the run's)."),
          scenario: Optional[str] = typer.Option(None, help="Scenario YAML (default: the paper's intersection)."),
          resume: bool = typer.Option(False, help="Continue a killed run in OUT (checked against its config.json)."),
          force: bool = typer.Option(False, help="Overwrite a non-empty OUT."),
          set_: Optional[list[str]] = typer.Option(None, "--set", help=_SET_HELP)):
    """Offline learning: stage 0 (empty road), then each subtask alone (paper III.B). Prints what it will run
    (profile, epochs, an estimate of the time) before it starts."""
    _run_phase(out, "train", method, seed, profile, resume, force, scenario, set_)


def test(run: Path = typer.Option(..., "--run", help="A run directory that finished `hmp train`."),
         set_: Optional[list[str]] = typer.Option(None, "--set", help="Refused: a run keeps its profile.",
                                                  hidden=True)):
    """Test stage: all subtasks, each present with probability 0.5; learning continues (Fig. 5). Runs the
    test stage only: on a run whose `train` has not finished it refuses and names the command."""
    _run_phase(run, "test", None, None, None, True, False, None, set_)


def evaluate(run: Optional[Path] = typer.Option(None, "--run", help="A run directory that finished `hmp test`."),
             method: Optional[str] = typer.Option(None, help=f"A reference driver ({', '.join(REFERENCES)}) instead "
                                                             "of --run: it needs no training."),
             out: Optional[Path] = typer.Option(None, "--out", help="With --method: the run directory to create. With "
                                                                    "--run of a finished run: a folder for the "
                                                                    "evaluation's files (default: none, stdout only)."),
             seed: Optional[int] = typer.Option(None, help="With --method: run seed (default 0; the evaluation "
                                                           "epochs' seeds follow from it)."),
             profile: Optional[str] = typer.Option(None, help="With --method: profile name or YAML file (default: full)."),
             scenario: Optional[str] = typer.Option(None, help="With --method: scenario YAML (default: the profile's env)."),
             force: bool = typer.Option(False, help="With --method: overwrite a non-empty OUT; with --background: "
                                                    "evaluate again."),
             background: Optional[str] = typer.Option(None, help="With --run (a finished run): a robustness evaluation "
                                                                 "of its policy under this background density (none, "
                                                                 "light, dense) into RUN/robustness/ (or --out); "
                                                                 "metrics.csv is not touched."),
             episodes: Optional[int] = typer.Option(None, min=1, help="With --run of a finished run (with or without "
                                                                      "--background): the first N evaluation epochs "
                                                                      "(default: all of the profile's)."),
             record: int = typer.Option(1, min=0, help="With --run of a finished run: episodes saved for `hmp replay` "
                                                       "(with --out or --background)."),
             set_: Optional[list[str]] = typer.Option(None, "--set", help="With --method: " + _SET_HELP)):
    """Evaluation: greedy, no learning; the epochs Table II is computed from. A learner is evaluated from its
    run (--run), which must have finished `hmp test` (eval never runs an earlier phase); a reference driver
    runs the same evaluation epochs from scratch (--method, --out). A finished run's policy drives its
    evaluation epochs again and the results go to stdout (and to --out if given), nothing inside the run;
    with --background it runs in SUMO's own traffic into RUN/robustness/ (`hmp table` adds it to
    robustness.md). Prints goal, collision, time-out, return and speed with 95% intervals."""
    if (run is None) == (method is None):
        fail("give either --run DIR (a learner's run) or --method NAME --out DIR (a reference driver)")
    _check_out(out)
    _check_seed(seed)
    if run is not None and (run / "DONE").is_file() and background is None:
        _reevaluate(run, "none", episodes, record, out, force)  # a finished run: nothing is written inside it
        return
    if background is not None:
        if run is None:
            fail("--background evaluates a finished run: give --run DIR")
        _reevaluate(run, background, episodes, record, out, force)
        return
    if method is not None:
        if out is None:
            fail("--method needs --out DIR, the run directory to create")
        _run_phase(out, "eval", method, seed, profile, False, force, scenario, set_)
    else:
        if episodes is not None:
            fail("--episodes applies to a finished run's evaluation again; this run has not finished, and `hmp eval "
                 "--run` runs all of its evaluation epochs")
        _run_phase(run, "eval", None, None, None, True, False, None, set_)


def _reevaluate(run: Path, density: str, episodes: int | None, record: int, out: Path | None, force: bool) -> None:
    """A finished run's policy through its evaluation epochs under ``density``: into ``out`` if given, into
    RUN/robustness/ for a background density without ``out``, else into a temporary folder (stdout only)."""
    import csv
    import shutil
    import tempfile

    tmp = None
    if out is None and density == "none":
        tmp = Path(tempfile.mkdtemp(prefix="hmp-eval-"))
        where = tmp
    else:
        where = out
    try:
        result = robustness_one(run, density, episodes, record if tmp is None else 0, force or tmp is not None,
                                out_dir=where)
        with open(result, newline="") as f:
            rows = list(csv.DictReader(f))
        cfg = json.loads((run / "config.json").read_text())
        typer.echo(eval_summary(rows, f"eval: {cfg['method']} seed {cfg['seed']} (background {density})"))
        if tmp is None:
            typer.echo(f"wrote {result}")
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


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
              variant: Optional[list[str]] = typer.Option(None, help=_VARIANT_HELP),
              set_: Optional[list[str]] = typer.Option(None, "--set", help=_SET_HELP)):
    """All methods x seeds through the whole protocol in parallel, then Table II and Figs. 4-6. Shows the
    sweep's "run k of n" with an ETA, prints a short summary and leaves the tables in their files."""
    from hmp.analysis.comparison_report import parse_variants

    try:
        variants = parse_variants(variant)
        _check_out(out)
        prof = load_profile(profile, set_)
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
        todo = [s_ for s_ in specs if not (resume and (Path(s_.run_dir) / "DONE").is_file())]
        console.print(_sweep_line(prof, specs, todo, chosen, seeds or prof.seeds, executor, jobs, root), markup=False,
                      highlight=False)
        try:
            results = _run_sweep(specs, prof, executor, jobs, address, resume, force)
        except KeyboardInterrupt:
            done = sum(1 for s_ in specs if (Path(s_.run_dir) / "DONE").is_file())
            again = " ".join(["hmp reproduce", f"--profile {profile}", *(f"--set {o}" for o in set_ or ()),
                              *([f"--out {out}"] if out else []), *([f"--methods {methods}"] if methods else []),
                              *([f"--seeds {seeds}"] if seeds else []), "--resume"])
            console.print(f"interrupted: {done} of {len(specs)} runs finished (under {runs_root}); `{again}` keeps them "
                          "and continues the others from their last checkpoints", markup=False, highlight=False)
            raise typer.Exit(130)
        _sweep_results(results, prof, runs_root, root, time.time() - t0, jobs, executor, variants)
    except typer.Exit:
        raise
    except _errors() as exc:
        fail(str(exc))


def _sweep_line(prof: Profile, specs: list, todo: list, chosen: tuple[str, ...], n_seeds: int, executor: str,
                jobs: int, root: Path) -> str:
    """What `hmp reproduce` will run, with an estimate of the time where the committed runs timed every method."""
    sets = "".join(f" --set {o}" for o in prof.overrides)
    paces = [_pace_s(s_.method, prof) for s_ in todo]
    eval_epochs = prof.stages[-1].epochs
    est = ""
    if todo and all(p_ is not None for p_ in paces):
        total_s = sum(p_[0] * (eval_epochs if s_.method in REFERENCES else prof.total_epochs)
                      for p_, s_ in zip(paces, todo))
        est = (f"; about {_duration(total_s / min(jobs, len(todo)))} "
               f"at the pace of the committed full runs (experiments/results/durations.csv)")
    return (f"reproduce: {len(specs)} runs ({', '.join(chosen)} x {n_seeds} seeds), profile "
            f"{prof.name}{sets} ({prof.total_epochs} epochs each), {executor} with {jobs} job(s) -> {root}; "
            f"{len(todo)} to run{est}")


def _run_sweep(specs: list, prof: Profile, executor: str, jobs: int, address: str | None, resume: bool,
               force: bool) -> list:
    """Every run of ``specs`` on the pool or on ray, under the sweep's bars; a failed run is said when it ends."""
    bars = None

    def report(r):
        if bars is not None:
            bars.run_done((r.spec.method, r.spec.seed))
        if not r.ok:
            console.print(f"[red]run failed[/red] {r.spec.method} seed {r.spec.seed}: {r.error.splitlines()[0]}")

    with _progress() as p:
        bars = _Bars(p, len(specs), prof.total_epochs)
        if executor == "pool":
            return run_pool(specs, prof, jobs, resume, force, None, bars, report)
        return run_ray(specs, prof, address, jobs, resume, force, None, report)


def _sweep_results(results: list, prof: Profile, runs_root: Path, root: Path, elapsed: float, jobs: int,
                   executor: str, variants: dict[str, Path]) -> None:
    """The sweep's summary, then Table II and the figures (a profile with an evaluation stage); exit code 1
    if a run failed."""
    failed = [r for r in results if not r.ok]
    kept = sum(r.skipped for r in results)
    if kept:
        console.print(f"kept {kept} run(s) that had finished before (under {runs_root}); --force reruns them")
    console.print(f"{len(results) - kept} run(s) finished in {elapsed / 60:.1f} min; {len(failed)} failed")
    if len(failed) == len(results):
        fail("every run failed; see the messages above", 1)
    if prof.stages[-1].learn:  # e.g. the learner screen's profile: learning stages and probes only
        console.print(f"profile {prof.name} has no evaluation stage: runs only, no Table II", markup=False)
        if failed:
            fail(f"{len(failed)} run(s) failed; rerun with --resume to retry them", 1)
        return
    _write_results(runs_root, root, prof.name, elapsed, jobs, executor, ran=len(results) - kept, kept=kept,
                   variants=variants, summary_only=True)
    if failed:
        fail(f"{len(failed)} run(s) failed; rerun with --resume to retry them", 1)


def newest_run_date(runs: list[Path]) -> str:
    """The date the newest of ``runs`` finished (its DONE file holds the time), so that rebuilding the tables
    from unchanged runs gives byte-identical files (today's date would change them every day)."""
    dates = [(r / "DONE").read_text().strip()[:10] for r in runs if (r / "DONE").is_file()]
    return max(dates) if dates else "an unknown date"


def _written(out: Path, since: float) -> list[Path]:
    return sorted(p for p in out.iterdir() if p.is_file() and p.stat().st_mtime >= since)


def _write_results(runs_root: Path, out: Path, profile: str, elapsed_s: float | None = None, jobs: int | None = None,
                   executor: str | None = None, ran: int | None = None, kept: int = 0,
                   variants: dict[str, Path] | None = None, summary_only: bool = False) -> None:
    """Table II, durations, drivers and figures from the finished runs under ``runs_root``. With
    ``elapsed_s`` (a sweep just ran) the provenance gives its wall time and, when ``kept`` of its runs
    had finished before and were not rerun, for how many (``ran``) it stands; ``ran == 0``: the call
    only rebuilt the tables."""
    import pandas as pd

    from hmp.analysis.comparison_report import load_variants, write_comparisons
    from hmp.analysis.ceiling import write_ceiling
    from hmp.analysis.failures import write_failures
    from hmp.analysis.table import find_runs, load_metrics, per_seed_rates, table2, to_markdown

    out.mkdir(parents=True, exist_ok=True)
    t_start = time.time() - 1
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
                f"{', '.join(versions)}, on {newest_run_date(rs)}; machine: {machine_line()}"
                + _sweep_note(elapsed_s, jobs, executor, ran, kept))

    prov = provenance(runs)  # the files without the variants' columns
    prov_v = provenance(runs + v_all, "".join(f" and {len(rs)} of variant {n} under `{repo_relative(variants[n])}`"
                                              for n, rs in v_runs.items()))
    (out / "table2.md").write_text(to_markdown(t, prov_v, per_seed, labels))
    decisive = write_comparisons(runs, metrics, out, prov_v, v_runs, labels)
    _write_durations_and_drivers(runs, out, prov)
    _write_zone_usage(runs, out, prov)
    _write_retention(runs, metrics, out, prov)
    write_failures(runs + v_all, both, out, prov_v, labels, {r: n for n, rs in v_runs.items() for r in rs})
    write_ceiling(per_seed, out, prov_v, labels)
    write_robustness(runs, out, prov)
    _write_figures(metrics, runs, out)
    from hmp.analysis.figures import figure_captions

    figure_captions(out)  # figures.md: what each figure's line and band are
    _say_written(out, t_start, t, decisive, summary_only)


def _write_durations_and_drivers(runs, out: Path, prov: str) -> None:
    """durations.md/csv (each run's wall time, env steps and probes' share) and drivers.md/csv (who drove
    the recorded evaluation episodes' steps: an MP or the fallback), where the runs give them."""
    from hmp.analysis.drivers import driver_shares, drivers_markdown
    from hmp.analysis.durations import durations_markdown, run_durations

    d = run_durations(runs)
    if not d.empty:
        d.to_csv(out / "durations.csv", index=False)
        (out / "durations.md").write_text(durations_markdown(d, provenance=prov))
    drivers = driver_shares(runs)
    if not drivers.empty:
        drivers.to_csv(out / "drivers.csv", index=False)
        (out / "drivers.md").write_text(drivers_markdown(drivers, prov))


def _say_written(out: Path, since: float, t, decisive: str, summary_only: bool) -> None:
    """Name the files written into ``out``; then Table II's goal row and where the tables are (``summary_only``,
    `hmp reproduce`), or Table II and the decisive comparisons whole (`hmp table`)."""
    files = _written(out, since)
    typer.echo(f"wrote {len(files)} files into {out}: {', '.join(p.name for p in files)}")
    if summary_only:  # `hmp reproduce`: the goal of each column and the verdicts; the tables stay in their files
        goal = t[t["row"] == "goal"] if "row" in t.columns else t.iloc[0:0]
        typer.echo("Table II goal (mean [95% CI] over seeds): " + "; ".join(
            f"{r.method} {r.mean:.2f} [{r.ci_low:.2f}, {r.ci_high:.2f}]" for r in goal.itertuples()))
        typer.echo(f"the whole table: {out / 'table2.md'}; comparisons: {out / 'comparisons.md'}")
    else:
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
          out: Optional[Path] = typer.Option(None, help="The folder to write table2.md/csv, the comparisons and the "
                                                        "figures into (about 25 files; default: the folder above "
                                                        "RUNS, e.g. experiments/results for experiments/results/runs)."),
          variant: Optional[list[str]] = typer.Option(None, help=_VARIANT_HELP)):
    """Table II (Markdown + CSV), the decisive comparisons (IQM, P(improvement) over DDPG, power) and
    Figs. 4-6 from saved run directories, into --out (default: the folder above RUNS); says where it wrote."""
    from hmp.analysis.comparison_report import parse_variants

    _check_out(out)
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

    _check_out(out)
    try:
        variants = parse_variants(variant)
        rs = find_runs(runs, finished_only=True)
        out.mkdir(parents=True, exist_ok=True)
        metrics = load_metrics(rs)
        _write_figures(metrics, rs, out)
        _, _, v_runs, labels = load_variants(variants)
        write_figures(all_scores(rs, metrics, v_runs), out, labels)
        from hmp.analysis.figures import figure_captions

        figure_captions(out)
    except typer.Exit:
        raise
    except _errors() as exc:
        fail(str(exc))
    typer.echo(f"figures written to {out}")
