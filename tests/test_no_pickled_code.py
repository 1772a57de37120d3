"""A run directory never runs code (issue 27): a pickle payload planted in any file hmp reads from a run
(checkpoints of every method, policies, episode files, their JSON) gives one line of error naming the file,
and the payload's marker file never appears. The MP library's own files: tests/hrl/test_hrl_no_pickled_code.py."""

import shutil

import pytest
import yaml

from hmp.baselines import CheckpointError
from hmp.experiments import load_profile, run_one
from hmp.experiments.methods import make_agent_class
from hmp.experiments.policy_artefact import PolicyError, load_policy
from hmp.experiments.rundir import Checkpoints, load_checkpoint
from hmp.replay import EpisodeFileError, EpisodeRecord
from pickle_payload import PLANTABLE, plant, reseal_manifest

METHODS = ("mps", "ddpg", "qlearning", "blind", "privileged")
ALL = {"lane_change": 1.0, "left_turn": 1.0, "u_turn": 1.0}
PROFILE = {
    "extends": "full", "seeds": 1, "checkpoint_every": 1000, "record_eval_episodes": 1, "max_steps": 40,
    "probe_episodes": 0, "record_probe_episodes": 0,
    "stages": [{"name": "stage0_empty", "epochs": 2, "learn": True, "presence": {k: 0.0 for k in ALL}},
               {"name": "test", "epochs": 1, "learn": True, "presence": ALL},
               {"name": "eval", "epochs": 1, "learn": False, "presence": ALL}]}


# one worker under pytest-xdist (make test): the module-scoped fixture `runs` is built once, not on each
pytestmark = pytest.mark.xdist_group("test_no_pickled_code")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("payload_runs")
    (d / "profile.yaml").write_text(yaml.safe_dump(PROFILE))
    prof = load_profile(str(d / "profile.yaml"))
    return {m: run_one(m, 0, prof, d / "runs" / m / "seed0") for m in METHODS}


def _files(directory):
    return sorted(p.relative_to(directory) for p in directory.rglob("*") if p.is_file() and p.suffix in PLANTABLE)


def _one_line_naming(exc, path):
    msg = str(exc)
    assert "\n" not in msg and path.name in msg, msg
    return msg


@pytest.mark.parametrize("method", METHODS)
def test_a_payload_in_any_checkpoint_file_is_refused(runs, method, tmp_path):
    latest = Checkpoints(runs[method]).latest()
    files = _files(latest)
    assert files, latest
    kinds = set()
    for rel in files:
        ckpt = tmp_path / rel.as_posix().replace("/", "_") / latest.name
        shutil.copytree(latest, ckpt)
        marker = tmp_path / f"marker-{len(kinds)}-{rel.name}"
        plant(ckpt / rel, marker)
        with pytest.raises(CheckpointError) as e:
            load_checkpoint(make_agent_class(method), ckpt)
        msg = _one_line_naming(e.value, ckpt / rel)
        assert "corrupt" in msg or "refused" in msg, msg
        assert not marker.exists(), f"{rel}: the payload ran"
        kinds.add(rel.suffix)
    if method == "mps":  # the MP agent's checkpoint holds every kind but .npy only with MP-driven memory
        assert {".pt", ".npz", ".json"} <= kinds
    if method == "ddpg":
        assert {".pt", ".npz"} <= kinds  # flat_ddpg.pt and buffer.npz


@pytest.mark.parametrize("method", METHODS)
def test_a_payload_in_any_policy_file_is_refused_even_with_a_resealed_manifest(runs, method, tmp_path):
    src = runs[method] / "policy"
    for rel in _files(src):
        pol = tmp_path / rel.name / "policy"
        shutil.copytree(src, pol)
        marker = tmp_path / f"marker-{rel.name}"
        plant(pol / rel, marker)
        if rel.name != "policy.json":
            reseal_manifest(pol, rel.as_posix())
        with pytest.raises(PolicyError) as e:
            load_policy(pol)
        _one_line_naming(e.value, pol / rel)
        assert not marker.exists(), f"{rel}: the payload ran"


def test_a_payload_in_an_episode_file_or_a_run_json_is_refused(runs, tmp_path):
    run = runs["ddpg"]
    episode = sorted((run / "episodes").glob("*.npz"))[0]
    bad = tmp_path / episode.name
    shutil.copy(episode, bad)
    marker = tmp_path / "marker-episode"
    plant(bad, marker)
    with pytest.raises(EpisodeFileError) as e:
        EpisodeRecord.load(bad)
    _one_line_naming(e.value, bad)
    assert not marker.exists()
    ckpt = tmp_path / "ckpt"
    shutil.copytree(Checkpoints(run).latest(), ckpt)
    plant(ckpt / "runner.json", tmp_path / "marker-runner")
    with pytest.raises(CheckpointError, match="runner.json"):
        load_checkpoint(make_agent_class("ddpg"), ckpt)
    assert not (tmp_path / "marker-runner").exists()


def test_an_old_format_flat_ddpg_checkpoint_gets_one_line_naming_the_file(tmp_path):
    """Before 2026-12-18 flat_ddpg.pt pickled its NumPy arrays: refused (never unpickled) with what to do."""
    import numpy as np
    import torch

    from hmp.baselines import FlatDDPG

    agent = FlatDDPG(np.full(8, -1.0, np.float32), np.ones(8, np.float32))
    torch.save({"config": {}, "seed": 0, "obs_low": agent.obs_low, "obs_high": agent.obs_high,
                "ddpg": agent.ddpg.state_dict(), "buffer": agent.buffer.state_dict(), "steps": 0},
               tmp_path / "flat_ddpg.pt")
    with pytest.raises(CheckpointError) as e:
        FlatDDPG.load(tmp_path)
    msg = _one_line_naming(e.value, tmp_path / "flat_ddpg.pt")
    assert "old format" in msg and "--force" in msg
