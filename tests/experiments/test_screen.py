"""The learner screen's table (hmp.analysis.screen, issue 41) against hand-made runs: the stage's goal rate,
the movers' share, the probe, and the paired verdicts of the README's rule."""

import json

import numpy as np
import pandas as pd
import pytest

from hmp.analysis.screen import budget_markdown, budget_table, per_seed, screen_markdown, screen_table, write_screen

STAGE = "stage1_lane_change"


def _run(root, variant, seed, goals, moved, probe_goals, wall=(30.0, 30.0), method="ddpg"):
    d = root / variant / "runs" / method / f"seed{seed}"
    d.mkdir(parents=True)
    (d / "config.json").write_text(json.dumps({"method": method, "seed": seed}))
    pd.DataFrame({"epoch": range(len(goals) + 1), "stage": ["other"] + [STAGE] * len(goals),
                  "goal": [1] + list(goals), "lane_change_moved": [0] + list(moved)}).to_csv(d / "metrics.csv", index=False)
    pd.DataFrame({"after_stage": [STAGE] * len(probe_goals) + ["other"], "probe": ["lane_change"] * (len(probe_goals) + 1),
                  "goal": list(probe_goals) + [1]}).to_csv(d / "probes.csv", index=False)
    pd.DataFrame({"epoch": [0, 1], "wall_s": list(wall)}).to_csv(d / "timing.csv", index=False)
    (d / "DONE").write_text("2026-12-22T10:00:00\n")


def test_readings_of_one_run_are_the_stage_the_movers_and_the_probe(tmp_path):
    _run(tmp_path, "ddpg", 0, goals=[1, 0, 1, 1], moved=[1, 1, 0, 0], probe_goals=[1, 0, 0, 0])
    s = per_seed(tmp_path).iloc[0]
    assert (s["goal"], s["goal_moved"], s["probe_goal"]) == (0.75, 0.5, 0.25)  # the "other" rows left out
    assert s["minutes"] == 1.0 and s["machine"] == "not recorded"


def test_a_clean_sweep_passes_a_mixed_one_is_promising_and_a_loss_has_no_gain(tmp_path):
    base = [0.5, 0.6, 0.4, 0.5, 0.7, 0.3]
    for seed, g in enumerate(base):
        n = int(round(g * 10))
        _run(tmp_path, "ddpg", seed, [1] * n + [0] * (10 - n), [0] * 10, [1])
        for variant, shift in (("sweep", 2), ("mixed", 3 if seed < 4 else -1), ("worse", -1)):
            m = n + shift
            _run(tmp_path, variant, seed, [1] * m + [0] * (10 - m), [0] * 10, [1])
    t = screen_table(per_seed(tmp_path)).set_index("variant")
    assert list(t.index) == ["ddpg", "mixed", "sweep", "worse"]
    assert t.loc["sweep", "p_improvement"] == 1.0 and t.loc["sweep", "verdict"] == "passes"
    assert t.loc["sweep", "gain"] == pytest.approx(0.2)
    assert t.loc["mixed", "p_improvement"] == pytest.approx(4 / 6) and t.loc["mixed", "p_low"] < 0.5
    assert t.loc["mixed", "verdict"] == "promising"
    assert t.loc["worse", "p_improvement"] == 0.0 and t.loc["worse", "verdict"] == "no gain"
    md = screen_markdown(t.reset_index())
    assert "| sweep | 6 | " in md and "+20.0 pts | 1.00 [1.00, 1.00] on 6 | passes |" in md


def test_pairs_only_the_seeds_both_have_and_refuses_without_the_baseline(tmp_path):
    for seed in range(3):
        _run(tmp_path, "ddpg", seed, [0, 1], [0, 0], [0])
    _run(tmp_path, "nstep5", 1, [1, 1], [0, 0], [1])
    (tmp_path / "utd1" / "runs" / "ddpg" / "seed0").mkdir(parents=True)  # started, nothing finished: left out
    t = screen_table(per_seed(tmp_path)).set_index("variant")
    assert t.loc["nstep5", "paired_seeds"] == 1 and t.loc["nstep5", "gain"] == 0.5
    assert np.isnan(t.loc["ddpg", "gain"])
    with pytest.raises(ValueError, match="baseline 'td3'"):
        screen_table(per_seed(tmp_path), baseline="td3")
    write_screen(tmp_path)
    assert (tmp_path / "screen.md").read_text().startswith("## Learner screen")
    assert len(pd.read_csv(tmp_path / "screen_seeds.csv")) == 4


