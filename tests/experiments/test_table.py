"""Table II arithmetic (hmp.analysis.table) against hand-made evaluation epochs."""

import numpy as np
import pandas as pd

from hmp.analysis.table import per_seed_rates, table2, to_markdown


def epochs(method, seed, goals, speeds, steps, lane_present, lane_passed, returns=None):
    n = len(goals)
    return pd.DataFrame({
        "method": method, "seed": seed, "stage": "eval", "goal": goals, "collision": [1 - g for g in goals],
        "return": returns if returns is not None else [0.0] * n,
        "timeout": [0] * n, "mean_speed_mps": speeds, "steps": steps,
        "lane_change_present": lane_present, "lane_change_passed": lane_passed,
        "left_turn_present": [0] * n, "left_turn_passed": goals, "u_turn_present": [0] * n, "u_turn_passed": goals})


def test_rates_speed_and_goal_steps_per_seed_then_over_seeds():
    m = pd.concat([
        epochs("ddpg", 0, [1, 1, 0, 1], [5.0, 4.0, 3.0, 4.0], [300, 340, 90, 320], [1, 1, 1, 0], [1, 1, 0, 1],
               [150.0, 160.0, -90.0, 140.0]),
        epochs("ddpg", 1, [1, 0, 0, 0], [2.0, 2.0, 2.0, 2.0], [600, 80, 70, 60], [0, 0, 0, 0], [1, 0, 0, 0],
               [100.0, -100.0, -100.0, -100.0]),
        epochs("privileged", 0, [1, 1], [4.0, 4.0], [400, 400], [1, 0], [1, 1], [220.0, 230.0]),
        pd.DataFrame({"stage": ["test"], "method": ["ddpg"], "seed": [0]}),  # not an evaluation epoch
    ], ignore_index=True)
    rates = per_seed_rates(m)
    assert rates.set_index("method").loc["privileged", "return"] == 225.0
    r = rates[rates["method"] == "ddpg"].set_index("seed")
    assert r.loc[0, "goal"] == 0.75 and r.loc[1, "goal"] == 0.25 and r.loc[0, "collision"] == 0.25
    assert r.loc[0, "lane_change_given_present"] == 2 / 3 and np.isnan(r.loc[1, "lane_change_given_present"])
    assert r.loc[0, "mean_speed_mps"] == 4.0 and r.loc[0, "goal_steps"] == 320.0  # (300 + 340 + 320) / 3
    assert r.loc[1, "goal_steps"] == 600.0
    assert r.loc[0, "return"] == 90.0 and r.loc[1, "return"] == -50.0  # (150 + 160 - 90 + 140) / 4, ...
    full = table2(m)
    t = full[full["method"] == "ddpg"].set_index("row")
    assert t.loc["return", "mean"] == 20.0 and np.isnan(t.loc["return", "paper"])
    assert t.loc["goal", "mean"] == 0.5 and t.loc["goal", "seeds"] == 2
    assert t.loc["goal", "ci_low"] >= 0.25 and t.loc["goal", "ci_high"] <= 0.75
    assert t.loc["mean_speed_mps", "mean"] == 3.0 and t.loc["goal_steps", "mean"] == 460.0
    assert t.loc["goal", "paper"] == 0.28
    md = to_markdown(full)
    assert "| Goal | 50% [" in md and "(paper 28%)" in md
    assert "| Mean return (eqs. 9-13) | 20.0 [" in md and "| 225.0 [225.0, 225.0] |" in md
    assert "Privileged yielding (reference) (1 seed)" in md.splitlines()[2]  # reference column last
    assert md.splitlines()[2].index("DDPG") < md.splitlines()[2].index("Privileged")
    assert "| Mean speed (m/s) | 3.00 [" in md and "| Steps to the goal (0.1 s), goal episodes | 460 [" in md
    assert "Goal per seed" not in md
    md = to_markdown(full, per_seed=rates)
    assert "| Goal per seed (seed: rate) | 0: 75%, 1: 25% | 0: 100% |" in md


def test_seeds_label_counts_one_seed_and_many():
    from hmp.analysis.table import seeds_label

    assert (seeds_label(1), seeds_label(3)) == ("1 seed", "3 seeds")
