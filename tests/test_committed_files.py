"""Committed artefacts work on a fresh clone anywhere: every episode file and run config names its
scenario and network relative to the repository (resolved here, no GUI), every committed policy loads and
replays its run's recorded evaluation episode action for action, every finished v1 run commits its policy,
and no committed file holds an absolute path of the machine that wrote it."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from hmp.paths import REPO_ROOT, repo_relative, resolve_stored


def _tracked(*patterns: str) -> list[Path] | None:
    """The tracked files matching ``patterns``; ``None`` outside a git checkout (or without git)."""
    try:
        out = subprocess.run(["git", "ls-files", "-z", *patterns], cwd=REPO_ROOT, capture_output=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return [REPO_ROOT / f for f in out.stdout.decode().split("\0") if f]


def _is_policy_file(p: Path) -> bool:
    return p.parent.name == "policy"  # hmp.experiments.policy_artefact: weights, Q-tables, classifiers, manifests


# Outside a git checkout (an unpacked archive) the tests of committed files are skipped, and the rest of the
# suite runs: a skip raised while this module is collected would stop the whole run.
IN_CHECKOUT = _tracked("pyproject.toml") is not None
needs_checkout = pytest.mark.skipif(not IN_CHECKOUT, reason="not a git checkout: no committed files to check")
EPISODES = [p for p in _tracked("*.npz") or [] if not _is_policy_file(p)]
CONFIGS = _tracked("*config.json") or []
POLICIES = _tracked("*/policy/policy.json") or []
V1_FINISHED = _tracked("experiments/results/runs/*/*/DONE") or []


def test_paths_are_stored_relative_to_the_repository_and_resolved_there(tmp_path):
    assert repo_relative(REPO_ROOT / "sumo_net" / "intersection.sumocfg") == "sumo_net/intersection.sumocfg"
    assert resolve_stored("sumo_net/intersection.sumocfg") == REPO_ROOT / "sumo_net" / "intersection.sumocfg"
    outside = tmp_path / "my.yaml"
    outside.write_text("")
    assert repo_relative(outside) == str(outside.resolve())  # a user's file outside the repo stays absolute
    assert resolve_stored(str(outside)) == outside
    (tmp_path / "beside.xml").write_text("")
    assert resolve_stored("beside.xml", tmp_path) == tmp_path / "beside.xml"


@needs_checkout
def test_there_are_committed_episodes_and_run_configs():
    assert len(EPISODES) >= 45 and len(CONFIGS) >= 15


@pytest.mark.parametrize("path", EPISODES, ids=lambda p: p.name)
def test_every_committed_episode_file_resolves_its_network(path):
    from hmp.replay import EpisodeRecord
    from hmp.replay.fcd import match_lanes

    rec = EpisodeRecord.load(path)
    for stored in (rec.scenario_file, rec.net_file, rec.sumocfg):
        assert not Path(stored).is_absolute(), stored
        assert rec.resolve(stored).is_file(), stored
    assert rec.check_network() is None  # found, and the network it was recorded on (sha256)
    lanes, _ = match_lanes(rec.resolve(rec.net_file), rec.front_xy("host")[:1])
    assert lanes[0] == "S2C_1"  # the host's first pose is on the route's start lane


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: str(p.parent.relative_to(REPO_ROOT)))
def test_every_committed_run_config_resolves_its_scenario(path):
    stored = json.loads(path.read_text())["scenario"]
    assert not Path(stored).is_absolute() and resolve_stored(stored).is_file(), stored


@pytest.mark.parametrize("done", V1_FINISHED, ids=lambda p: str(p.parent.relative_to(REPO_ROOT)))
def test_every_committed_finished_v1_run_commits_its_policy(done):
    assert done.parent / "policy" / "policy.json" in POLICIES, (
        f"{done.parent}: no committed policy; `hmp policy export {done.parent.relative_to(REPO_ROOT)}` makes it")


@pytest.mark.parametrize("path", POLICIES, ids=lambda p: str(p.parent.parent.relative_to(REPO_ROOT)))
def test_every_committed_policy_loads_and_replays_its_runs_evaluation(path, make_env):
    """The policy acts as recorded in the run's first recorded evaluation episode, at every step.

    The env is driven by the recorded actions, and the policy's action must match to 1e-3 (of the action
    range [-1, 1]): the runs were recorded on an Intel Xeon, and torch's float32 kernels on another CPU
    round differently (on an AMD EPYC, over the 10 learned policies' five recorded episodes each, by at
    most 5.2e-5, with every MP choice the same), a difference that would compound if the policy's own
    action drove the env. On the recording CPU the actions are equal."""
    from hmp.env import EnvConfig
    from hmp.experiments.policy_artefact import load_policy
    from hmp.experiments.profile import Profile
    from hmp.replay import EpisodeRecord
    from hmp.replay.run_episodes import eval_episode_files

    run = path.parent.parent
    cfg = json.loads((run / "config.json").read_text())
    prof = Profile.from_dict(cfg["profile"])
    env = make_env(scenario=resolve_stored(cfg["scenario"]), presence=prof.stages[-1].presence,
                   config=EnvConfig(max_steps=prof.max_steps))
    policy = load_policy(path.parent, env)
    episodes = eval_episode_files(run)
    rec = EpisodeRecord.load(episodes[0]) if episodes else None
    obs, _ = env.reset(seed=rec.seed if rec else 0)
    for k in range(rec.n_steps if rec else 50):
        a = policy.act(obs)
        assert a.shape == (1,) and -1.0 <= a[0] <= 1.0
        if rec is not None:
            assert np.abs(a.astype(np.float64) - rec.actions[k]).max() <= 1e-3, (episodes[0].name, k, a, rec.actions[k])
            a = rec.actions[k].astype(np.float32)
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            break


MACHINE_PATH = re.compile(r"(?<![\w.~/-])/(?:work|home|Users|root|mnt|scratch|data)/[\w.-]")


@needs_checkout
def test_no_committed_file_holds_an_absolute_path_of_a_machine():
    """Text files and the metadata of episode files: no path of a home or work folder, and not the
    root of this clone (a command that wrote its own location into a committed file)."""
    from hmp.replay import EpisodeRecord

    here = str(REPO_ROOT)
    found = []
    for f in _tracked():
        if _is_policy_file(f) and f.suffix != ".json":
            continue  # weights and arrays; the manifests are text and checked below
        if f.suffix == ".npz":
            rec = EpisodeRecord.load(f)
            text = json.dumps([rec.scenario_file, rec.net_file, rec.sumocfg, rec.extra])
        else:
            try:
                text = f.read_text()
            except UnicodeDecodeError:  # images
                continue
        found += [f"{f.relative_to(REPO_ROOT)}: {m}" for m in MACHINE_PATH.findall(text)]
        if here in text:
            found.append(f"{f.relative_to(REPO_ROOT)}: {here}")
    assert not found, found
