"""hmp.analysis.comparisons and comparison_report on hand-made run directories: the four scores of a run
(the late-test greedy goal from a synthetic ``greedy_evals.csv``, left out where a run has none), the
verdicts and power statements, the files `hmp table` writes, and bad ``--variant`` input."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from cli_helpers import one_error_line
from typer.testing import CliRunner

from hmp.analysis import stats
from hmp.analysis.comparison_report import load_variants, parse_variants, write_comparisons
from hmp.analysis.comparisons import (aggregates, comparisons, comparisons_markdown, late_greedy_goal, run_scores,
                                      verdict)
from hmp.analysis.table import NoRunsError
from hmp.cli import app

SUBTASKS = ("lane_change", "left_turn", "u_turn")


def fake_run(root, method, seed, test_goals, eval_goals, greedy=None, test_epochs=None):
    """A run directory (config.json) and its metrics rows; ``greedy``: {test_epochs_done: [goal, ...]}
    written as greedy_evals.csv with the columns of the greedy checkpoint evaluations."""
    d = root / method / f"seed{seed}"
    d.mkdir(parents=True)
    stages = [{"name": "test", "epochs": test_epochs or len(test_goals), "learn": True},
              {"name": "eval", "epochs": len(eval_goals), "learn": False}]
    (d / "config.json").write_text(json.dumps({"method": method, "seed": seed, "profile": {"stages": stages},
                                               "code_version": "test"}))
    if greedy is not None:
        rows = []
        for done, goals in greedy.items():
            for i, g in enumerate(goals):
                row = {"after_epoch": done - 1, "test_epochs_done": done, "episode": i, "seed": 10_000 + i,
                       "return": 100.0 * g, "steps": 400, "collision": 1 - g, "goal": g, "timeout": 0,
                       "mean_speed_mps": 4.5}
                row.update({f"{n}_{k}": 1 for n in SUBTASKS for k in ("present", "moved", "passed")})
                rows.append(row)
        pd.DataFrame(rows).to_csv(d / "greedy_evals.csv", index=False)
    m = pd.DataFrame({"stage": ["test"] * len(test_goals) + ["eval"] * len(eval_goals),
                      "stage_epoch": [*range(len(test_goals)), *range(len(eval_goals))],
                      "goal": [*test_goals, *eval_goals]})
    m.to_csv(d / "metrics.csv", index=False)
    return d, m.assign(method=method, seed=seed)


def test_late_greedy_goal_is_the_mean_over_the_checkpoints_of_the_last_500_test_epochs(tmp_path):
    greedy = {k: [0, 0] for k in range(100, 600, 100)} | {600: [1, 0], 700: [1, 1], 800: [0, 1], 900: [1, 1],
                                                        1000: [1, 0]}
    run, _ = fake_run(tmp_path, "mps", 0, [1] * 10, [1] * 5, greedy, test_epochs=1000)
    assert late_greedy_goal(run) == pytest.approx(7 / 10)  # checkpoints 600-1000 (test_epochs_done > 500)
    short, _ = fake_run(tmp_path, "ddpg", 0, [1] * 10, [1], {100: [1], 300: [0], 600: [1]}, test_epochs=600)
    assert late_greedy_goal(short) == pytest.approx(0.5)  # T = 600: > 100, so 300 and 600
    none, _ = fake_run(tmp_path, "ddpg", 1, [1] * 10, [1])
    assert np.isnan(late_greedy_goal(none))
    early, _ = fake_run(tmp_path, "ddpg", 2, [1] * 10, [1], {100: [1]}, test_epochs=1000)
    with pytest.raises(ValueError, match="no checkpoint after test epoch 500"):
        late_greedy_goal(early)


def _sweep(tmp_path, greedy_for=("ddpg", "mps")):
    """4 seeds each (the fewest a clean sweep separates, 2 / C(8, 4) < 5%): DDPG's test-stage goal above
    every MP run's, Table II goals that overlap."""
    runs, frames = [], []
    spec = {"mps": ([0.60, 0.62, 0.61, 0.61], [0.7, 0.9, 0.5, 0.7]), "ddpg": ([0.80, 0.82, 0.81, 0.81], [0.8, 0.6, 0.7, 0.7])}
    for method, (test, ev) in spec.items():
        for seed in range(4):
            goals = [1] * int(100 * test[seed]) + [0] * (100 - int(100 * test[seed]))
            evals = [1] * int(10 * ev[seed]) + [0] * (10 - int(10 * ev[seed]))
            greedy = {k: [1, 0] for k in range(100, 1100, 100)} if method in greedy_for else None
            d, m = fake_run(tmp_path, method, seed, goals, evals, greedy, test_epochs=1000)
            runs.append(d)
            frames.append(m)
    return runs, pd.concat(frames, ignore_index=True)


