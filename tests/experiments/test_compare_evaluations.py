"""experiments/compare_evaluations.py: episode-by-episode comparison of two copies of runs' evaluations."""

import shutil
from pathlib import Path

import pandas as pd
from script_helpers import load_script

ROOT = Path(__file__).resolve().parents[2]
RUNS = ROOT / "experiments" / "results" / "runs"


def _module():
    return load_script(ROOT / "experiments" / "compare_evaluations.py")


def test_same_evaluations_compare_equal_and_a_changed_episode_is_found(tmp_path, capsys):
    mod = _module()
    run = Path("ddpg") / "seed0"
    copy = tmp_path / "runs" / run / "robustness"
    copy.mkdir(parents=True)
    shutil.copy(RUNS / run / "robustness" / "none.csv", copy / "none.csv")
    same = mod.compare(RUNS, tmp_path / "runs")
    assert same["run"].tolist() == [str(run)]
    assert same.loc[0, ["outcome_differs", "length_differs", "max_return_diff"]].tolist() == [0, 0, 0.0]

    d = pd.read_csv(copy / "none.csv")
    d.loc[3, ["goal", "collision"]] = [1 - d.loc[3, "goal"], 1 - d.loc[3, "collision"]]
    d.loc[7, "steps"] += 1
    d.to_csv(copy / "none.csv", index=False)
    changed = mod.compare(RUNS, tmp_path / "runs").iloc[0]
    assert (changed.outcome_differs, changed.length_differs) == (1, 1)
    assert changed.goal_a != changed.goal_b
    assert mod.main([str(RUNS), str(tmp_path / "runs")]) == 0
    assert "1 end differently" in capsys.readouterr().out
    assert mod.main([str(RUNS), str(tmp_path / "nothing")]) == 1
