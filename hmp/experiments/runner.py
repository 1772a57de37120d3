"""One run: one method, one seed, through every stage of a profile (DESIGN §6).

The loop is deliberately plain (CleanRL style): for each epoch, pick the stage, reset the env with the
epoch's seed, let the agent act (exploring while the stage learns, greedy in evaluation), feed every
transition to ``agent.observe`` when the stage learns, append the epoch's metrics row, checkpoint.
Epoch ``e`` of run seed ``s`` always resets the env with the same seed, so results do not depend on
where a run was interrupted and resumed.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import shutil
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from hmp.config import config_to_dict, json_default
from hmp.paths import repo_relative
from hmp.replay.recorder import EpisodeRecorder
from hmp.replay.run_episodes import eval_episode_path

from .greedy_evals import GREEDY_TIMING_COLUMNS, greedy_eval_columns, greedy_eval_due, run_greedy_evals
from .methods import make_agent
from .numerics import differences, numeric_environment
from .policy_artefact import POLICY_DIR, run_source, save_policy
from .probes import probe_columns, run_probes
from .profile import Profile
from .rundir import (Checkpoints, MetricsWriter, RunDirError, atomic_write_text, checkpoint_next_epoch, code_version,
                     load_checkpoint, truncate_metrics)
from .tensorboard_log import RunLog

SUBTASKS = ("lane_change", "left_turn", "u_turn")


def metric_columns(subtasks=SUBTASKS) -> list[str]:
    cols = ["epoch", "stage", "stage_epoch", "return", "steps", "collision", "collision_kind", "goal", "timeout",
            "mean_speed_mps"]
    for n in subtasks:
        cols += [f"{n}_present", f"{n}_moved", f"{n}_passed"]
    return cols + ["n_mps", "mps_used"]


def epoch_seed(run_seed: int, epoch: int) -> int:
    return int(np.random.SeedSequence([run_seed, epoch]).generate_state(1)[0])


@dataclass
class Progress:
    """What a progress display gets after every epoch."""

    method: str
    seed: int
    stage: str
    epoch: int
    total: int
    return_ema: float
    success_so_far: float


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


def _running_figures(metrics_file: Path, next_epoch: int) -> tuple[float | None, int, int]:
    """The progress line's EMA of the return, goals and epochs from the kept rows of metrics.csv, so that a
    resumed run's figures continue instead of restarting from nothing."""
    ema, goals, n = None, 0, 0
    if not metrics_file.is_file():
        return ema, goals, n
    with open(metrics_file, newline="") as f:
        for row in csv.DictReader(f):
            if int(row["epoch"]) >= next_epoch:
                break
            r = float(row["return"])
            ema = r if ema is None else 0.95 * ema + 0.05 * r
            goals += int(row["goal"])
            n += 1
    return ema, goals, n