def test_budget_reads_the_test_stage_in_blocks_and_the_change_per_seed(tmp_path):
    for seed, (first, last) in enumerate([(0.5, 0.7), (0.6, 0.7)]):
        d = tmp_path / "ddpg" / f"seed{seed}"
        d.mkdir(parents=True)
        (d / "config.json").write_text("{}")
        (d / "DONE").write_text("x")
        goals = [1] * int(first * 10) + [0] * (10 - int(first * 10)) + [1] * int(last * 10) + [0] * (10 - int(last * 10))
        pd.DataFrame({"stage": ["stage0"] * 3 + ["test"] * 20, "stage_epoch": list(range(3)) + list(range(20)),
                      "goal": [0] * 3 + goals}).to_csv(d / "metrics.csv", index=False)
    t = budget_table(tmp_path, block=10).iloc[0]
    assert (t["seeds"], t["block_0"], t["block_10"]) == (2, pytest.approx(0.55), pytest.approx(0.7))
    assert t["last_minus_first"] == pytest.approx(0.15)  # +0.2 and +0.1
    assert t["last_minus_first_low"] == pytest.approx(0.1) and t["last_minus_first_high"] == pytest.approx(0.2)
    md = budget_markdown(budget_table(tmp_path, block=10), block=10)
    assert "| epochs 0-9 | epochs 10-19 |" in md and "| ddpg | 2 | 55.0% | 70.0% | +15.0 pts [+10.0, +20.0] |" in md


def _direct_run(runs, method, seed, goals, lane_moved, turn_moved, probes):
    d = runs / method / f"seed{seed}"
    d.mkdir(parents=True)
    (d / "config.json").write_text(json.dumps({"method": method, "seed": seed}))
    n = len(goals)
    pd.DataFrame({"epoch": range(n + 1), "stage": ["test"] * n + ["eval"], "goal": list(goals) + [1],
                  "lane_change_moved": list(lane_moved) + [1], "left_turn_moved": list(turn_moved) + [1]}
                 ).to_csv(d / "metrics.csv", index=False)
    pd.DataFrame({"after_stage": ["test"] * len(probes), "probe": [p for p, _ in probes],
                  "goal": [g for _, g in probes]}).to_csv(d / "probes.csv", index=False)
    pd.DataFrame({"epoch": [0], "wall_s": [60.0]}).to_csv(d / "timing.csv", index=False)
    (d / "DONE").write_text("x")


def test_the_direct_stage_reads_the_test_stage_any_mover_and_every_probe_against_the_direct_baseline(tmp_path):
    from hmp.analysis.screen import write_direct

    baseline, root = tmp_path / "direct" / "runs", tmp_path / "screen" / "direct"
    for seed in range(2):
        _direct_run(baseline, "ddpg", seed, [1, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0],
                    [("empty", 1), ("lane_change", 0)])
        _direct_run(baseline, "td3", seed, [1, 1, 1, 1], [0] * 4, [0] * 4, [])  # another method: not the baseline
        _direct_run(root / "nstep5" / "runs", "ddpg", seed, [1, 1, 0, 0], [1, 0, 0, 0], [0, 1, 0, 1],
                    [("empty", 1), ("lane_change", 1), ("left_turn", 0), ("u_turn", 1)])
    t = write_direct(root, baseline).set_index("variant")
    assert list(t.index) == ["ddpg", "nstep5"] and t.loc["ddpg", "seeds"] == 2  # td3's runs left out
    assert t.loc["ddpg", "goal"] == 0.25 and t.loc["nstep5", "goal"] == 0.5  # the eval row is not read
    assert t.loc["ddpg", "goal_moved"] == 0.5  # epochs 0 and 1: a vehicle of either subtask moved
    assert t.loc["nstep5", "goal_moved"] == pytest.approx(2 / 3)
    assert t.loc["ddpg", "probe_goal"] == 0.5 and t.loc["nstep5", "probe_goal"] == 0.75  # every probe task
    assert t.loc["nstep5", "gain"] == 0.25 and t.loc["nstep5", "verdict"] == "passes"  # 2 wins of 2
    md = (root / "direct.md").read_text()
    assert md.startswith("## Learner screen, the direct stage") and "| test-stage goal |" in md
    assert len(pd.read_csv(root / "direct_seeds.csv")) == 4


