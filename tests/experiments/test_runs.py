"""Run directories: resume after a kill gives contiguous epochs, the same seed gives the same metrics,
bad input gets a clear message (DESIGN §6)."""

import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from hmp.experiments import RunDirError, load_profile, run_one
from hmp.experiments.rundir import truncate_metrics

HMP = [sys.executable, "-m", "hmp.cli"]  # the installed `hmp` script runs the same app


@pytest.fixture(scope="module")
def tiny():
    return load_profile("tiny")


@pytest.mark.long
@pytest.mark.parametrize("method", ["ddpg", "qlearning", "td3"])
def test_killed_mid_stage_and_resumed_matches_an_uninterrupted_run(tmp_path, tiny, method):
    whole = run_one(method, 3, tiny, tmp_path / "whole")
    part = tmp_path / "part"
    run_one(method, 3, tiny, part, stop_after=5)  # epoch 5 is mid-stage; the last checkpoint is at epoch 3
    assert len(pd.read_csv(part / "metrics.csv")) == 5 and not (part / "DONE").exists()
    run_one(method, 3, tiny, part, resume=True)
    a, b = pd.read_csv(whole / "metrics.csv"), pd.read_csv(part / "metrics.csv")
    assert list(b["epoch"]) == list(range(tiny.total_epochs))  # contiguous, no duplicates
    pd.testing.assert_frame_equal(a, b)  # and the same numbers as a run never interrupted
    assert (part / "DONE").exists()
    if importlib.util.find_spec("tensorboard") is not None:  # the [tensorboard] extra
        from test_tensorboard import read_events, scalars

        # two event files, and TensorBoard drops the epochs 3-4 the killed process had logged after the checkpoint
        assert len(list(part.glob("events.out.tfevents.*"))) == 2
        assert scalars(read_events(part), "epoch/return") == scalars(read_events(whole), "epoch/return")


