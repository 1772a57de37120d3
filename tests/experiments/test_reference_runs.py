"""Reference drivers run through the same evaluation code as the learners (README, "Scenario v1"):
the evaluation epochs only, with the learners' epoch seeds, by method name from `hmp eval` and
`hmp reproduce`; a profile names its env id and an unknown one is refused."""

import json

import pandas as pd
import pytest

from hmp.experiments import ProfileError, load_profile, run_one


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
    """In this process (Typer's CliRunner; a subprocess each cost seconds of imports): the refusals are one
    ``error:`` line each, without a traceback."""
    from typer.testing import CliRunner

    from cli_helpers import one_error_line
    from hmp.cli import app

    cli = CliRunner()
    r = cli.invoke(app, ["eval", "--method", "blind", "--seed", "1", "--profile", "tiny", "--out", str(tmp_path / "b")])
    assert r.exit_code == 0, r.output
    assert len(pd.read_csv(tmp_path / "b" / "metrics.csv")) == load_profile("tiny").stages[-1].epochs
    one_error_line(cli.invoke(app, ["eval", "--method", "ddpg", "--out", str(tmp_path / "d")]),
                   "ddpg learns: `hmp train --method ddpg` first")
    one_error_line(cli.invoke(app, ["train", "--method", "blind", "--out", str(tmp_path / "t")]),
                   "blind is a reference driver")
    one_error_line(cli.invoke(app, ["eval", "--method", "blind"]), "--method needs --out DIR")
    one_error_line(cli.invoke(app, ["eval"]), "give either --run DIR")


def test_profiles_name_their_env(tmp_path):
    assert load_profile("full").env == "hmp/Intersection-v1" and load_profile("quick").env == "hmp/Intersection-v1"
    assert load_profile("v0").env == "hmp/Intersection-v0" and load_profile("mps-learn-every-4").env == "hmp/Intersection-v0"
    assert {"blind", "privileged"} <= set(load_profile("full").methods)
    sc = load_profile("mps-shared-critic")  # the pilots' best MP variant on v1: its settings must still load
    cfg = sc.agent_config("mps")
    assert sc.env == "hmp/Intersection-v1" and sc.methods == ("mps",)
    assert len(sc.stages) == len(load_profile("full").stages)
    assert (cfg.mp_critic, cfg.mp_schedule.train_every_steps, cfg.manager.grow_radius) == ("fallback", 4, 2.0)
    assert cfg.fallback_schedule.train_every_steps == cfg.decision.settings.schedule.train_every_steps == 4
    bad = tmp_path / "bad.yaml"
    bad.write_text("extends: full\nenv: hmp/Intersection-v9\n")
    with pytest.raises(ProfileError, match=r"bad\.yaml: env: unknown id 'hmp/Intersection-v9'"):
        load_profile(str(bad))