def test_a_combination_is_judged_against_the_baseline_and_against_each_part_alone(tmp_path):
    """Hand-made goals (10 epochs a run): the combination beats ddpg on every seed (passes), beats ``a`` on
    4 seeds of 6 (``b`` adds on top of ``a``), and loses to ``b`` on every seed (``a`` does not add)."""
    from hmp.analysis.screen import combination_table, write_combination

    goals = {"ddpg": [3, 3, 3, 3, 3, 3], "a": [5, 5, 5, 5, 7, 7], "b": [8, 8, 8, 8, 8, 8], "a-b": [6, 6, 6, 6, 6, 6]}
    for variant, per_seed_goals in goals.items():
        for seed, n in enumerate(per_seed_goals):
            _run(tmp_path, variant, seed, [1] * n + [0] * (10 - n), [0] * 10, [1])
    t = combination_table(per_seed(tmp_path), "a-b", ("a", "b")).set_index("against")
    assert list(t.index) == ["ddpg", "a", "b"] and list(t["adds"]) == ["a-b", "b", "a"]
    assert t.loc["ddpg", "verdict"] == "passes" and t.loc["ddpg", "gain"] == pytest.approx(0.3)
    assert t.loc["a", "p_improvement"] == pytest.approx(4 / 6) and t.loc["a", "verdict"] == "adds"
    assert t.loc["a", "gain"] == pytest.approx((4 * 0.1 - 2 * 0.1) / 6)
    assert (t.loc["a", "goal"], t.loc["a", "against_goal"]) == (pytest.approx(0.6), pytest.approx(34 / 60))
    assert t.loc["b", "p_improvement"] == 0.0 and t.loc["b", "verdict"] == "does not add"
    write_combination(tmp_path, "a-b", ("a", "b"))
    md = (tmp_path / "combination_a-b.md").read_text()  # one file per combination, named for it
    assert "| b | a on top of b | 6 | 60.0% | 80.0% | -20.0 pts | 0.00 [0.00, 0.00] | does not add |" in md


def test_the_failure_decomposition_splits_each_seed_by_the_mover_then_averages_seeds(tmp_path):
    """Hand-made outcomes: seed 0 moved 2 of 4 epochs (1 goal, 1 collision), stayed 2 (1 goal, 1 time-out);
    seed 1 moved 1 of 4 (a collision), stayed 3 (all goals). Rates per seed, then the mean over seeds."""
    from hmp.analysis.screen import failure_markdown, failure_table

    for seed, (moved, goal, coll, tout) in enumerate([([1, 1, 0, 0], [1, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 1]),
                                                       ([1, 0, 0, 0], [0, 1, 1, 1], [1, 0, 0, 0], [0, 0, 0, 0])]):
        _run(tmp_path, "ddpg", seed, goal, moved, [1])
        path = tmp_path / "ddpg" / "runs" / "ddpg" / f"seed{seed}" / "metrics.csv"
        m = pd.read_csv(path)
        m["collision"], m["timeout"] = [0] + coll, [0] + tout
        m.to_csv(path, index=False)
    r = failure_table(tmp_path).iloc[0]
    assert r["seeds"] == 2 and r["moved_share"] == pytest.approx((0.5 + 0.25) / 2)
    assert (r["moved_goal"], r["moved_collision"]) == (pytest.approx(0.25), pytest.approx(0.75))  # (0.5 + 0) / 2
    assert (r["stayed_goal"], r["stayed_timeout"], r["stayed_collision"]) == (pytest.approx(0.75), pytest.approx(0.25), 0.0)
    assert "| ddpg | 2 | 37.5% | 25.0% | 75.0% | 0.0% | 75.0% | 0.0% | 25.0% |" in failure_markdown(failure_table(tmp_path))