def test_scores_aggregates_and_verdicts(tmp_path):
    runs, metrics = _sweep(tmp_path)
    s = run_scores(runs, metrics)
    mps = s[s.method == "mps"].sort_values("seed")
    assert mps["test_goal"].tolist() == pytest.approx([0.60, 0.62, 0.61, 0.61])
    assert mps["table2_goal"].tolist() == pytest.approx([0.7, 0.9, 0.5, 0.7])
    assert mps["test_first100_goal"].tolist() == pytest.approx([0.60, 0.62, 0.61, 0.61])
    assert (s["late_greedy_goal"] == 0.5).all()
    agg = aggregates(s)
    row = agg[(agg.statistic == "table2_goal") & (agg.method == "mps")].iloc[0]
    assert row["mean"] == pytest.approx(0.7) and row["iqm"] == pytest.approx(0.7)  # IQM: the middle 0.7, 0.7
    assert row["sd"] == pytest.approx(np.std([0.7, 0.9, 0.5, 0.7], ddof=1))
    comp = comparisons(s)
    test = comp[comp.statistic == "test_goal"].iloc[0]
    assert test["p_improvement"] == 0.0 and test["separable"] and verdict(test) == "DDPG beats MPs"
    assert test["difference_points"] == pytest.approx(-20.0)
    t2 = comp[comp.statistic == "table2_goal"].iloc[0]
    sd = 100 * stats.pooled_sd(np.std([0.7, 0.9, 0.5, 0.7], ddof=1), np.std([0.8, 0.6, 0.7, 0.7], ddof=1), 4, 4)
    assert t2["sd_points"] == pytest.approx(sd) and not t2["separable"]
    assert t2["detectable_points"] == pytest.approx(stats.detectable_difference(sd, 4, 4))
    assert t2["difference_points"] == pytest.approx(0.0, abs=1e-9) and np.isnan(t2["seeds_needed"])  # equal means
    first = comp[comp.statistic == "test_first100_goal"].iloc[0]
    assert first["seeds_needed"] == np.ceil(stats.seeds_needed(-20.0, first["sd_points"]))
    assert verdict(t2) == f"not separable with 4 seeds (smallest detectable difference: {t2['detectable_points']:.0f} points)"


def test_the_markdown_leaves_out_the_late_test_goal_where_runs_have_none(tmp_path):
    runs, metrics = _sweep(tmp_path, greedy_for=())
    s = run_scores(runs, metrics)
    md = comparisons_markdown(aggregates(s), comparisons(s))
    assert "Left out: no run has it (`RUN/greedy_evals.csv`" in md and "DDPG beats MPs" in md
    assert "80% power (two-sided t-test, 5%)" in md
    runs, metrics = _sweep(tmp_path / "half", greedy_for=("ddpg",))
    s = run_scores(runs, metrics)
    md = comparisons_markdown(aggregates(s), comparisons(s))
    assert "Left out for MPs: no run of it has `greedy_evals.csv`." in md


def test_write_comparisons_with_a_variant_column(tmp_path):
    runs, metrics = _sweep(tmp_path / "main")
    vruns, _ = _sweep(tmp_path / "variant")
    variant = [r for r in vruns if r.parent.name == "mps"]
    out = tmp_path / "out"
    out.mkdir()
    md = write_comparisons(runs, metrics, out, "provenance line", {"shared": variant}, {"shared": "MPs, shared"})
    assert md.endswith("provenance line\n") and "| MPs, shared | 4 |" in md
    comp = pd.read_csv(out / "comparisons.csv")
    assert set(comp["method"]) == {"mps", "shared"} and set(comp["baseline"]) == {"ddpg"}
    assert set(pd.read_csv(out / "run_scores.csv")["method"]) == {"mps", "ddpg", "shared"}
    for f in ("fig_profiles.png", "fig_seeds.png"):
        assert (out / f).stat().st_size > 10_000


@pytest.mark.parametrize("spec, text", [("nodir", "give NAME=DIR"), ("=x", "give NAME=DIR"),
                                        ("ddpg=x", "a method's")])
def test_bad_variant_is_one_error_line(tmp_path, spec, text):
    with pytest.raises(ValueError, match=text):
        parse_variants([spec])
    r = CliRunner().invoke(app, ["table", str(tmp_path), "--variant", spec])
    one_error_line(r, "--variant", text)


def test_a_variant_without_finished_runs_is_an_error(tmp_path):
    _sweep(tmp_path / "variant")  # run directories without DONE: unfinished
    with pytest.raises(NoRunsError, match="variant"):
        load_variants({"v": tmp_path / "variant"})


@pytest.mark.long
def test_hmp_table_rebuilds_the_committed_comparisons_and_prints_them(tmp_path):
    """From the committed runs, `hmp table --variant ...` writes comparisons.md as committed (but for the
    provenance's date) and prints the verdicts beneath Table II."""
    from hmp.paths import REPO_ROOT

    results = REPO_ROOT / "experiments" / "results"
    r = CliRunner().invoke(app, ["table", str(results / "runs"), "--out", str(tmp_path), "--variant",
                                 f"mps-shared-critic={results / 'mps-shared-critic' / 'runs'}"])
    assert r.exit_code == 0, r.output[-2000:]
    body = lambda text: [ln for ln in text.splitlines() if not ln.startswith("Produced by")]  # noqa: E731
    assert body((tmp_path / "comparisons.md").read_text()) == body((results / "comparisons.md").read_text())
    assert body((tmp_path / "table2.md").read_text()) == body((results / "table2.md").read_text())
    assert "| MPs | 0.16 [0.00, 0.48] | -6.6 | DDPG beats MPs |" in r.output
    assert "MPs, mps-shared-critic (a variant chosen on test-stage pilots) (5 seeds)" in r.output
