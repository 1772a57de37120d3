"""The bad-input sweep: each class of bad input gives one clear line and exit code 2 (no traceback),
and destroys no data. The replay classes (no sumo-gui, no Xvfb, a corrupt episode file) are in
``tests/replay/test_replay_cli.py``; a bad profile ``agents`` entry in ``tests/experiments/test_profile_agents.py``."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hmp.cli import app

from cli_helpers import one_error_line, snapshot
from scenario_helpers import write_scenario

cli = CliRunner()




@pytest.fixture
def precious(tmp_path) -> Path:
    """A run directory holding something that a failed `hmp train --force` must not delete."""
    d = tmp_path / "run"
    d.mkdir()
    (d / "config.json").write_text("{}")
    (d / "notes.txt").write_text("keep me")
    return d


def _train(scenario: Path, out: Path):
    return cli.invoke(app, ["train", "--method", "qlearning", "--profile", "tiny", "--scenario", str(scenario),
                            "--out", str(out), "--force"])


def test_malformed_scenario_file(tmp_path, precious):
    before = snapshot(precious)
    broken = tmp_path / "broken.yaml"
    broken.write_text("network: [unclosed\n")
    one_error_line(_train(broken, precious), "broken.yaml", "not valid YAML")
    typo = write_scenario(tmp_path, lambda r: r["subtasks"]["left_turn"]["vehicle"].update(sped_mps=3))
    one_error_line(_train(typo, precious), "scenario.yaml: subtasks.left_turn.vehicle: unknown key(s) ['sped_mps']")
    assert snapshot(precious) == before


def test_missing_or_unreadable_network_file(tmp_path, precious):
    before = snapshot(precious)
    f = write_scenario(tmp_path, lambda r: r["network"].update(net_file="nowhere.net.xml"))
    one_error_line(_train(f, precious), "scenario.yaml: network.net_file: file not found", "nowhere.net.xml")
    garbage = tmp_path / "garbage.net.xml"
    garbage.write_text("this is not XML\n")
    f = write_scenario(tmp_path, lambda r: r["network"].update(net_file=str(garbage)))
    one_error_line(_train(f, precious), "garbage.net.xml", "not a readable SUMO network")
    assert snapshot(precious) == before


@pytest.mark.parametrize("lane", ["S2C_9", "S2C_-1", "S2C", "W2X_1"])
def test_a_lane_the_network_does_not_have(tmp_path, precious, lane):
    """S2C_9: an existing edge and a lane index it lacks (sumolib raised IndexError); S2C_-1 was
    sumolib's last lane of S2C; S2C has no lane index; W2X is no edge at all."""
    before = snapshot(precious)
    f = write_scenario(tmp_path, lambda r: r["subtasks"]["u_turn"]["vehicle"]["legs"][0].update(lanes=[lane]))
    one_error_line(_train(f, precious), f"subtasks.u_turn.vehicle.legs[0].lanes: lane '{lane}' does not exist")
    assert snapshot(precious) == before


@pytest.mark.parametrize("action", [[math.nan], [math.inf], [-math.inf]], ids=["nan", "inf", "-inf"])
def test_a_non_finite_action(make_env, action):
    env = make_env(presence=0.0)
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError) as exc:
        env.step(action)
    assert len(str(exc.value).splitlines()) == 1 and "finite number" in str(exc.value)
    _, _, _, _, info = env.step([0.5])  # the refused action changed nothing: this is still step 1
    assert info["step"] == 1


@pytest.mark.parametrize("action", [[0.1, 0.2], [[0.1], [0.2]], [], "fast", None, {"throttle": 1}],
                         ids=["two", "column", "empty", "text", "none", "dict"])
def test_a_wrong_action_shape_or_type(make_env, action):
    env = make_env(presence=0.0)
    env.reset(seed=0)
    with pytest.raises(ValueError) as exc:
        env.step(action)
    assert len(str(exc.value).splitlines()) == 1 and "one finite number (" in str(exc.value)
    assert "outside [-1, 1] it is clipped" in str(exc.value)  # what the env does with 5.0, said as such
    assert env.step([0.5])[4]["step"] == 1


def test_an_out_of_range_action_is_clipped_as_the_message_says(make_env):
    env = make_env(presence=0.0)
    env.reset(seed=0)
    far = env.step([5.0])[4]["speed_mps"]
    env.reset(seed=0)
    assert env.step([1.0])[4]["speed_mps"] == far


# one worker under pytest-xdist (make test): the module-scoped fixture `trained_run` is built once, not on each
pytestmark = pytest.mark.xdist_group("test_bad_input")


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory):
    """A tiny flat-DDPG run stopped at the test stage (what `hmp test --run` continues)."""
    from hmp.experiments import load_profile, run_one

    tiny = load_profile("tiny")
    return run_one("ddpg", 0, tiny, tmp_path_factory.mktemp("run") / "ddpg", until_epoch=tiny.stage_start("test"))


