"""experiments/staged_vs_direct.py: staged beside direct from two results folders' run_scores.csv."""

from pathlib import Path

import pandas as pd
import pytest
from script_helpers import load_script

from hmp.analysis.profile_comparison import profile_comparison, read_scores

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "experiments" / "results"
STAGED, DIRECT = RESULTS / "greedy-reruns", RESULTS / "direct"


def _module():
    return load_script(ROOT / "experiments" / "staged_vs_direct.py")


def _folder(path: Path, method: str, test_goals: list[float]) -> Path:
    path.mkdir()
    pd.DataFrame({"method": method, "seed": range(len(test_goals)), "table2_goal": test_goals,
                  "test_goal": test_goals, "test_first100_goal": test_goals,
                  "late_greedy_goal": test_goals}).to_csv(path / "run_scores.csv", index=False)
    return path


def test_writes_the_table_into_the_direct_folder_or_out(tmp_path, capsys):
    staged = _folder(tmp_path / "staged", "ddpg", [0.9, 0.8])
    direct = _folder(tmp_path / "direct", "ddpg", [0.7, 0.6])
    assert _module().main([str(staged), str(direct)]) == 0
    comp = pd.read_csv(direct / "staged_vs_direct.csv")
    assert list(comp["statistic"]) == ["test_goal", "test_first100_goal", "table2_goal", "late_greedy_goal"]
    assert (comp["paired_seeds"] == 2).all() and comp["difference_points"].tolist() == pytest.approx([20] * 4)
    text = (direct / "staged_vs_direct.md").read_text()
    assert "not separable with 2 seeds" in text and "(2 staged runs)" in text
    assert text == capsys.readouterr().out
    assert _module().main([str(staged), str(direct), "--out", str(tmp_path / "elsewhere")]) == 0
    assert (tmp_path / "elsewhere" / "staged_vs_direct.md").is_file()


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
    rebuilt = profile_comparison(read_scores(STAGED), read_scores(DIRECT))
    pd.testing.assert_frame_equal(committed.fillna({"seed_ids": ""}), rebuilt.fillna({"seed_ids": ""}),
                                  check_dtype=False)