@pytest.mark.long
def test_sigkill_then_resume_gives_contiguous_epochs(tmp_path):
    run = tmp_path / "run"
    proc = subprocess.Popen([*HMP, "train", "--method", "ddpg", "--profile", "tiny", "--out", str(run)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    metrics = run / "metrics.csv"
    deadline = time.time() + 120
    while time.time() < deadline:
        if metrics.exists() and metrics.read_text().count("\n") >= 3:  # header + >= 2 epochs
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    subprocess.run([*HMP, "train", "--method", "ddpg", "--profile", "tiny", "--out", str(run), "--resume"],
                   check=True, capture_output=True)
    df = pd.read_csv(metrics)
    assert list(df["epoch"]) == list(range(load_profile("tiny").stage_start("test")))


def test_same_seed_twice_gives_identical_metrics_file(tmp_path, tiny):
    """Through the learning stages (DDPG's updates start at its 1000th step, in them; the whole run's
    determinism, test and eval stages included, is the killed-and-resumed test's: the same seed twice)."""
    until = tiny.stage_start("test")
    a = run_one("ddpg", 11, tiny, tmp_path / "a", until_epoch=until)
    b = run_one("ddpg", 11, tiny, tmp_path / "b", until_epoch=until)
    assert (a / "metrics.csv").read_bytes() == (b / "metrics.csv").read_bytes()
    assert pd.read_csv(a / "metrics.csv")["steps"].sum() > 1000  # past learning_starts: updates are compared too
    c = run_one("ddpg", 12, tiny, tmp_path / "c", until_epoch=until)
    assert (a / "metrics.csv").read_bytes() != (c / "metrics.csv").read_bytes()


def test_run_directory_contents(tmp_path, tiny):
    run = run_one("qlearning", 0, tiny, tmp_path / "r")
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["method"] == "qlearning" and cfg["profile"]["name"] == "tiny" and cfg["code_version"]
    df = pd.read_csv(run / "metrics.csv")
    for col in ["epoch", "stage", "return", "steps", "collision", "goal", "timeout", "mean_speed_mps",
                "lane_change_present", "left_turn_moved", "u_turn_passed", "n_mps", "mps_used"]:
        assert col in df.columns
    assert (run / "checkpoints" / "LATEST").read_text().startswith("ckpt-")
    assert list(df["stage"].unique()) == [s.name for s in tiny.stages]
    assert cfg["agent_factory"] is False and cfg["agent_config"]["cell_m"] == 5.0


def test_agent_factory_replaces_the_default_agent_and_is_recorded(tmp_path, tiny):
    import dataclasses

    from hmp.hrl import HierarchicalAgent, HierarchicalConfig

    from hmp.rl import LearnSchedule

    cfg = dataclasses.replace(HierarchicalConfig(), mp_schedule=LearnSchedule(train_every_steps=6))
    made = []

    def factory(env, seed):
        made.append(HierarchicalAgent.from_env(env, cfg, seed))
        return made[-1]

    run = run_one("mps", 0, tiny, tmp_path / "r", stop_after=2, agent_factory=factory)
    assert len(made) == 1 and made[0].step > 0
    recorded = json.loads((run / "config.json").read_text())
    assert recorded["agent_factory"] is True and recorded["agent_config"]["mp_schedule"]["train_every_steps"] == 6


def test_partial_last_row_is_dropped(tmp_path):
    f = tmp_path / "metrics.csv"
    f.write_text("epoch,x\n0,1\n1,2\n2,3\n3,")
    truncate_metrics(f, 10)
    assert f.read_text() == "epoch,x\n0,1\n1,2\n2,3\n"
    truncate_metrics(f, 2)
    assert f.read_text() == "epoch,x\n0,1\n1,2\n"


def test_truncation_keeps_the_csv_writers_line_endings(tmp_path):
    """MetricsWriter writes csv's "\r\n"; a resumed file keeps it, so it equals an uninterrupted run's bytes."""
    from hmp.experiments.rundir import MetricsWriter

    f = tmp_path / "metrics.csv"
    w = MetricsWriter(f, ["epoch", "x"])
    for e in range(4):
        w.append({"epoch": e, "x": e * e})
    w.close()
    truncate_metrics(f, 2)
    assert f.read_bytes() == b"epoch,x\r\n0,0\r\n1,1\r\n"


def test_non_empty_directory_is_not_overwritten_without_force(tmp_path, tiny):
    run = tmp_path / "r"
    run.mkdir()
    (run / "precious.txt").write_text("keep me")
    with pytest.raises(RunDirError, match="not empty.*--resume.*--force"):
        run_one("qlearning", 0, tiny, run)
    assert (run / "precious.txt").read_text() == "keep me"
    with pytest.raises(RunDirError, match="no run to resume"):
        run_one("qlearning", 0, tiny, tmp_path / "absent", resume=True)


def _cli(*args):
    """``hmp *args`` in this process (a subprocess costs seconds of imports): exit code, stdout, stderr."""
    from typer.testing import CliRunner

    from hmp.cli import app

    r = CliRunner().invoke(app, [str(a) for a in args])
    return subprocess.CompletedProcess(args, r.exit_code, r.stdout, r.stderr)


def test_mps_list_and_show_read_a_saved_library(tmp_path):
    from hmp.hrl import HierarchicalAgent
    from hmp.options.toy import PointMassRoadEnv

    env = PointMassRoadEnv()
    agent = HierarchicalAgent.from_env(env, seed=0)
    agent.save(tmp_path / "agent")
    r = _cli("mps", "list", str(tmp_path / "agent"))
    assert r.returncode == 0 and "0 MP(s)" in r.stdout
    r = _cli("mps", "show", str(tmp_path / "agent"), "3")
    assert r.returncode == 2 and "no MP with id 3" in r.stderr
    (tmp_path / "empty").mkdir()
    r = _cli("mps", "list", str(tmp_path / "empty"))
    assert r.returncode == 2 and "no MP library here" in r.stderr


def test_a_finished_mp_run_keeps_its_library_description_and_mps_list_reads_it(tmp_path, tiny):
    """A finished tiny MP run writes ``mp_library.json`` (it builds no MP in its few epochs), and ``mps list``
    reads a run from it alone; ``mps list`` and ``mps show`` read a committed run's description of 20 MPs
    the same way, each MP's own record."""
    import shutil

    run = run_one("mps", 0, tiny, tmp_path / "r")
    desc = json.loads((run / "mp_library.json").read_text())
    assert desc["format"] == "hmp.mplibrary-description/1" and desc["n_mps"] == len(desc["mps"])
    assert desc["n_mps"] == pd.read_csv(run / "metrics.csv")["n_mps"].iloc[-1]  # the library it ended with
    shutil.rmtree(run / "checkpoints")  # as committed, and without its policy: the description alone
    shutil.rmtree(run / "policy")
    r = _cli("mps", "list", str(run))
    assert r.returncode == 0 and f"{desc['n_mps']} MP(s)" in r.stdout and "mp_library.json" in r.stdout
    committed = Path(__file__).resolve().parents[2] / "experiments" / "results" / "runs" / "mps" / "seed0"
    described = tmp_path / "described"  # the committed run's config and description, without its policy
    described.mkdir()
    for f in ("config.json", "mp_library.json"):
        shutil.copy(committed / f, described / f)
    mps = json.loads((described / "mp_library.json").read_text())["mps"]
    assert len(mps) >= 2
    r = _cli("mps", "list", str(described))
    assert r.returncode == 0 and f"{len(mps)} MP(s)" in r.stdout and "mp_library.json" in r.stdout
    last = mps[-1]  # not the first: `show` finds the MP by its id
    r = _cli("mps", "show", str(described), str(last["id"]))
    assert r.returncode == 0, r.stderr
    shown = dict(line.strip().split(": ", 1) for line in r.stdout.splitlines() if ": " in line)
    assert shown["id"] == str(last["id"]) and shown["name"] == str(last["name"])
    assert shown["termination"] == str(last["termination"]) and shown["created_epoch"] == str(last["created_epoch"])
