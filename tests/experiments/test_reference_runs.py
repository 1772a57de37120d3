"""Reference drivers run through the same evaluation code as the learners (README, "Scenario v1"):
the evaluation epochs only, with the learners' epoch seeds, by method name from `hmp eval` and
`hmp reproduce`; a profile names its env id and an unknown one is refused."""

import json
import subprocess
import sys

import pandas as pd
import pytest

from hmp.experiments import ProfileError, load_profile, run_one

HMP = [sys.executable, "-m", "hmp.cli"]


@pytest.fixture(scope="module")
def tiny():
    return load_profile("tiny")


def test_a_reference_run_holds_the_evaluation_epochs_with_the_learners_seeds(tmp_path, tiny):
    ref = run_one("privileged", 3, tiny, tmp_path / "ref")
    learner = run_one("qlearning", 3, tiny, tmp_path / "q")
    a, b = pd.read_csv(ref / "metrics.csv"), pd.read_csv(learner / "metrics.csv")
    ev = b[b["stage"] == "eval"]
    assert list(a["epoch"]) == list(ev["epoch"]) and set(a["stage"]) == {"eval"}
    # same epochs, same env seeds: the same traffic (presence and motion draws)
    for col in ["lane_change_present", "left_turn_present", "u_turn_present", "left_turn_moved"]:
        assert a[col].tolist() == ev[col].tolist()
    cfg = json.loads((ref / "config.json").read_text())
    assert cfg["env"] == "hmp/Intersection-v1" and cfg["agent_config"]["speed_mps"] == 5.0
    assert (ref / "DONE").exists()


def test_hmp_eval_runs_a_reference_driver_by_name_and_refuses_a_learner(tmp_path):
    r = subprocess.run([*HMP, "eval", "--method", "blind", "--seed", "1", "--profile", "tiny", "--out",
                        str(tmp_path / "b")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert len(pd.read_csv(tmp_path / "b" / "metrics.csv")) == load_profile("tiny").stages[-1].epochs
    r = subprocess.run([*HMP, "eval", "--method", "ddpg", "--out", str(tmp_path / "d")], capture_output=True, text=True)
    assert r.returncode == 2 and "ddpg learns: `hmp train --method ddpg` first" in r.stderr
    r = subprocess.run([*HMP, "train", "--method", "blind", "--out", str(tmp_path / "t")], capture_output=True, text=True)
    assert r.returncode == 2 and "blind is a reference driver" in r.stderr
    r = subprocess.run([*HMP, "eval", "--method", "blind"], capture_output=True, text=True)
    assert r.returncode == 2 and "--method needs --out DIR" in r.stderr
    r = subprocess.run([*HMP, "eval"], capture_output=True, text=True)
    assert r.returncode == 2 and "give either --run DIR" in r.stderr


def test_profiles_name_their_env(tmp_path):
    assert load_profile("full").env == "hmp/Intersection-v1" and load_profile("quick").env == "hmp/Intersection-v1"
    assert load_profile("v0").env == "hmp/Intersection-v0" and load_profile("mps-learn-every-4").env == "hmp/Intersection-v0"
    assert {"blind", "privileged"} <= set(load_profile("full").methods)
    sc = load_profile("mps-shared-critic")  # the pilots' best MP variant on v1: its settings must still load
    cfg = sc.agent_config("mps")
    assert sc.env == "hmp/Intersection-v1" and sc.methods == ("mps",)
    assert len(sc.stages) == len(load_profile("full").stages)
    assert (cfg.mp_critic, cfg.mp_schedule.every_steps, cfg.manager.grow_radius) == ("fallback", 4, 2.0)
    assert cfg.fallback_schedule.every_steps == cfg.ddqn_schedule.every_steps == 4
    bad = tmp_path / "bad.yaml"
    bad.write_text("extends: full\nenv: hmp/Intersection-v9\n")
    with pytest.raises(ProfileError, match=r"bad\.yaml: env: unknown id 'hmp/Intersection-v9'"):
        load_profile(str(bad))
