"""One run: one method, one seed, through every stage of a profile (DESIGN §6).

The loop is deliberately plain (CleanRL style): for each epoch, pick the stage, reset the env with the
epoch's seed, let the agent act (exploring while the stage learns, greedy in evaluation), feed every
transition to ``agent.observe`` when the stage learns (:func:`hmp.experiments.epoch.run_epoch`), append the
epoch's metrics row, then call the run's callbacks (:mod:`hmp.experiments.callbacks`: greedy evaluations,
probes, checkpoints, progress). Epoch ``e`` of run seed ``s`` always resets the env with the same seed, so
results do not depend on where a run was interrupted and resumed.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import time
import warnings
from pathlib import Path
from typing import Callable, Sequence

from hmp.config import config_to_dict, json_default
from hmp.paths import repo_relative
from hmp.replay.run_episodes import eval_episode_path

from .callbacks import (CheckpointCallback, EpochEnd, GreedyEvalCallback, ProbeCallback, Progress, ProgressCallback,
                        RunCallback, RunContext)
from .epoch import SUBTASKS, epoch_seed, metric_columns, new_recorder, run_epoch
from .methods import make_agent, make_agent_class
from .numerics import differences, numeric_environment
from .policy_artefact import POLICY_DIR, run_source, save_policy
from .profile import Profile
from .rundir import (Checkpoints, MetricsWriter, RunDirError, atomic_write_text, checkpoint_next_epoch, code_version,
                     load_checkpoint, truncate_metrics)
from .tensorboard_log import RunLog

# what other modules and scripts import from here (the epoch's pieces live in hmp.experiments.epoch)
__all__ = ["run_one", "check_resume", "resumable_epoch", "prepare_run_dir", "Progress", "SUBTASKS", "epoch_seed",
           "metric_columns", "run_epoch"]


def prepare_run_dir(run_dir: Path, resume: bool, force: bool) -> None:
    if run_dir.exists() and any(run_dir.iterdir()):
        if resume:
            if not (run_dir / "config.json").is_file():
                raise RunDirError(f"{run_dir}: not a run directory (no config.json); nothing to resume")
            return
        if not force:
            raise RunDirError(f"{run_dir}: directory is not empty; use --resume to continue it or --force to "
                              "overwrite it")
        shutil.rmtree(run_dir)
    elif resume:
        raise RunDirError(f"{run_dir}: no run to resume here")
    run_dir.mkdir(parents=True, exist_ok=True)


# profile keys that do not change what one run does (how many seeds a sweep has, which methods it runs, the
# --set items that made it: their values are compared instead)
_RUN_INDEPENDENT = ("seeds", "methods", "overrides", "name")


def check_resume(run_dir: Path, method: str, seed: int, profile: Profile, scenario_file: str | None) -> None:
    """Refuse to continue ``run_dir`` as another run than the one its ``config.json`` records: a
    :class:`RunDirError` that says what differs (method, seed, profile, scenario) and what to give instead.
    It never suggests --force: the run in the directory is intact, the command is what is wrong."""
    cfg = json.loads((run_dir / "config.json").read_text())
    diffs = []
    if cfg.get("method") != method:
        diffs.append(f"method {cfg.get('method')} (not {method}: --method {cfg.get('method')})")
    if cfg.get("seed") != seed:
        diffs.append(f"seed {cfg.get('seed')} (not {seed}: --seed {cfg.get('seed')})")
    stored = Profile.from_dict(cfg["profile"])
    a, b = stored.to_dict(), profile.to_dict()
    keys = sorted(k for k in set(a) | set(b) if k not in _RUN_INDEPENDENT and a.get(k) != b.get(k)
                  and not (k == "agents" and _same_settings(stored, profile)))
    if keys:
        diffs.append(f"profile {stored.name} with other {', '.join(keys)} than {profile.name}'s "
                     f"(--profile {stored.name}{''.join(f' --set {o}' for o in stored.overrides)})")
    if scenario_file is not None and cfg.get("scenario") != scenario_file:
        diffs.append(f"scenario {cfg.get('scenario')} (not {scenario_file}: --scenario {cfg.get('scenario')})")
    if diffs:
        raise RunDirError(f"{run_dir}: this run was started with " + "; ".join(diffs) + "; resume it with those "
                          "options (or leave them out), or start a new run in another --out")


def _same_settings(a: Profile, b: Profile) -> bool:
    """Whether two profiles give every method they name the same settings, whatever the spelling of their
    ``agents`` (a run started before a setting moved records the old one, translated when it loads)."""
    return all(a.agent_config(m) == b.agent_config(m) for m in set(a.agents) | set(b.agents))


def resumable_epoch(run_dir: Path, profile: Profile) -> int:
    """How many epochs of ``run_dir`` are done and kept: the next epoch of its latest checkpoint (0 if none);
    a finished run without its checkpoints (a clone of a committed one) counts as all of them."""
    latest = Checkpoints(run_dir).latest()
    if latest is not None:
        return checkpoint_next_epoch(latest)
    return profile.total_epochs if (run_dir / "DONE").is_file() else 0


def run_one(method: str, seed: int, profile: Profile, run_dir: str | Path, *, resume: bool = False,
            force: bool = False, scenario: str | None = None, stop_after: int | None = None,
            until_epoch: int | None = None, on_epoch: Callable[[Progress], None] | None = None,
            agent_factory: Callable | None = None, on_start: Callable[[], None] | None = None,
            callbacks: Sequence[RunCallback] = ()) -> Path:
    """Run (or resume) one method/seed; returns the run directory.

    ``until_epoch`` stops before that global epoch (``hmp train`` stops at the test stage, ``hmp test``
    at the evaluation); ``stop_after`` ends the call after that many epochs (tests use it to simulate a
    kill). ``agent_factory(env, seed)`` replaces the method's default agent (experiments with other
    settings, e.g. ``experiments/pilots/``); a resumed run reloads the agent from its checkpoint.
    ``on_start()`` is called once the env, the run directory and the agent are ready, before the first epoch
    (``hmp train`` prints what it will run there, after every check that can refuse). ``callbacks``
    (:class:`~hmp.experiments.callbacks.RunCallback`) run after the run's own after every epoch, and are
    closed when the call ends.

    A reference driver (``hmp.reference``: it never learns) runs the evaluation stage only, with the
    same epochs and seeds as the learners' evaluation; resuming it needs no checkpoint.

    The env is the profile's (``profile.env``, a Gymnasium id) unless ``scenario`` names a file."""
    import torch  # torch and libsumo when a run starts: this module is on `hmp`'s start-up path

    torch.set_num_threads(1)  # DESIGN §8: small networks are many times slower on two threads
    from hmp.env import EnvConfig, IntersectionEnv, scenario_of

    run_dir = Path(run_dir)
    # the env first: a bad scenario or network fails here, before --force clears the run directory
    env = IntersectionEnv(scenario=scenario or scenario_of(profile.env), presence=0.0,
                          config=EnvConfig(max_steps=profile.max_steps))
    log, files, extras = None, [], []
    try:
        prepare_run_dir(run_dir, resume, force)
        ckpts = Checkpoints(run_dir)
        agent, start, reference = _start(method, seed, profile, run_dir, env, resume, ckpts, agent_factory)
        (run_dir / "episodes").mkdir(exist_ok=True)
        fit = getattr(agent, "fit", None)  # the imitation bound: DAgger before the evaluation epochs (resumable)
        if callable(fit) and reference:
            fit(env, run_dir, profile.stages[-1].presence)
        run = RunContext(env, agent, method, seed, profile, run_dir)
        writer = MetricsWriter(run_dir / "metrics.csv", metric_columns(env.subtask_names))
        truncate_metrics(run_dir / "timing.csv", start)
        timing = MetricsWriter(run_dir / "timing.csv", ["epoch", "wall_s"])  # kept apart: metrics stay deterministic
        files = [writer, timing]
        extras = [*_callbacks(run, ckpts, reference, start if resume else None, on_epoch), *callbacks]
        if on_start is not None:
            on_start()
        log = RunLog.open(run_dir, agent, resume)  # TensorBoard event files beside metrics.csv (or None)
        end = profile.total_epochs if until_epoch is None else min(until_epoch, profile.total_epochs)
        if not _run_epochs(run, range(start, end), files, extras, log, stop_after):
            return run_dir  # stopped after stop_after epochs
        if end == profile.total_epochs:
            _finish(agent, method, run_dir, ckpts)
        return run_dir
    finally:
        for closing in [*files, *extras]:
            closing.close()
        if log is not None:
            log.close()
        env.close()


