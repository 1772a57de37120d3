"""A run split into `hmp train`, `hmp test` and `hmp eval` (a fresh process each) equals one uninterrupted
run, epoch for epoch, for all three learners (DESIGN §6, §8).

The profile is long in episodes and short in steps: 200 epochs of 10 steps, every subtask present in its
stages and in the test, on the v1 scenario with its triggers removed so that every vehicle moves from the
first step and its speed profile shapes every observation. With the per-process speed-profile cache this
run once depended on which episodes had run before in the same process (5e1f900: a cache keyed by the speed
rounded to 1 mm/s; put back, it fails the ddpg case at 10 steps an epoch as at 20, and passes at 70 epochs:
the 200 epochs are its chance to draw two speeds that close, tests/PLANTED_FAULTS.md)."""

import subprocess
import sys

import pandas as pd
import pytest
import yaml

from hmp.env import DEFAULT_SCENARIO
from hmp.experiments import load_profile, run_one

HMP = [sys.executable, "-m", "hmp.cli"]
PROFILE = {
    "extends": "full", "seeds": 1, "checkpoint_every": 1000, "record_eval_episodes": 0, "max_steps": 10,
    # 2 probes per task at each learning stage's end: the split still runs them, at a tenth of full's 50
    # (1000 probe episodes were most of this test's time)
    "probe_episodes": 2, "probe_episodes_by_method": {}, "record_probe_episodes": 0,
    "stages": [
        {"name": "stage0_empty", "epochs": 5, "learn": True, "presence": {"lane_change": 0.0, "left_turn": 0.0, "u_turn": 0.0}},
        {"name": "stage1_lane_change", "epochs": 45, "learn": True, "presence": {"lane_change": 1.0, "left_turn": 0.0, "u_turn": 0.0}},
        {"name": "stage2_left_turn", "epochs": 45, "learn": True, "presence": {"lane_change": 0.0, "left_turn": 1.0, "u_turn": 0.0}},
        {"name": "stage3_u_turn", "epochs": 45, "learn": True, "presence": {"lane_change": 0.0, "left_turn": 0.0, "u_turn": 1.0}},
        {"name": "test", "epochs": 45, "learn": True, "presence": {"lane_change": 1.0, "left_turn": 1.0, "u_turn": 1.0}},
        {"name": "eval", "epochs": 15, "learn": False, "presence": {"lane_change": 1.0, "left_turn": 1.0, "u_turn": 1.0}},
    ]}


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    d = tmp_path_factory.mktemp("split")
    raw = yaml.safe_load(DEFAULT_SCENARIO.read_text())
    raw["network"] = {k: str((DEFAULT_SCENARIO.parent / v).resolve()) for k, v in raw["network"].items()}
    for st in raw["subtasks"].values():
        st["vehicle"].pop("trigger", None)  # every vehicle moves at once
        st["move_probability"] = 1.0
    (d / "scenario.yaml").write_text(yaml.safe_dump(raw))
    (d / "profile.yaml").write_text(yaml.safe_dump(PROFILE))
    return d


@pytest.mark.long
@pytest.mark.parametrize("method", ["mps", "ddpg", "qlearning"])
def test_train_test_eval_in_three_processes_equals_one_run(setup, tmp_path, method):
    profile, scenario = str(setup / "profile.yaml"), str(setup / "scenario.yaml")
    whole = run_one(method, 0, load_profile(profile), tmp_path / "whole", scenario=scenario)
    split = tmp_path / "split"
    for args in (["train", "--method", method, "--seed", "0", "--profile", profile, "--scenario", scenario,
                  "--out", str(split)], ["test", "--run", str(split)], ["eval", "--run", str(split)]):
        subprocess.run([*HMP, *args], check=True, capture_output=True)
    a, b = pd.read_csv(whole / "metrics.csv"), pd.read_csv(split / "metrics.csv")
    assert len(a) == 200 and (split / "DONE").exists()
    pd.testing.assert_frame_equal(a, b)
