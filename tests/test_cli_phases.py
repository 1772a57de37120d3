"""The command line does only what it is asked (issue 44): `hmp test` and `hmp eval` never run an earlier
phase, `--resume` checks that it continues the same run and says when there is nothing to do, a finished
run's evaluation writes nothing inside it, Ctrl-C says where it stopped, `--set` overrides a profile."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

import hmp.cli.experiment_commands as commands
from hmp.cli import app

from cli_helpers import one_error_line, snapshot

cli = CliRunner()


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """A tiny DDPG run after `hmp train` (the offline stages only)."""
    out = tmp_path_factory.mktemp("phases") / "ddpg"
    r = cli.invoke(app, ["train", "--method", "ddpg", "--profile", "tiny", "--out", str(out)])
    assert r.exit_code == 0, r.output
    return out


@pytest.fixture
def run_copy(trained, tmp_path) -> Path:
    d = tmp_path / "run"
    shutil.copytree(trained, d)
    return d


def _metrics_rows(run: Path) -> int:
    return len((run / "metrics.csv").read_text().splitlines()) - 1


def test_train_prints_what_it_will_run_on_one_line(tmp_path):
    out = tmp_path / ("a-long-folder-name-so-that-the-line-is-longer-than-eighty-columns" * 2) / "run"
    r = cli.invoke(app, ["train", "--method", "qlearning", "--profile", "tiny", "--out", str(out)])
    assert r.exit_code == 0, r.output
    plan = [ln for ln in r.stderr.splitlines() if ln.startswith("train: qlearning seed 0")]
    assert len(plan) == 1, r.stderr
    assert "profile tiny: epochs 0..7 of 14" in plan[0] and "stage0_empty 2" in plan[0] and "about " in plan[0]
    progress = [ln for ln in r.stderr.splitlines() if "epoch" in ln and "return(EMA)" in ln]
    assert progress and all("goal so far" in ln and ln.rstrip().endswith("%") for ln in progress), r.stderr


def test_eval_on_a_trained_run_refuses_and_runs_nothing(run_copy):
    before = snapshot(run_copy)
    one_error_line(cli.invoke(app, ["eval", "--run", str(run_copy)]), "`test` has not finished",
                   f"`hmp test --run {run_copy}`")
    assert snapshot(run_copy) == before


def test_test_on_an_interrupted_train_refuses_and_runs_nothing(tmp_path):
    from hmp.experiments import load_profile, run_one

    run = run_one("ddpg", 0, load_profile("tiny"), tmp_path / "run", stop_after=5)  # the last checkpoint: epoch 4
    before = snapshot(run)
    one_error_line(cli.invoke(app, ["test", "--run", str(run)]), "`train` has not finished (4 of its 8 epochs done)",
                   f"`hmp train --resume --out {run}`")
    assert snapshot(run) == before


def test_resume_with_another_method_names_it_and_never_suggests_force(run_copy):
    before = snapshot(run_copy)
    line = one_error_line(cli.invoke(app, ["train", "--method", "mps", "--resume", "--out", str(run_copy)]),
                          "started with method ddpg (not mps: --method ddpg)")
    assert "--force" not in line
    for args, what in ((["--seed", "3"], "seed 0 (not 3"), (["--profile", "quick"], "profile tiny with other")):
        line = one_error_line(cli.invoke(app, ["train", "--method", "ddpg", "--resume", "--out", str(run_copy), *args]),
                              what)
        assert "--force" not in line
    assert snapshot(run_copy) == before


def test_resume_of_a_finished_phase_says_there_is_nothing_to_do(run_copy):
    before = snapshot(run_copy)
    r = cli.invoke(app, ["train", "--resume", "--out", str(run_copy)])
    assert r.exit_code == 0, r.output
    assert "already finished (epochs 0..7), nothing to do" in r.stdout and f"hmp test --run {run_copy}" in r.stdout
    assert snapshot(run_copy) == before


def test_test_then_eval_print_the_evaluation_and_a_second_test_does_nothing(run_copy):
    r = cli.invoke(app, ["test", "--run", str(run_copy)])
    assert r.exit_code == 0 and _metrics_rows(run_copy) == 13, r.output
    r = cli.invoke(app, ["test", "--run", str(run_copy)])
    assert r.exit_code == 0 and "already finished" in r.stdout and _metrics_rows(run_copy) == 13
    assert f"next: `hmp eval --run {run_copy}`" in r.stdout
    r = cli.invoke(app, ["train", "--resume", "--out", str(run_copy)])  # train is two phases behind: eval is next
    assert r.exit_code == 0 and f"next: `hmp eval --run {run_copy}`" in r.stdout, r.stdout
    r = cli.invoke(app, ["eval", "--run", str(run_copy)])
    assert r.exit_code == 0, r.output
    assert "1 evaluation episodes: goal 0% [0, 79], collision" in r.stdout and "return" in r.stdout, r.stdout
    assert _metrics_rows(run_copy) == 14 and (run_copy / "DONE").is_file()
    # a finished run evaluated again: results on stdout (and in --out), nothing written inside the run
    before = snapshot(run_copy)
    r = cli.invoke(app, ["eval", "--run", str(run_copy)])
    assert r.exit_code == 0 and "(background none): 1 evaluation episodes: goal" in r.stdout, r.output
    r = cli.invoke(app, ["eval", "--run", str(run_copy)])  # again: no "exists; use --force"
    assert r.exit_code == 0, r.output
    out = run_copy.parent / "eval-out"
    r = cli.invoke(app, ["eval", "--run", str(run_copy), "--out", str(out)])
    assert r.exit_code == 0 and (out / "none.csv").is_file() and f"wrote {out / 'none.csv'}" in r.stdout, r.output
    assert snapshot(run_copy) == before


def test_ctrl_c_says_where_it_stopped_and_how_to_resume(tmp_path, monkeypatch):
    real = commands.run_one

    def interrupted(*args, on_epoch, **kw):
        def report(p):
            on_epoch(p)
            if p.epoch == 4:
                raise KeyboardInterrupt

        return real(*args, on_epoch=report, **kw)

    monkeypatch.setattr(commands, "run_one", interrupted)
    out = tmp_path / "run"
    r = cli.invoke(app, ["train", "--method", "qlearning", "--profile", "tiny", "--out", str(out)])
    assert r.exit_code == 130, r.output
    assert (f"interrupted at epoch 4 of 14 (stage2_left_turn); the last checkpoint keeps epochs 0..3; "
            f"`hmp train --resume --out {out}` continues from epoch 4") in r.stderr, r.stderr
    monkeypatch.setattr(commands, "run_one", real)
    r = cli.invoke(app, ["train", "--resume", "--out", str(out)])
    assert r.exit_code == 0 and _metrics_rows(out) == 8, r.output


def test_resumed_progress_continues_the_running_figures(tmp_path):
    from hmp.experiments import load_profile, run_one

    tiny = load_profile("tiny")
    whole, resumed = [], []
    run_one("qlearning", 0, tiny, tmp_path / "a", on_epoch=whole.append)
    run_one("qlearning", 0, tiny, tmp_path / "b", stop_after=6)  # checkpoints at epochs 3 and 6
    run_one("qlearning", 0, tiny, tmp_path / "b", resume=True, on_epoch=resumed.append)
    assert resumed[0].epoch == 7
    by_epoch = {p.epoch: p for p in whole}
    for p in resumed:
        assert p.return_ema == pytest.approx(by_epoch[p.epoch].return_ema)
        assert p.success_so_far == pytest.approx(by_epoch[p.epoch].success_so_far)


def test_set_overrides_are_typed_and_recorded(tmp_path):
    out = tmp_path / "run"
    r = cli.invoke(app, ["train", "--method", "ddpg", "--profile", "tiny", "--out", str(out), "--set",
                         "agents.ddpg.ddpg.actor_lr=3e-4", "--set", "max_steps=50", "--set", "epoch_scale=0.0025"])
    assert r.exit_code == 0, r.output
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["profile"]["overrides"] == ["agents.ddpg.ddpg.actor_lr=3e-4", "max_steps=50", "epoch_scale=0.0025"]
    assert cfg["overrides"] == cfg["profile"]["overrides"]
    assert cfg["agent_config"]["ddpg"]["actor_lr"] == 3e-4 and cfg["profile"]["max_steps"] == 50
    assert "--set agents.ddpg.ddpg.actor_lr=3e-4" in r.stderr  # the plan line names them
    for item, expected in (("seedz=3", "--set seedz=3: unknown key 'seedz'; profile keys: ["),
                           ("seeds=two", "--set seeds=two: seeds: expected an integer, got 'two'"),
                           ("agents.ddpg.ddpg.actor_lr=fast", "--set agents.ddpg.ddpg.actor_lr=fast: ddpg.ddpg.actor_lr: "
                                                              "expected float, got 'fast'"),
                           ("agents.ddpg.ddpg.actr_lr=1", "unknown key(s) ['actr_lr']; known: ["),
                           ("seeds", "--set 'seeds': expected key=value")):
        one_error_line(cli.invoke(app, ["train", "--profile", "tiny", "--out", str(tmp_path / "new"), "--set", item]),
                       expected)
        one_error_line(cli.invoke(app, ["reproduce", "--profile", "tiny", "--out", str(tmp_path / "new"), "--set",
                                        item]), expected)
    assert not (tmp_path / "new").exists()
    one_error_line(cli.invoke(app, ["test", "--run", str(out), "--set", "seeds=3"]), "--set changes a profile")


# `hmp reproduce` showing run k of n with an ETA and a short summary: in the end-to-end reproduce of
# tests/experiments/test_executors.py, whose run prints the same lines (one reproduce instead of two).


def test_ctrl_c_in_reproduce_says_how_to_continue(tmp_path, monkeypatch):
    def interrupted(*args, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(commands, "run_pool", interrupted)
    r = cli.invoke(app, ["reproduce", "--profile", "tiny", "--methods", "blind", "--seeds", "1", "--out", str(tmp_path),
                         "--set", "max_steps=50"])
    assert r.exit_code == 130, r.output
    assert (f"interrupted: 0 of 1 runs finished (under {tmp_path / 'runs'}); `hmp reproduce --profile tiny --set "
            f"max_steps=50 --out {tmp_path} --methods blind --seeds 1 --resume` keeps them") in r.stderr, r.stderr


def test_reproduce_of_a_profile_without_evaluation_stage_runs_and_builds_no_table(tmp_path):
    prof = tmp_path / "screen.yaml"  # as experiments/profiles/screen-lane-change.yaml: one learning stage
    prof.write_text("extends: tiny\nmax_steps: 50\nstages:\n  - {name: stage1_lane_change, epochs: 2, learn: true, "
                    "presence: {lane_change: 1.0, left_turn: 0.0, u_turn: 0.0}}\n")
    r = cli.invoke(app, ["reproduce", "--profile", str(prof), "--methods", "qlearning", "--seeds", "1", "--jobs", "1",
                         "--out", str(tmp_path / "out")])
    assert r.exit_code == 0, r.output
    assert "profile screen has no evaluation stage: runs only, no Table II" in r.output
    assert (tmp_path / "out" / "runs" / "qlearning" / "seed0" / "DONE").is_file()
    assert not (tmp_path / "out" / "table2.md").exists()
