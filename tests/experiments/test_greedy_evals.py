"""Greedy checkpoint evaluations in the test stage (hmp.experiments.greedy_evals) leave the run untouched:
a run with them equals the same run without them in every other file, bit for bit, for all three
learners; they survive a resume byte for byte; their seeds are apart from every epoch's and probe's; and
the profile entry is validated."""

import dataclasses
import json

import pandas as pd
import pytest
import torch
import yaml

from hmp.experiments import ProfileError, load_profile, run_one
from hmp.experiments.greedy_evals import greedy_eval_columns, greedy_seed
from hmp.experiments.probes import probe_seed, probe_tasks
from hmp.experiments.profile import GreedyEvals
from hmp.experiments.epoch import SUBTASKS, epoch_seed

from test_probes import _same

GREEDY_FILES = {"greedy_evals.csv", "greedy_eval_timing.csv"}
CLOCKS = {"timing.csv", "probe_timing.csv", "config.json", "DONE"}  # wall times, the start time, the profile


@pytest.fixture(scope="module")
def profiles():
    """tiny's test stage has 5 epochs: evaluations after test epochs 2 and 4 (global epochs 9 and 11)."""
    base = dataclasses.replace(load_profile("tiny"), probe_episodes=1)
    return base, dataclasses.replace(base, greedy_evals=GreedyEvals(every_test_epochs=2, episodes=2))


def _no_clock(d):
    """A json document less what names the moment or the directory it was written in."""
    if isinstance(d, dict):
        return {k: _no_clock(v) for k, v in d.items() if k not in ("wall_time", "exported", "run")}
    return [_no_clock(v) for v in d] if isinstance(d, list) else d


def _files(run):
    """Every file of a run but its TensorBoard event files (named and stamped with the wall clock)."""
    return {p.relative_to(run).as_posix(): p for p in sorted(run.rglob("*"))
            if p.is_file() and "events.out.tfevents" not in p.name}


@pytest.mark.long
@pytest.mark.xdist_group("probe_and_greedy_runs")  # their runs: tests/experiments/conftest.py
@pytest.mark.parametrize("method", ["mps", "ddpg", "qlearning"])
def test_a_run_with_greedy_evals_equals_the_run_without_them(probe_and_greedy_runs, method):
    """The run without them is test_probes.py's run with probes (conftest.py): computed once for both."""
    greedy = probe_and_greedy_runs.profiles["greedy"]
    a, b = probe_and_greedy_runs(method, "probed"), probe_and_greedy_runs(method, "greedy")
    fa, fb = _files(a), _files(b)
    assert set(fb) - set(fa) == GREEDY_FILES and set(fa) <= set(fb)
    compared = 0
    for k, f in fa.items():
        if k in CLOCKS:
            continue
        if k.endswith(".pt"):  # torch files hold the same tensors (their zip records can differ)
            assert _same(torch.load(f, weights_only=False), torch.load(fb[k], weights_only=False)), k
        elif k.endswith(".json"):  # the same data, but a wall-clock time and the run's path
            assert _no_clock(json.loads(f.read_text())) == _no_clock(json.loads(fb[k].read_text())), k
        else:
            assert f.read_bytes() == fb[k].read_bytes(), k
        compared += 1
    assert {"metrics.csv", "probes.csv"} <= set(fa) and any(k.startswith("checkpoints/") for k in fa)
    assert any(k.startswith("policy/") for k in fa) and compared > 5
    cfg_a, cfg_b = (json.loads((r / "config.json").read_text()) for r in (a, b))
    assert cfg_a["profile"]["greedy_evals"] is None and cfg_b["profile"]["greedy_evals"]["episodes"] == 2

    g = pd.read_csv(b / "greedy_evals.csv")
    assert list(g.columns) == greedy_eval_columns(SUBTASKS)
    test_start = greedy.stage_start("test")
    assert g["after_epoch"].tolist() == [test_start + 1] * 2 + [test_start + 3] * 2
    assert g["test_epochs_done"].tolist() == [2, 2, 4, 4] and g["episode"].tolist() == [0, 1, 0, 1]
    assert g["seed"].tolist() == [greedy_seed(t, e) for t, e in zip(g["test_epochs_done"], g["episode"])]
    assert set(g["goal"]) <= {0, 1} and (g["steps"] > 0).all()
    t = pd.read_csv(b / "greedy_eval_timing.csv")
    assert list(t.columns) == ["after_epoch", "test_epochs_done", "episodes", "wall_s"]
    assert t["test_epochs_done"].tolist() == [2, 4] and t["episodes"].tolist() == [2, 2]
    assert t["after_epoch"].tolist() == [test_start + 1, test_start + 3]  # where greedy_evals.csv says they ran
    for f in ("greedy_evals.csv", "greedy_eval_timing.csv", "metrics.csv"):  # the same writer and line ending
        data = (b / f).read_bytes()
        assert data.count(b"\r\n") == data.count(b"\n") == len(pd.read_csv(b / f)) + 1, f