def _run_epochs(run: RunContext, epochs: range, files: list[MetricsWriter], callbacks: list[RunCallback],
                log: RunLog | None, stop_after: int | None) -> bool:
    """The protocol's epochs: each in its stage (exploring and learning, or greedy), its row to
    ``metrics.csv`` and its wall time to ``timing.csv`` (``files``), then the callbacks. False where it
    stopped after ``stop_after`` epochs."""
    env, agent, profile, seed = run.env, run.agent, run.profile, run.seed
    writer, timing = files
    eval_start = profile.stage_start(profile.stages[-1].name)
    current_stage = None
    for ran, epoch in enumerate(epochs, start=1):
        stage, stage_epoch = profile.stage_at(epoch)
        if stage is not current_stage:
            env.unwrapped.set_stage(stage.presence)
            agent.set_stage(stage.name)
            if stage.learn:
                _prepare_stage(run, stage)
            current_stage = stage
        recording = not stage.learn and epoch - eval_start < profile.record_eval_episodes
        t_epoch = time.perf_counter()
        row = run_epoch(env, agent, epoch_seed(seed, epoch + profile.epoch_seed_offset), stage.learn,
                        new_recorder() if recording else None, run.method,
                        eval_episode_path(run.run_dir, run.method, seed, epoch), log=log)
        row.update(epoch=epoch, stage=stage.name, stage_epoch=stage_epoch)
        writer.append(row)
        if log is not None:
            log.epoch(row, stage.name, stage_epoch, stage.epochs, stage.learn)
        timing.append({"epoch": epoch, "wall_s": round(time.perf_counter() - t_epoch, 4)})
        for callback in callbacks:
            callback.on_epoch_end(run, EpochEnd(epoch, stage, stage_epoch, row))
        if stop_after is not None and ran >= stop_after:
            return False
    return True