def _screen_script():
    import importlib.util

    from hmp.paths import REPO_ROOT

    spec = importlib.util.spec_from_file_location("learner_screen", REPO_ROOT / "experiments" / "learner_screen.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_registered_variant_loads_and_runs_the_method_its_file_names(tmp_path):
    from hmp.experiments import load_profile

    ls = _screen_script()
    variants = sorted(p.stem for p in (ls.HERE / "learner_screen").glob("*.yaml"))
    assert {"layernorm", "sac", "direct-sac", "direct-utd1"} <= set(variants)
    for v in ["ddpg", "direct-ddpg", *variants]:
        profile = load_profile(ls.profile_of(v))
        method = ls.methods_of(v)
        assert method == ("sac" if v.endswith("sac") else "ddpg"), v
        assert method in profile.methods, v  # `--methods` names one the profile has
    assert ls.out_of("direct-sac") == ls.ROOT / "direct" / "sac" and ls.out_of("sac") == ls.ROOT / "sac"
    with pytest.raises(SystemExit, match="no profile"):
        ls.profile_of("nonesuch")
    # a variant of another learner is read from its own method's runs, paired with the baseline's seeds
    for seed in range(2):
        _run(tmp_path, "ddpg", seed, [1, 0], [1, 1], [1])
        _run(tmp_path, "sac", seed, [1, 1], [1, 1], [1], method="sac")
    seeds = per_seed(tmp_path)
    assert sorted(seeds.loc[seeds["variant"] == "sac", "goal"]) == [1.0, 1.0]


def test_the_longer_budget_compares_the_last_block_with_the_one_at_epoch_800(tmp_path):
    from hmp.analysis.screen import budget_beyond, write_budget_beyond

    def run(seed, rates):  # one rate per 200-epoch block of a 1200-epoch test stage
        d = tmp_path / "runs" / "ddpg" / f"seed{seed}"
        d.mkdir(parents=True)
        goals = np.concatenate([np.r_[np.ones(int(200 * r)), np.zeros(200 - int(200 * r))] for r in rates])
        pd.DataFrame({"epoch": range(len(goals)), "stage": "test", "stage_epoch": range(len(goals)),
                      "goal": goals}).to_csv(d / "metrics.csv", index=False)
        (d / "config.json").write_text(json.dumps({"method": "ddpg", "seed": seed}))
        (d / "DONE").write_text("done\n")

    run(0, [0.5, 0.6, 0.7, 0.7, 0.8, 0.9])  # block 4 (epochs 800-999) 0.8, last 0.9: +0.10
    run(1, [0.5, 0.6, 0.7, 0.7, 0.7, 0.8])  # +0.10
    run(2, [0.5, 0.6, 0.7, 0.7, 0.6, 0.75])  # +0.15
    t = budget_beyond(tmp_path / "runs", reference_epoch=800).iloc[0]
    assert t["seeds"] == 3 and t["last_minus_reference"] == pytest.approx((0.10 + 0.10 + 0.15) / 3)
    assert t["block_800"] == pytest.approx(0.7) and t["verdict"] == "still improves"  # every seed gains
    run(3, [0.5, 0.6, 0.7, 0.7, 0.9, 0.61])  # -0.29: the interval now holds 0
    assert budget_beyond(tmp_path / "runs", reference_epoch=800).iloc[0]["verdict"] == "plateaued"
    with pytest.raises(ValueError, match="ends before epoch 1400"):
        budget_beyond(tmp_path / "runs", reference_epoch=1400)
    write_budget_beyond(tmp_path / "runs", tmp_path)
    text = (tmp_path / "budget3000.md").read_text()
    assert "| ddpg | 4 | 50.0% | 60.0% | 70.0% | 70.0% | 75.0% | 76.5% | +1.5 pts" in text and "plateaued" in text
