"""hmp.analysis.profile_comparison: staged beside direct on paired seeds, known answers on synthetic tables."""

import numpy as np
import pandas as pd
import pytest

from hmp.analysis.profile_comparison import profile_comparison, profile_comparison_markdown

STAGED_DDPG_TEST = [0.80, 0.82, 0.78, 0.81, 0.79, 0.80]
DIRECT_DDPG_TEST = [0.60, 0.65, 0.58, 0.62, 0.61, 0.59]  # staged wins every seed by 17-21 points


def _rows(method, seeds, **stats):
    return pd.DataFrame({"method": method, "seed": seeds, **stats})


@pytest.fixture
def tables():
    """DDPG: 6 paired seeds (staged wins test_goal on each, loses table2_goal on each); MPs: staged seeds
    0-2, direct seeds 1, 2 and 7 (paired: 1 and 2); Q learning staged only, TD3 direct only."""
    six = list(range(6))
    staged = pd.concat([
        _rows("ddpg", six, test_goal=STAGED_DDPG_TEST, table2_goal=[0.5] * 6, late_greedy_goal=[0.9] * 6),
        _rows("mps", [0, 1, 2], test_goal=[0.9, 0.7, 0.8], table2_goal=[0.6, 0.6, 0.6],
              late_greedy_goal=[0.7, np.nan, 0.8]),
        _rows("qlearning", [0], test_goal=[0.3], table2_goal=[0.3], late_greedy_goal=[0.3]),
    ])
    direct = pd.concat([
        _rows("ddpg", six, test_goal=DIRECT_DDPG_TEST, table2_goal=[0.7] * 6, late_greedy_goal=[0.9] * 6),
        _rows("mps", [1, 2, 7], test_goal=[0.6, 0.5, 0.99], table2_goal=[0.6, 0.6, 0.6],
              late_greedy_goal=[0.6, 0.6, 0.6]),
        _rows("td3", [0], test_goal=[0.7], table2_goal=[0.7], late_greedy_goal=[0.7]),
    ])
    return staged, direct


def _row(comp, method, stat):
    r = comp[(comp["method"] == method) & (comp["statistic"] == stat)]
    assert len(r) == 1
    return r.iloc[0]


def test_a_clean_sweep_over_six_paired_seeds_separates_either_way(tables):
    comp = profile_comparison(*tables)
    r = _row(comp, "ddpg", "test_goal")
    assert (r.paired_seeds, r.seed_ids) == (6, "0 1 2 3 4 5")
    assert r.staged_mean == pytest.approx(np.mean(STAGED_DDPG_TEST))
    assert r.direct_mean == pytest.approx(np.mean(DIRECT_DDPG_TEST))
    assert r.difference_points == pytest.approx(115 / 6)
    assert r.sd_difference_points == pytest.approx(np.std([20, 17, 20, 19, 18, 21], ddof=1))
    assert (r.p_staged_better, r.p_low, r.p_high, r.separable) == (1.0, 1.0, 1.0, True)
    assert r.verdict == "staged DDPG beats direct DDPG"
    lost = _row(comp, "ddpg", "table2_goal")
    assert (lost.p_staged_better, lost.separable, lost.difference_points) == (0.0, True, pytest.approx(-20))
    assert lost.verdict == "direct DDPG beats staged DDPG"
    tie = _row(comp, "ddpg", "late_greedy_goal")
    assert (tie.p_staged_better, tie.separable) == (0.5, False)
    assert tie.verdict.startswith("not separable with 6 seeds")


def test_two_paired_seeds_pair_by_seed_and_do_not_separate(tables):
    r = _row(profile_comparison(*tables), "mps", "test_goal")
    assert (r.staged_seeds, r.direct_seeds, r.paired_seeds, r.seed_ids) == (3, 3, 2, "1 2")
    assert r.difference_points == pytest.approx(20.0)  # seeds 1 and 2: 0.7-0.6 and 0.8-0.5
    assert (r.p_staged_better, r.separable) == (1.0, False)
    assert r.sd_difference_points == pytest.approx(np.std([10, 30], ddof=1))
    assert r.detectable_points == pytest.approx(163, abs=1)  # paired t-test, 1 degree of freedom
    assert r.verdict == "not separable with 2 seeds (smallest detectable difference: over 100 points)"
    late = _row(profile_comparison(*tables), "mps", "late_greedy_goal")  # seed 1 has no staged score
    assert (late.paired_seeds, late.seed_ids) == (1, "2")
    assert late.verdict == "not separable with 1 seed (smallest detectable difference: none from one seed)"


def test_a_learner_on_one_side_only_is_listed_with_nan(tables):
    comp = profile_comparison(*tables)
    assert list(dict.fromkeys(comp["method"])) == ["mps", "ddpg", "qlearning", "td3"]
    for method, side in (("qlearning", "staged"), ("td3", "direct")):
        rows = comp[comp["method"] == method]
        assert list(rows["statistic"]) == ["test_goal", "table2_goal", "late_greedy_goal"]  # those both tables have
        assert (rows["paired_seeds"] == 0).all()
        assert rows[["staged_mean", "direct_mean", "difference_points", "p_staged_better"]].isna().all().all()
        assert (rows["verdict"] == f"only {side} runs: no comparison").all()


def test_a_statistic_one_table_lacks_is_left_out(tables):
    staged, direct = tables
    comp = profile_comparison(staged, direct.drop(columns="late_greedy_goal"))
    assert set(comp["statistic"]) == {"test_goal", "table2_goal"}


def test_markdown_has_a_row_per_comparison_and_the_provenance(tables):
    comp = profile_comparison(*tables)
    text = profile_comparison_markdown(comp, "Produced by a test.")
    rows = [line for line in text.splitlines() if line.startswith("| ") and not line.startswith("| learner")]
    assert len(rows) == len(comp) == 12
    assert "| DDPG | Test-stage goal (mean over every test epoch, learning) | 6 / 6 | 6 (0 1 2 3 4 5) | 80.0 | " \
           "60.8 | +19.2 | 1.00 [1.00, 1.00] | staged DDPG beats direct DDPG |" in rows
    assert text.rstrip().endswith("Produced by a test.")