def _prepare_stage(run: RunContext, stage) -> None:
    """The agent's :meth:`~hmp.agent_interface.Agent.prepare_stage` (demonstrations, where it learns from
    them); what it did is kept in ``RUN/prepare_stage.json`` by stage name."""
    summary = run.agent.prepare_stage(run.env, run.profile.stages.index(stage))
    if summary is None:
        return
    path = run.run_dir / "prepare_stage.json"
    done = json.loads(path.read_text()) if path.is_file() else {}
    done[stage.name] = summary
    atomic_write_text(path, json.dumps(done, indent=1))


def _start(method: str, seed: int, profile: Profile, run_dir: Path, env, resume: bool, ckpts: Checkpoints,
           agent_factory: Callable | None):
    """``(agent, first epoch, reference)``: a new run's fresh agent (its config.json written), or a resumed
    run's agent from its latest checkpoint, built once, and the kept rows of its files truncated to it.
    A reference driver (it never learns) starts at the evaluation stage and acts the same fresh."""
    if agent_factory is not None:  # an experiment's own settings: its class is known once it is built
        agent = agent_factory(env, seed)
        cls = type(agent)
    else:
        agent, cls = None, make_agent_class(method)
    reference = bool(getattr(cls, "stateless", False))
    start = profile.stage_start(profile.stages[-1].name) if reference else 0
    if not resume:
        if agent is None:
            agent = make_agent(method, env, seed, profile.agent_config(method))
        config = {"method": method, "seed": seed, "profile": profile.to_dict(), "env": profile.env,
                  "overrides": list(profile.overrides),  # the command line's --set items (also in profile)
                  "scenario": repo_relative(env.scenario.file),
                  "code_version": code_version(), "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
                  "agent_config": _agent_config(agent), "agent_factory": agent_factory is not None,
                  "numerics": numeric_environment()}
        atomic_write_text(run_dir / "config.json", json.dumps(config, indent=2))
        return agent, start, reference
    check_resume(run_dir, method, seed, profile, repo_relative(env.scenario.file))
    latest = ckpts.latest()
    if latest is None and (run_dir / "DONE").is_file() and not reference:
        # a finished run without its checkpoints (a clone: they are not committed); resuming from
        # epoch 0 would drop every row of its metrics
        raise RunDirError(f"{run_dir}: finished, and its checkpoints are not here, so it cannot continue; "
                          "`hmp eval --run RUN` evaluates its policy instead")
    if latest is not None and not reference:  # a fixed rule acts the same fresh (the privileged one needs its env)
        agent, start = load_checkpoint(cls, latest)
    elif latest is not None:
        start = checkpoint_next_epoch(latest)
    if agent is None:
        agent = make_agent(method, env, seed, profile.agent_config(method))
    for f in ("metrics.csv", "probes.csv", "probe_timing.csv", "greedy_evals.csv", "greedy_eval_timing.csv"):
        truncate_metrics(run_dir / f, start)
    _warn_if_numerics_changed(run_dir)
    return agent, start, reference


