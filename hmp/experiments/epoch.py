"""One epoch (one episode) of the protocol, DESIGN §6: :func:`run_epoch` drives an agent through an env
episode from a given seed, feeding every transition to ``agent.observe`` when the stage learns, and returns
the epoch's metrics row (:func:`metric_columns`). The runner calls it for every epoch; the probes, the
greedy evaluations, the robustness evaluation, the conflict-entry replays and the pilots call it for their
own episodes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hmp.replay.recorder import EpisodeRecorder

from .profile import Profile
from .tensorboard_log import RunLog

__all__ = ["SUBTASKS", "metric_columns", "epoch_seed", "new_recorder", "run_epoch"]

SUBTASKS = ("lane_change", "left_turn", "u_turn")


def metric_columns(subtasks=SUBTASKS) -> list[str]:
    """The columns of ``metrics.csv``: one row per epoch."""
    cols = ["epoch", "stage", "stage_epoch", "return", "steps", "collision", "collision_kind", "goal", "timeout",
            "mean_speed_mps"]
    for n in subtasks:
        cols += [f"{n}_present", f"{n}_moved", f"{n}_passed"]
    return cols + ["n_mps", "mps_used"]


def epoch_seed(run_seed: int, epoch: int) -> int:
    """The env seed of epoch ``epoch`` of run seed ``run_seed``: the same wherever a run was resumed."""
    return int(np.random.SeedSequence([run_seed, epoch]).generate_state(1)[0])


def new_recorder() -> EpisodeRecorder:
    """A recorder for one saved episode (``hmp replay`` plays it back)."""
    return EpisodeRecorder()


def run_epoch(env, agent, env_seed: int, learn: bool, recorder, method: str, record_path: Path,
              log: RunLog | None = None, last_info: dict | None = None) -> dict:
    """One episode from ``env.reset(seed=env_seed)``: the agent explores and learns where ``learn`` is set,
    acts greedily otherwise. ``recorder`` (or None) saves the episode at ``record_path``; ``log`` (or None)
    gets the steps for TensorBoard; ``last_info`` (a dict, or None) receives the last step's info. Returns
    the row of :func:`metric_columns` without its first three columns (the caller knows the epoch)."""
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
           "mean_speed_mps": round(speed_sum / steps, 6), "n_mps": int(ep.get("n_mps", 0)),
           "mps_used": " ".join(str(m) for m in ep.get("mps_used", []))}
    for n in env.unwrapped.subtask_names:
        row[f"{n}_present"] = int(info[f"subtask_{n}_present"])
        row[f"{n}_moved"] = int(info[f"subtask_{n}_moved"])
        row[f"{n}_passed"] = int(info[f"subtask_{n}_passed"])
    return row


def evaluation_epochs(env, policy, run_config: dict, episodes: int | None = None, recording=None):
    """A finished run's evaluation epochs again, driven by ``policy`` greedily and without learning: the
    same epoch seeds, stage and episode loop as the run's own evaluation (``run_config``: its config.json),
    so that on the same machine and env they reproduce its rows of ``metrics.csv``. The first ``episodes``
    of them (all where None). ``recording(k, epoch)`` gives the ``(recorder, path)`` episode ``k`` is saved
    with, or ``(None, path)``. Yields ``(k, epoch, row, last_info)``: the episode's index, its global epoch,
    :func:`run_epoch`'s row and the last step's info (``hmp robustness``, the conflict-entry speeds)."""
    prof = Profile.from_dict(run_config["profile"])
    stage = prof.stages[-1]
    method, seed = run_config["method"], int(run_config["seed"])
    start = prof.stage_start(stage.name)
    n = stage.epochs if episodes is None else min(int(episodes), stage.epochs)
    policy.set_stage(stage.name)
    for k in range(n):
        epoch = start + k
        recorder, path = recording(k, epoch) if recording is not None else (None, Path())
        last: dict = {}
        row = run_epoch(env, policy, epoch_seed(seed, epoch + prof.epoch_seed_offset), False, recorder, method, path,
                        last_info=last)
        yield k, epoch, row, last
