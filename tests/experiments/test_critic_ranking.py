"""Issue 41's critic-ranking diagnostic (hmp.experiments.critic_ranking, experiments/critic_ranking.py): the
summary on hand-worked rows, a run's ranking repeated exactly, the rule driving the rule's episodes, and
one line for what it cannot read."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from hmp.experiments import load_profile, run_one
from hmp.experiments.critic_ranking import rank_run, summarise
from hmp.experiments.rundir import RunDirError
from script_helpers import load_script

SCRIPT = load_script(Path(__file__).resolve().parents[2] / "experiments" / "critic_ranking.py")


def test_the_summary_on_hand_worked_rows():
    steps = pd.DataFrame({
        "driver": ["rule", "rule", "rule", "learner", "learner"], "episode": [0, 0, 1, 0, 0],
        "step": [0, 1, 0, 0, 1], "moved": [True, True, False, True, True], "passed": [False, False, False, False, True],
        "a_rule": [-0.5, 0.0, 0.2, -1.0, 0.5], "a_pi": [0.5, -0.2, 0.2, 0.0, 0.5],
        "q_rule": [2.0, 1.0, 0.0, 3.0, 1.0], "q_pi": [1.0, 1.5, 0.0, 1.0, 1.0], "goal": [True, True, False, False, False]})
    t = summarise(steps).set_index(["driver", "moved", "passed"])
    row = t.loc[("rule", True, False)]
    assert row.states == 2 and row.goal == 1.0 and row.mean_gap == pytest.approx(0.4)
    assert row.mean_abs_gap == pytest.approx(0.6) and row.rule_better == 0.5  # 2 > 1 yes, 1 > 1.5 no
    assert t.loc[("rule", False, False)].rule_better == 0.0  # a tie is not "better"
    assert t.loc[("learner", True, False)].mean_gap == pytest.approx(1.0) and t.loc[("learner", True, True)].goal == 0.0


@pytest.fixture(scope="module")
def ddpg_run(tmp_path_factory):
    """Three epochs of tiny's flat DDPG (its first checkpoint), with episodes long enough for the rule to pass."""
    profile = load_profile("tiny", ["max_steps=500"])
    return run_one("ddpg", 0, profile, tmp_path_factory.mktemp("rank") / "run", until_epoch=3)


def test_a_runs_ranking_repeats_and_the_rule_drives_its_own_episodes(ddpg_run):
    a, b = rank_run(ddpg_run, episodes=2), rank_run(ddpg_run, episodes=2)
    pd.testing.assert_frame_equal(a, b)
    assert set(a.driver) == {"rule", "learner"} and (a.groupby("driver").episode.nunique() == 2).all()
    # the untrained tiny learner times out where the rule passes: the two drivers drove differently
    goals = a.drop_duplicates(["driver", "episode"]).groupby("driver").goal.mean()
    assert goals["rule"] == 1.0 and goals["learner"] < 1.0


def test_what_it_cannot_read_is_one_line(tmp_path, ddpg_run, capsys):
    q = run_one("qlearning", 0, load_profile("tiny"), tmp_path / "q", until_epoch=2)
    with pytest.raises(RunDirError, match="flat DDPG"):
        rank_run(q)
    assert SCRIPT.main([str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: no finished run") and err.count("\n") == 1
    assert SCRIPT.main([str(ddpg_run), "--episodes", "0"]) == 2
    assert SCRIPT.main([str(ddpg_run)]) == 2  # not finished: the script ranks finished runs only


def test_the_script_ranks_each_finished_run_into_its_tables(tmp_path, ddpg_run):
    import shutil

    run = tmp_path / "screen" / "somevariant" / "runs" / "ddpg" / "seed0"  # the screen's layout
    shutil.copytree(ddpg_run, run)
    (run / "DONE").write_text("x")
    assert SCRIPT.main([str(tmp_path / "screen"), "--episodes", "1", "--jobs", "1", "--out", str(tmp_path / "out")]) == 0
    seeds = pd.read_csv(tmp_path / "out" / "critic_ranking_seeds.csv")
    assert set(seeds.variant) == {"somevariant"} and set(seeds.seed) == {0} and set(seeds.driver) == {"rule", "learner"}
    assert "| somevariant | rule |" in (tmp_path / "out" / "critic_ranking.md").read_text()
