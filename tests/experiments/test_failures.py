"""The failure decomposition and the ceiling gaps (hmp.analysis.failures, .ceiling; issue 40) against
hand-made evaluation epochs."""

import json

import numpy as np
import pandas as pd

from hmp.analysis.ceiling import ceiling_gaps, ceiling_markdown
from hmp.analysis.failures import episode_table, failure_table, failures_markdown
from hmp.analysis.table import per_seed_rates

SUB = ("lane_change", "left_turn", "u_turn")


def _rows(method, seed, cases):
    """cases: (left_turn present, moved, goal, collided_with) per evaluation epoch; the other subtasks absent."""
    rows = []
    for k, (present, moved, goal, hit) in enumerate(cases):
        r = {"method": method, "seed": seed, "stage": "eval", "epoch": 100 + k, "goal": goal, "collision": 1 - goal,
             "collision_kind": "" if goal else ("offroad" if hit == "offroad" else "vehicle"), "timeout": 0,
             "return": 0.0, "mean_speed_mps": 4.0, "steps": 300}
        for n in SUB:
            r[f"{n}_present"] = int(n == "left_turn" and present)
            r[f"{n}_moved"] = int(n == "left_turn" and moved)
            r[f"{n}_passed"] = goal
        rows.append(r)
    return rows


def _run(tmp_path, method, seed, cases, replay=True, speeds=None):
    d = tmp_path / f"{method}{seed}"
    (d / "robustness").mkdir(parents=True)
    (d / "config.json").write_text(json.dumps({"method": method, "seed": seed}))
    if replay:
        pd.DataFrame({"epoch": [100 + k for k in range(len(cases))],
                      "collided_with": ["" if c[2] else c[3] for c in cases]}).to_csv(d / "robustness" / "none.csv",
                                                                                       index=False)
    if speeds is not None:
        (d / "failures").mkdir()
        pd.DataFrame({"epoch": [100 + k for k in range(len(cases))], "left_turn_entry_speed_mps": speeds}).to_csv(
            d / "failures" / "conflict_entry.csv", index=False)
    return d


def test_cells_split_by_moves_and_stays_with_the_vehicle_hit_and_the_entry_speed(tmp_path):
    a = [(1, 1, 0, "left_turn"), (1, 1, 1, ""), (1, 0, 1, ""), (1, 0, 0, "offroad"), (0, 0, 1, "")]
    b = [(1, 1, 0, "left_turn"), (1, 1, 0, "lane_change"), (1, 0, 1, ""), (1, 0, 1, ""), (0, 0, 1, "")]
    m = pd.DataFrame(_rows("ddpg", 0, a) + _rows("ddpg", 1, b))
    runs = [_run(tmp_path, "ddpg", 0, a, speeds=[3.0, 5.0, "", 4.0, ""]), _run(tmp_path, "ddpg", 1, b)]
    ep = episode_table(runs, m)
    assert list(ep[ep["seed"] == 1]["hit"]) == ["left_turn", "lane_change", "", "", ""]
    assert ep[ep["seed"] == 0]["hit"].tolist()[3] == "offroad"
    t = failure_table(ep).set_index(["subtask", "vehicle", "statistic"])
    lt = lambda v, s: t.loc[("left_turn", v, s)]  # noqa: E731
    assert lt("moves", "goal")["mean"] == 0.25  # seed 0: 1 of 2, seed 1: 0 of 2
    assert lt("stays", "goal")["mean"] == 0.75  # seed 0: 1 of 2, seed 1: 2 of 2
    assert lt("moves", "collision")["mean"] == 0.75 and lt("moves", "timeout")["mean"] == 0.0
    assert lt("moves", "hit_left_turn")["mean"] == 0.5  # seed 0: 1 of 2, seed 1: 1 of 2
    assert lt("moves", "hit_lane_change")["mean"] == 0.25
    assert lt("stays", "hit_offroad")["mean"] == 0.25
    # entry speeds only where measured (seed 0), the empty one left out
    assert lt("moves", "entry_speed_mps")["mean"] == 4.0 and lt("moves", "entry_speed_mps")["seeds"] == 1
    assert lt("stays", "entry_speed_mps")["mean"] == 4.0
    assert ("lane_change", "moves", "goal") not in t.index  # never present: no cell
    md = failures_markdown(t.reset_index())
    assert "| left turn, vehicle moves | 25% [0, 50] |" in md


def test_a_run_without_a_replay_has_no_vehicle_shares(tmp_path):
    a = [(1, 1, 0, "left_turn"), (1, 1, 1, "")]
    m = pd.DataFrame(_rows("td3", 0, a))
    ep = episode_table([_run(tmp_path, "td3", 0, a, replay=False)], m)
    assert set(ep["hit"]) == {"unknown"}
    t = failure_table(ep)
    assert not t["statistic"].str.startswith("hit_").any() and "Which vehicle" not in failures_markdown(t)


def test_gaps_to_the_ceilings_are_paired_by_seed():
    per_seed = pd.DataFrame({"method": ["ddpg"] * 3 + ["causal"] * 3 + ["imitation"] * 2 + ["blind"] * 3,
                             "seed": [0, 1, 2, 0, 1, 2, 0, 1, 0, 1, 2],
                             "goal": [0.6, 0.9, 0.8, 1.0, 1.0, 0.97, 0.9, 0.95, 0.5, 0.5, 0.5]})
    t = ceiling_gaps(per_seed).set_index(["learner", "ceiling"])
    assert set(t.index) == {("ddpg", "causal"), ("ddpg", "imitation")}  # blind is not a learner
    assert np.isclose(t.loc[("ddpg", "causal"), "gap_points"], (40 + 10 + 17) / 3)
    im = t.loc[("ddpg", "imitation")]
    assert im["seeds"] == 2 and np.isclose(im["gap_points"], 17.5) and np.isclose(im["learner_goal"], 75.0)
    assert im["gap_low"] <= 17.5 <= im["gap_high"]
    md = ceiling_markdown(t.reset_index())
    assert "| DDPG | 76.7% | 22.3 [" in md and "(2 seeds)" in md


def test_per_seed_rates_feed_the_gaps(tmp_path):
    a = [(1, 1, 0, "left_turn"), (1, 1, 1, "")]
    m = pd.DataFrame(_rows("ddpg", 0, a) + _rows("causal", 0, [(1, 1, 1, ""), (1, 1, 1, "")]))
    t = ceiling_gaps(per_seed_rates(m))
    assert t["gap_points"].tolist() == [50.0]


def test_a_variants_runs_go_by_the_variants_name(tmp_path):
    a = [(1, 1, 0, "left_turn"), (1, 1, 1, "")]
    m = pd.DataFrame(_rows("shared", 0, a))  # load_variants renames a variant's metrics to its name
    run = _run(tmp_path, "mps", 0, a, speeds=[2.0, 4.0])
    ep = episode_table([run], m, {run: "shared"})
    assert ep["hit"].tolist() == ["left_turn", ""] and ep["left_turn_entry_speed_mps"].tolist() == [2.0, 4.0]
    assert set(episode_table([run], m)["hit"]) == {"unknown"}  # without the name the files do not match