def _callbacks(run: RunContext, ckpts: Checkpoints, reference: bool, resumed_at: int | None,
               on_epoch: Callable[[Progress], None] | None) -> list[RunCallback]:
    """The run's callbacks in the order they run after an epoch: greedy evaluations, probes, checkpoint,
    progress (a reference driver has neither evaluations nor probes: it is the evaluation)."""
    out: list[RunCallback] = []
    n_greedy = 0 if reference else run.profile.greedy_episodes_for(run.method)
    if n_greedy:
        out.append(GreedyEvalCallback(run, n_greedy))
    n_probe = run.profile.probes_for(run.method)
    if n_probe > 0 and not reference:
        out.append(ProbeCallback(run, n_probe))
    out.append(CheckpointCallback(ckpts))
    if on_epoch is not None:
        metrics = run.run_dir / "metrics.csv" if resumed_at is not None else None
        out.append(ProgressCallback(on_epoch, metrics, resumed_at or 0))
    return out


def _finish(agent, method: str, run_dir: Path, ckpts: Checkpoints) -> None:
    """A finished run's files: the MP library without weights (readable from a fresh clone), the final
    policy and DONE."""
    describe = getattr(agent, "describe_library", None)
    if callable(describe):
        atomic_write_text(run_dir / "mp_library.json", json.dumps(describe(), indent=1, default=json_default))
    _write_final_policy(agent, method, run_dir, ckpts)
    atomic_write_text(run_dir / "DONE", time.strftime("%Y-%m-%dT%H:%M:%S"))


def _write_final_policy(agent, method: str, run_dir: Path, ckpts: Checkpoints) -> None:
    """``<run>/policy/`` (hmp.experiments.policy_artefact): the finished run's agent, acting only."""
    latest = ckpts.latest()
    next_epoch = None if latest is None else int(json.loads((latest / "runner.json").read_text())["next_epoch"])
    save_policy(agent, method, run_dir / POLICY_DIR, run_source(run_dir, latest, next_epoch, True))


def _warn_if_numerics_changed(run_dir: Path) -> None:
    """A resumed run continues bit-for-bit only where its float kernels are the same (hmp.experiments.numerics)."""
    recorded = json.loads((run_dir / "config.json").read_text()).get("numerics")
    changed = differences(recorded)
    if changed:
        warnings.warn(f"{run_dir}: resumed on another machine or library set than it started on ({'; '.join(changed)}); "
                      "from here on its numbers can differ from an uninterrupted run's", stacklevel=2)


def _agent_config(agent) -> dict | None:
    """The agent's settings as plain data (every hmp agent keeps a frozen dataclass in ``config``)."""
    cfg = getattr(agent, "config", None)
    return config_to_dict(cfg) if dataclasses.is_dataclass(cfg) else None
