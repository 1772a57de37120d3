"""Stage-end probes leave the run untouched (DESIGN §6): a run with probes equals the same run without them
in every learning metric and in the agent it ends with, bit for bit, for all three learners; the probes
themselves are deterministic, stored per episode, resumable, and a few are recorded for replay."""

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
import torch

from hmp.experiments import load_profile, run_one
from hmp.experiments.probes import probe_tasks


@pytest.fixture(scope="module")
def profiles():
    base = dataclasses.replace(load_profile("tiny"), checkpoint_every=1000)
    return base, dataclasses.replace(base, probe_episodes=2, record_probe_episodes=1)


def _agent_state(run):
    ckpt = _ckpt(run)
    return {f.relative_to(ckpt).as_posix(): f.read_bytes() for f in sorted((ckpt / "agent").rglob("*")) if f.is_file()}


@pytest.mark.long
@pytest.mark.xdist_group("probe_and_greedy_runs")  # their runs: tests/experiments/conftest.py
@pytest.mark.parametrize("method", ["mps", "ddpg", "qlearning"])
def test_a_run_with_probes_equals_the_run_without_them(probe_and_greedy_runs, method):
    probed = probe_and_greedy_runs.profiles["probed"]
    a, b = probe_and_greedy_runs(method, "plain"), probe_and_greedy_runs(method, "probed")
    assert (a / "metrics.csv").read_bytes() == (b / "metrics.csv").read_bytes()
    sa, sb = _agent_state(a), _agent_state(b)
    assert sa.keys() == sb.keys()
    for k in sa:  # torch files hold the same tensors, json the same data (but a wall-clock time), others the same bytes
        if k.endswith(".pt"):
            load = lambda run: torch.load(_ckpt(run) / k, weights_only=False)  # noqa: E731
            assert _same(load(a), load(b)), k
        elif k.endswith(".json"):
            assert _no_clock(json.loads(sa[k])) == _no_clock(json.loads(sb[k])), k
        else:
            assert sa[k] == sb[k], k
    p = pd.read_csv(b / "probes.csv")
    learning = [s.name for s in probed.stages if s.learn]
    assert list(p["after_stage"].unique()) == learning
    assert len(p) == len(learning) * len(probe_tasks(("lane_change", "left_turn", "u_turn"))) * 2
    assert not (a / "probes.csv").exists()
    recorded = sorted(f.name for f in (b / "episodes").glob(f"{method}_probe_*.npz"))
    assert len(recorded) == 2 * 3 and all(("stage3_u_turn" in f or "_test_" in f) for f in recorded)


def _no_clock(d):
    if isinstance(d, dict):
        return {k: _no_clock(v) for k, v in d.items() if k != "wall_time"}
    return [_no_clock(v) for v in d] if isinstance(d, list) else d


def _ckpt(run):
    return run / "checkpoints" / (run / "checkpoints" / "LATEST").read_text()


def _same(x, y) -> bool:
    if isinstance(x, torch.Tensor):
        return torch.equal(x, y)
    if isinstance(x, dict):
        return x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    if isinstance(x, (list, tuple)):
        return len(x) == len(y) and all(_same(i, j) for i, j in zip(x, y))
    if isinstance(x, np.ndarray):
        return np.array_equal(x, y)
    return x == y


@pytest.mark.long
def test_probes_are_the_same_episodes_in_every_run_and_survive_a_resume(tmp_path, profiles):
    _, probed = profiles
    whole = run_one("qlearning", 1, probed, tmp_path / "whole")
    part = tmp_path / "part"
    run_one("qlearning", 1, probed, part, stop_after=probed.stage_start("stage2_left_turn") + 1)
    run_one("qlearning", 1, probed, part, resume=True)
    a, b = pd.read_csv(whole / "probes.csv"), pd.read_csv(part / "probes.csv")
    pd.testing.assert_frame_equal(a, b)
    other = pd.read_csv(run_one("qlearning", 2, probed, tmp_path / "other") / "probes.csv")
    assert a["seed"].tolist() == other["seed"].tolist()  # fixed probe seeds, whatever the run seed
    moved = a[a["probe"] == "left_turn"]
    assert len(moved) and set(a["probe"]) == {"empty", "lane_change", "left_turn", "u_turn"}
    t = pd.read_csv(whole / "probe_timing.csv")
    learned = [s for s in probed.stages if s.learn]
    assert list(t["after_stage"]) == [s.name for s in learned]
    assert list(t["after_epoch"]) == [probed.stage_start(s.name) + s.epochs - 1 for s in learned]
    assert list(t["episodes"]) == [len(a[a["after_stage"] == s.name]) for s in learned]  # every probe episode timed


@pytest.mark.long
def test_hmp_table_writes_retention_forgetting_and_reuse(tmp_path, profiles):
    import subprocess
    import sys

    _, probed = profiles
    for seed in (0, 1):
        run_one("qlearning", seed, probed, tmp_path / "runs" / "qlearning" / f"seed{seed}")
    r = subprocess.run([sys.executable, "-m", "hmp.cli", "table", str(tmp_path / "runs"), "--out", str(tmp_path / "out")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    md = (tmp_path / "out" / "retention.md").read_text()
    assert "### Q Learning (2 seeds)" in md and "| stage3_u_turn |" in md and "## Forgetting" in md
    f = pd.read_csv(tmp_path / "out" / "forgetting.csv")
    assert set(f["subtask"]) == {"lane_change", "left_turn", "u_turn", "mean"} and set(f["against"]) == {"offline_end", "test_end"}
    assert "Goal, first 50 test epochs" in (tmp_path / "out" / "reuse.md").read_text()
    assert (tmp_path / "out" / "fig_retention.png").stat().st_size > 10_000
    assert "probe share" in (tmp_path / "out" / "durations.md").read_text()


def test_a_method_can_have_its_own_probe_count(tmp_path, profiles):
    """probe_episodes_by_method: Q-learning probes 1 episode per task where the profile says 2; the same
    probe episodes (the first seeds of each task), and the run's learning is untouched."""
    plain, probed = profiles
    own = dataclasses.replace(probed, probe_episodes_by_method={"qlearning": 1})
    assert own.probes_for("qlearning") == 1 and own.probes_for("mps") == 2
    one = run_one("qlearning", 3, own, tmp_path / "one")
    two = run_one("qlearning", 3, probed, tmp_path / "two")
    assert (one / "metrics.csv").read_bytes() == (two / "metrics.csv").read_bytes()
    a, b = pd.read_csv(one / "probes.csv"), pd.read_csv(two / "probes.csv")
    assert a.groupby(["after_stage", "probe"]).size().eq(1).all() and b.groupby(["after_stage", "probe"]).size().eq(2).all()
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b[b["episode"] == 0].reset_index(drop=True))
    assert json.loads((one / "config.json").read_text())["profile"]["probe_episodes_by_method"] == {"qlearning": 1}
