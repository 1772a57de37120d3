"""experiments/staged_vs_direct.py: staged beside direct from two results folders' run_scores.csv."""

from pathlib import Path

import pandas as pd
import pytest
from script_helpers import load_script

from hmp.analysis.profile_comparison import profile_comparison, read_scores, staged_scores

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "experiments" / "results"
STAGED, DIRECT = RESULTS / "greedy-reruns", RESULTS / "direct"  # and TD3's staged runs: RESULTS (the sweep)


def _module():
    return load_script(ROOT / "experiments" / "staged_vs_direct.py")


def _scores(method: str, test_goals: list[float]) -> pd.DataFrame:
    return pd.DataFrame({"method": method, "seed": range(len(test_goals)), "table2_goal": test_goals,
                         "test_goal": test_goals, "test_first100_goal": test_goals, "late_greedy_goal": test_goals})


def _folder(path: Path, method: str | list[str], test_goals: list[float] | list[list[float]]) -> Path:
    path.mkdir()
    methods, goals = ([method], [test_goals]) if isinstance(method, str) else (method, test_goals)
    pd.concat([_scores(m, g) for m, g in zip(methods, goals)]).to_csv(path / "run_scores.csv", index=False)
    return path


def test_writes_the_table_into_the_direct_folder_or_out(tmp_path, capsys):
    staged = _folder(tmp_path / "staged", "ddpg", [0.9, 0.8])
    direct = _folder(tmp_path / "direct", "ddpg", [0.7, 0.6])
    assert _module().main([str(staged), str(direct)]) == 0
    comp = pd.read_csv(direct / "staged_vs_direct.csv")
    assert list(comp["statistic"]) == ["test_goal", "test_first100_goal", "table2_goal", "late_greedy_goal"]
    assert (comp["paired_seeds"] == 2).all() and comp["difference_points"].tolist() == pytest.approx([20] * 4)
    text = (direct / "staged_vs_direct.md").read_text()
    assert "not separable with 2 seeds" in text and "(2 staged runs;" in text
    assert text == capsys.readouterr().out
    assert _module().main([str(staged), str(direct), "--out", str(tmp_path / "elsewhere")]) == 0
    assert (tmp_path / "elsewhere" / "staged_vs_direct.md").is_file()


def test_each_learners_seed_comes_from_the_first_staged_folder_that_has_it(tmp_path):
    reruns = _folder(tmp_path / "reruns", "ddpg", [0.9, 0.8])
    sweep = _folder(tmp_path / "sweep", ["ddpg", "td3", "qlearning"], [[0.1, 0.1, 0.3], [0.5, 0.7], [0.2, 0.2]])
    direct = _folder(tmp_path / "direct", ["ddpg", "td3"], [[0.7, 0.6, 0.4], [0.6, 0.6]])
    staged = staged_scores([read_scores(reruns), read_scores(sweep)], read_scores(direct))
    assert sorted(staged["method"].unique()) == ["ddpg", "td3"]  # Q-learning has no direct runs to pair with
    # seeds 0-1 are the reruns', seed 2 (which they lack) the sweep's
    assert staged.loc[staged["method"] == "ddpg", "test_goal"].tolist() == [0.9, 0.8, 0.3]
    assert _module().main([str(reruns), str(sweep), str(direct)]) == 0
    comp = pd.read_csv(direct / "staged_vs_direct.csv").set_index(["method", "statistic"])
    assert comp.loc[("ddpg", "test_goal"), "paired_seeds"] == 3
    assert comp.loc[("ddpg", "test_goal"), "difference_points"] == pytest.approx((20 + 20 - 10) / 3)
    assert comp.loc[("td3", "test_goal"), "difference_points"] == pytest.approx(0)


@pytest.mark.parametrize("broken", ["no folder", "no file"])
def test_a_missing_folder_or_scores_file_is_one_error_line(tmp_path, capsys, broken):
    staged = _folder(tmp_path / "staged", "ddpg", [0.9])
    direct = tmp_path / "direct"
    if broken == "no file":
        direct.mkdir()
    assert _module().main([str(staged), str(direct)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: no ") and err.count("\n") == 1 and "Traceback" not in err
    assert str(direct) in err
    assert not (direct / "staged_vs_direct.csv").exists()


def test_the_committed_table_is_the_committed_scores():
    """experiments/results/direct/staged_vs_direct.csv is rebuilt from the committed run_scores.csv."""
    committed = pd.read_csv(DIRECT / "staged_vs_direct.csv", dtype={"seed_ids": str})
    direct = read_scores(DIRECT)
    rebuilt = profile_comparison(staged_scores([read_scores(STAGED), read_scores(RESULTS)], direct), direct)
    pd.testing.assert_frame_equal(committed.fillna({"seed_ids": ""}), rebuilt.fillna({"seed_ids": ""}),
                                  check_dtype=False)