def run_one(method: str, seed: int, profile: Profile, run_dir: str | Path, *, resume: bool = False,
            force: bool = False, scenario: str | None = None, stop_after: int | None = None,
            until_epoch: int | None = None, on_epoch: Callable[[Progress], None] | None = None,
            agent_factory: Callable | None = None, on_start: Callable[[], None] | None = None) -> Path:
    """Run (or resume) one method/seed; returns the run directory.

    ``until_epoch`` stops before that global epoch (``hmp train`` stops at the test stage, ``hmp test``
    at the evaluation); ``stop_after`` ends the call after that many epochs (tests use it to simulate a
    kill). ``agent_factory(env, seed)`` replaces the method's default agent (experiments with other
    settings, e.g. ``experiments/pilots/``); a resumed run reloads the agent from its checkpoint.
    ``on_start()`` is called once the env, the run directory and the agent are ready, before the first epoch
    (``hmp train`` prints what it will run there, after every check that can refuse).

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
    log = None
    try:
        prepare_run_dir(run_dir, resume, force)
        agent = (make_agent(method, env, seed, profile.agent_config(method)) if agent_factory is None
                 else agent_factory(env, seed))
        ckpts = Checkpoints(run_dir)
        eval_start = profile.stage_start(profile.stages[-1].name)
        reference = getattr(agent, "stateless", False)  # a fixed rule: evaluation epochs only
        start = eval_start if reference else 0
        if resume:
            check_resume(run_dir, method, seed, profile, repo_relative(env.scenario.file))
            latest = ckpts.latest()
            if latest is None and (run_dir / "DONE").is_file() and not reference:
                # a finished run without its checkpoints (a clone: they are not committed); resuming from
                # epoch 0 would drop every row of its metrics
                raise RunDirError(f"{run_dir}: finished, and its checkpoints are not here, so it cannot continue; "
                                  "`hmp eval --run RUN` evaluates its policy instead")
            if latest is not None:
                loaded, start = load_checkpoint(type(agent), latest)
                if not reference:  # a fixed rule acts the same fresh (the privileged one needs its env)
                    agent = loaded
            for f in ("metrics.csv", "probes.csv", "probe_timing.csv", "greedy_evals.csv", "greedy_eval_timing.csv"):
                truncate_metrics(run_dir / f, start)
            _warn_if_numerics_changed(run_dir)
        else:
            config = {"method": method, "seed": seed, "profile": profile.to_dict(), "env": profile.env,
                      "overrides": list(profile.overrides),  # the command line's --set items (also in profile)
                      "scenario": repo_relative(env.scenario.file),
                      "code_version": code_version(), "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
                      "agent_config": _agent_config(agent), "agent_factory": agent_factory is not None,
                      "numerics": numeric_environment()}
            atomic_write_text(run_dir / "config.json", json.dumps(config, indent=2))
        (run_dir / "episodes").mkdir(exist_ok=True)
        fit = getattr(agent, "fit", None)  # the imitation bound: DAgger before the evaluation epochs (resumable)
        if callable(fit) and reference:
            fit(env, run_dir, profile.stages[-1].presence)
        writer = MetricsWriter(run_dir / "metrics.csv", metric_columns(env.subtask_names))
        truncate_metrics(run_dir / "timing.csv", start)
        timing = MetricsWriter(run_dir / "timing.csv", ["epoch", "wall_s"])  # kept apart: metrics stay deterministic
        n_probe = profile.probes_for(method)
        probing = n_probe > 0 and not reference
        if probing:
            probes = MetricsWriter(run_dir / "probes.csv", probe_columns(env.subtask_names))
            probe_timing = MetricsWriter(run_dir / "probe_timing.csv", ["after_epoch", "after_stage", "episodes", "wall_s"])
            recorded_stages = {s.name for s in [s for s in profile.stages if s.learn][-2:]}
        greedy = profile.greedy_evals
        n_greedy = 0 if reference else profile.greedy_episodes_for(method)
        if n_greedy:
            greedy_rows = MetricsWriter(run_dir / "greedy_evals.csv", greedy_eval_columns(env.subtask_names))
            greedy_timing = MetricsWriter(run_dir / "greedy_eval_timing.csv", GREEDY_TIMING_COLUMNS)
        if on_start is not None:
            on_start()
        log = RunLog.open(run_dir, agent, resume)  # TensorBoard event files beside metrics.csv (or None)
        ema, goals, done_epochs = _running_figures(run_dir / "metrics.csv", start) if resume else (None, 0, 0)
        ran = 0  # epochs this call ran (done_epochs also counts the kept ones of a resumed run)
        current_stage = None
        end = profile.total_epochs if until_epoch is None else min(until_epoch, profile.total_epochs)
        for epoch in range(start, end):
            stage, stage_epoch = profile.stage_at(epoch)
            if stage is not current_stage:
                env.unwrapped.set_stage(stage.presence)
                agent.set_stage(stage.name)
                current_stage = stage
            recorder = None
            if not stage.learn and epoch - eval_start < profile.record_eval_episodes:
                recorder = _recorder()
            t_epoch = time.perf_counter()
            row = _run_epoch(env, agent, epoch_seed(seed, epoch + profile.epoch_seed_offset), stage.learn, recorder, method,
                             eval_episode_path(run_dir, method, seed, epoch), log=log)
            row.update(epoch=epoch, stage=stage.name, stage_epoch=stage_epoch)
            writer.append(row)
            if log is not None:
                log.epoch(row, stage.name, stage_epoch, stage.epochs, stage.learn)
            timing.append({"epoch": epoch, "wall_s": round(time.perf_counter() - t_epoch, 4)})
            ema = row["return"] if ema is None else 0.95 * ema + 0.05 * row["return"]
            goals += int(row["goal"])
            done_epochs += 1
            ran += 1
            last_of_stage = stage_epoch == stage.epochs - 1
            test_done = greedy_eval_due(stage.name, stage_epoch, greedy.every_test_epochs) if n_greedy else None
            if test_done is not None:
                t_greedy = time.perf_counter()
                rows = run_greedy_evals(env, agent, _run_epoch, n_greedy, profile.stages[-1].presence, epoch,
                                        test_done, method)
                for r in rows:
                    greedy_rows.append(r)
                greedy_timing.append({"after_epoch": epoch, "test_epochs_done": test_done, "episodes": len(rows),
                                      "wall_s": round(time.perf_counter() - t_greedy, 4)})
            if probing and last_of_stage and stage.learn:
                t_probe = time.perf_counter()
                rows = run_probes(env, agent, _run_epoch, n_probe, stage.name, epoch,
                                  profile.record_probe_episodes if stage.name in recorded_stages else 0,
                                  run_dir / "episodes", _recorder, method)
                for r in rows:
                    probes.append(r)
                probe_timing.append({"after_epoch": epoch, "after_stage": stage.name, "episodes": len(rows),
                                     "wall_s": round(time.perf_counter() - t_probe, 4)})
            if last_of_stage or (epoch + 1) % profile.checkpoint_every == 0:
                ckpts.save(epoch + 1, agent.save_checkpoint, {"method": method, "seed": seed},
                           keep=last_of_stage and profile.keep_stage_checkpoints)
            if on_epoch:
                on_epoch(Progress(method, seed, stage.name, epoch + 1, profile.total_epochs, ema, goals / done_epochs))
            if stop_after is not None and ran >= stop_after:
                break
        writer.close()
        timing.close()
        if probing:
            probes.close()
            probe_timing.close()
        if n_greedy:
            greedy_rows.close()
            greedy_timing.close()
        if stop_after is not None and ran >= stop_after:
            return run_dir
        if end == profile.total_epochs:
            describe = getattr(agent, "describe_library", None)
            if callable(describe):  # the MP library without weights, readable from a fresh clone
                atomic_write_text(run_dir / "mp_library.json", json.dumps(describe(), indent=1, default=json_default))
            _write_final_policy(agent, method, run_dir, ckpts)
            atomic_write_text(run_dir / "DONE", time.strftime("%Y-%m-%dT%H:%M:%S"))
        return run_dir
    finally:
        if log is not None:
            log.close()
        env.close()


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


def _recorder():
    return EpisodeRecorder()


def _run_epoch(env, agent, env_seed: int, learn: bool, recorder, method: str, record_path: Path,
               log: RunLog | None = None, last_info: dict | None = None) -> dict:
    obs, info = env.reset(seed=env_seed)
    if recorder is not None:
        recorder.start(env, env_seed, method)
    ret, steps, speed_sum = 0.0, 0, 0.0
    while True:
        action = agent.act(obs, explore=learn)
        driver = log.driver(agent) if log is not None else None
        next_obs, reward, terminated, truncated, info = env.step(action)
        if learn:
            step_metrics = agent.observe(obs, action, reward, next_obs, terminated, truncated, info)
        if log is not None:
            log.step(step_metrics if learn else None, driver)
        if recorder is not None:
            recorder.record(env, action, reward, info, mp_id=int(agent.metrics().get("current_mp", -1)))
        ret += reward
        steps += 1
        speed_sum += info["speed_mps"]
        obs = next_obs
        if terminated or truncated:
            break
    ep = agent.end_episode()
    if last_info is not None:  # the caller reads more of the last step's info than the row holds
        last_info.update(info)
    if log is not None:
        log.episode_end(ep)
    if recorder is not None:
        recorder.finish().save(record_path)
    row = {"return": round(ret, 6), "steps": steps, "collision": int(info["collision"]),
           "collision_kind": info["collision_kind"], "goal": int(info["goal"]), "timeout": int(truncated),
           "mean_speed_mps": round(speed_sum / steps, 6), "n_mps": int(ep.get("n_mps", 0)), "mps_used": " ".join(str(m) for m in ep.get("mps_used", []))}
    for n in env.unwrapped.subtask_names:
        row[f"{n}_present"] = int(info[f"subtask_{n}_present"])
        row[f"{n}_moved"] = int(info[f"subtask_{n}_moved"])
        row[f"{n}_passed"] = int(info[f"subtask_{n}_passed"])
    return row