@pytest.mark.long
def test_greedy_evals_survive_a_kill_and_a_split_run_byte_for_byte(tmp_path, profiles):
    _, greedy = profiles
    whole = run_one("ddpg", 1, greedy, tmp_path / "whole")
    part = tmp_path / "part"
    test_start = greedy.stage_start("test")
    run_one("ddpg", 1, greedy, part, until_epoch=test_start)  # `hmp train`: no evaluation yet
    assert not (part / "greedy_evals.csv").exists() or len(pd.read_csv(part / "greedy_evals.csv")) == 0
    # killed after the first evaluation (after epoch 9) and one more epoch; the latest checkpoint is ckpt-000009
    run_one("ddpg", 1, greedy, part, resume=True, stop_after=3)
    assert (part / "checkpoints" / "LATEST").read_text().strip() == f"ckpt-{test_start + 1:06d}"
    assert pd.read_csv(part / "greedy_evals.csv")["after_epoch"].tolist() == [test_start + 1] * 2  # to be dropped
    run_one("ddpg", 1, greedy, part, resume=True)
    for f in ("greedy_evals.csv", "metrics.csv", "probes.csv"):
        assert (whole / f).read_bytes() == (part / f).read_bytes(), f
    assert pd.read_csv(part / "greedy_eval_timing.csv")["test_epochs_done"].tolist() == [2, 4]
    other = pd.read_csv(run_one("qlearning", 2, greedy, tmp_path / "other") / "greedy_evals.csv")
    assert other["seed"].tolist() == pd.read_csv(whole / "greedy_evals.csv")["seed"].tolist()  # whatever the run


def test_greedy_seeds_are_apart_from_epoch_and_probe_seeds():
    """For run seeds 0-99 and every epoch of the full profile (the test stage's and Table II's evaluation
    epochs among them), 100 probe episodes of each task, and up to 100 greedy episodes at every 10 test
    epochs: no seed is used twice."""
    full = load_profile("full")
    epochs = {epoch_seed(s, e) for s in range(100) for e in range(full.total_epochs)}
    probes = {probe_seed(k, ep) for k in range(len(probe_tasks(SUBTASKS))) for ep in range(100)}
    test_epochs = full.stages[[s.name for s in full.stages].index("test")].epochs
    greedy = [greedy_seed(t, ep) for t in range(10, test_epochs + 1, 10) for ep in range(100)]
    assert len(set(greedy)) == len(greedy) == 100 * test_epochs // 10
    assert not set(greedy) & epochs and not set(greedy) & probes
    assert full.greedy_evals.every_test_epochs % 10 == 0 and full.greedy_evals.episodes <= 100


def _write(tmp_path, text, name="p.yaml"):
    (tmp_path / name).write_text(text)
    return str(tmp_path / name)


def test_the_profile_entry_is_validated_merged_and_off_when_absent(tmp_path):
    on = load_profile(_write(tmp_path, "extends: tiny\ngreedy_evals: {every_test_epochs: 2, episodes: 3, "
                                       "episodes_by_method: {qlearning: 1}}\n"))
    assert on.greedy_evals == GreedyEvals(2, 3, {"qlearning": 1})
    assert (on.greedy_evals.episodes_for("qlearning"), on.greedy_evals.episodes_for("mps")) == (1, 3)
    child = load_profile(_write(tmp_path, f"extends: {tmp_path / 'p.yaml'}\ngreedy_evals: {{episodes: 5}}\n", "c.yaml"))
    assert child.greedy_evals == GreedyEvals(2, 5, {"qlearning": 1})  # only the keys it names change
    assert (on.greedy_episodes_for("mps"), child.greedy_episodes_for("qlearning")) == (3, 1)
    short = load_profile(_write(tmp_path, "extends: tiny\ngreedy_evals: {every_test_epochs: 6, episodes: 3}\n", "s.yaml"))
    assert short.greedy_evals.episodes == 3 and short.greedy_episodes_for("mps") == 0  # tiny's test stage: 5 epochs
    off = load_profile(_write(tmp_path, f"extends: {tmp_path / 'p.yaml'}\ngreedy_evals: null\n", "off.yaml"))
    assert off.greedy_evals is None and load_profile("tiny").greedy_evals is None
    assert load_profile("full").greedy_evals == GreedyEvals(100, 40, {"qlearning": 15})
    for bad, match in [("{every_test_epochs: 2, episodes: 3, episods: 1}", r"unknown key\(s\) \['episods'\]"),
                       ("{every_test_epochs: 2}", r"missing \['episodes'\]"),
                       ("{every_test_epochs: 0, episodes: 3}", "every_test_epochs must be an integer >= 1, got 0"),
                       ("{every_test_epochs: 2, episodes: -1}", "episodes must be an integer >= 0, got -1"),
                       ("{every_test_epochs: 2, episodes: true}", "episodes must be an integer >= 0, got True"),
                       ("{every_test_epochs: 2.5, episodes: 3}", "every_test_epochs must be an integer"),
                       ("{every_test_epochs: 2, episodes: 3, episodes_by_method: {qlerning: 1}}", "qlerning"),
                       ("{every_test_epochs: 2, episodes: 3, episodes_by_method: {qlearning: -2}}",
                        "episodes_by_method.qlearning must be an integer >= 0"),
                       ("[100, 40]", "expected a mapping")]:
        with pytest.raises(ProfileError, match=match):
            load_profile(_write(tmp_path, f"extends: tiny\ngreedy_evals: {bad}\n", "bad.yaml"))


def test_cli_reports_a_bad_greedy_evals_entry_in_one_line(tmp_path):
    bad = _write(tmp_path, yaml.safe_dump({"extends": "tiny", "greedy_evals": {"every": 100, "episodes": 40}}))
    from typer.testing import CliRunner

    from cli_helpers import one_error_line
    from hmp.cli import app

    one_error_line(CliRunner().invoke(app, ["train", "--profile", bad, "--out", str(tmp_path / "r")]),
                   "greedy_evals: unknown key(s) ['every']", "missing ['every_test_epochs']")
    assert not (tmp_path / "r").exists()


def test_a_test_stage_shorter_than_the_spacing_writes_no_greedy_files(tmp_path, profiles):
    plain, _ = profiles
    short = dataclasses.replace(plain, greedy_evals=GreedyEvals(every_test_epochs=6, episodes=2))  # 5 test epochs
    run = run_one("qlearning", 0, short, tmp_path / "short")
    assert (run / "DONE").is_file() and not set(_files(run)) & GREEDY_FILES