@pytest.mark.parametrize("damaged", ["agent/flat_ddpg.pt", "runner.json"])
def test_a_corrupt_checkpoint(trained_run, damaged):
    ckpt = trained_run / "checkpoints" / (trained_run / "checkpoints" / "LATEST").read_text()
    target = ckpt / damaged
    intact = target.read_bytes()
    target.write_bytes(intact[:100] if damaged.endswith(".pt") else b"\n")
    try:
        before = snapshot(trained_run)
        r = cli.invoke(app, ["test", "--run", str(trained_run)])
        one_error_line(r, str(target), "corrupt checkpoint", "--force")
        assert snapshot(trained_run) == before  # metrics.csv not truncated, nothing else touched
    finally:
        target.write_bytes(intact)


def test_an_unknown_method_or_profile(tmp_path):
    out = tmp_path / "out"
    one_error_line(cli.invoke(app, ["train", "--method", "sarsa", "--out", str(out)]),
                   "unknown method 'sarsa'; choose one of ['mps', 'ddpg', 'qlearning', 'td3', 'sac', 'blind', 'privileged', 'causal', "
                   "'causal-nearest', 'imitation']")
    one_error_line(cli.invoke(app, ["train", "--profile", "huge", "--out", str(out)]),
                   "unknown profile 'huge'", "quick")
    one_error_line(cli.invoke(app, ["reproduce", "--profile", "huge", "--out", str(out)]), "unknown profile 'huge'")
    one_error_line(cli.invoke(app, ["reproduce", "--profile", "tiny", "--methods", "ddpg,sarsa", "--out", str(out)]),
                   "unknown method(s) ['sarsa']")
    one_error_line(cli.invoke(app, ["test", "--run", str(tmp_path / "missing")]), "not a run directory")
    r = cli.invoke(app, ["train", "--bogus-option"])  # Typer's own usage error, also exit code 2
    assert r.exit_code == 2 and "No such option" in r.stderr
    assert not out.exists()


def test_a_profile_that_lacks_keys_or_has_a_wrong_type(tmp_path):
    """An empty profile named KeyError 'stages'; `seeds: two` a ValueError of int(): both now name the key."""
    empty, typed = tmp_path / "empty.yaml", tmp_path / "typed.yaml"
    empty.write_text("")
    typed.write_text("extends: tiny\nseeds: two\n")
    out = tmp_path / "out"
    one_error_line(cli.invoke(app, ["train", "--profile", str(empty), "--out", str(out)]),
                   "empty.yaml: missing key(s) ['stages', 'seeds', 'methods', 'checkpoint_every']")
    one_error_line(cli.invoke(app, ["train", "--profile", str(typed), "--out", str(out)]),
                   "typed.yaml: seeds: expected an integer, got 'two'")
    bad_stage = tmp_path / "stage.yaml"
    bad_stage.write_text("extends: tiny\nstages: [{name: s, epochs: many, learn: true, presence: {}}]\n")
    one_error_line(cli.invoke(app, ["train", "--profile", str(bad_stage), "--out", str(out)]),
                   "stage.yaml: stages[0].epochs: expected an integer, got 'many'")
    assert not out.exists()


def test_options_are_named(tmp_path, precious):
    """`--seed -1` said "expected non-negative integer" without the option; `--out README.md` (a file) ended
    in a 43-line NotADirectoryError."""
    before = snapshot(precious)
    one_error_line(cli.invoke(app, ["train", "--profile", "tiny", "--seed", "-1", "--out", str(tmp_path / "new")]),
                   "--seed: expected a non-negative integer, got -1")
    a_file = tmp_path / "README.md"
    a_file.write_text("keep me")
    for args in (["train", "--profile", "tiny", "--out", str(a_file)],
                 ["train", "--profile", "tiny", "--out", str(a_file), "--force"],
                 ["eval", "--method", "blind", "--profile", "tiny", "--out", str(a_file)],
                 ["reproduce", "--profile", "tiny", "--out", str(a_file)],
                 ["table", str(precious), "--out", str(a_file)]):
        one_error_line(cli.invoke(app, args), f"--out {a_file}: exists and is not a directory")
    assert a_file.read_text() == "keep me" and snapshot(precious) == before
    assert not (tmp_path / "new").exists()


def test_a_truncated_checkpoint_says_what_is_wrong(trained_run):
    """An emptied checkpoint file said `corrupt checkpoint: corrupt (EOFError)`: nothing about what is wrong."""
    ckpt = trained_run / "checkpoints" / (trained_run / "checkpoints" / "LATEST").read_text()
    target = next(p for p in sorted((ckpt / "agent").iterdir()) if p.suffix == ".pt")
    intact = target.read_bytes()
    target.write_bytes(b"")
    try:
        line = one_error_line(cli.invoke(app, ["test", "--run", str(trained_run)]), str(target), "corrupt checkpoint")
        assert "corrupt checkpoint: corrupt" not in line and "(EOFError)" not in line, line
        assert "EOFError: the file ends before its data does (truncated)" in line
    finally:
        target.write_bytes(intact)
