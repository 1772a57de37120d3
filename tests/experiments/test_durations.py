"""The duration arithmetic of hmp.analysis.durations against hand-made run directories."""

import json

import pandas as pd
import pytest

from hmp.analysis.durations import durations_markdown, run_durations, sweep_estimate


def fake_run(root, method, seed, wall_s, steps):
    d = root / method / f"seed{seed}"
    d.mkdir(parents=True)
    (d / "config.json").write_text(json.dumps({"method": method, "seed": seed}))
    pd.DataFrame({"epoch": range(len(wall_s)), "wall_s": wall_s}).to_csv(d / "timing.csv", index=False)
    pd.DataFrame({"epoch": range(len(steps)), "steps": steps}).to_csv(d / "metrics.csv", index=False)
    return d


def test_run_durations_and_sweep_estimate(tmp_path):
    runs = [fake_run(tmp_path, "mps", 0, [600.0, 600.0], [300, 300]),      # 20 min, 2 ms per step
            fake_run(tmp_path, "mps", 1, [900.0, 900.0], [300, 300]),      # 30 min
            fake_run(tmp_path, "ddpg", 0, [300.0, 300.0, 600.0], [100, 100, 100])]  # 20 min
    d = run_durations(runs)
    row = d[(d.method == "mps") & (d.seed == 0)].iloc[0]
    assert row.wall_min == 20.0 and row.env_steps == 600 and row.ms_per_step == pytest.approx(2000.0)
    est = sweep_estimate(d, seeds=5, jobs=2)
    assert est["per_method_min"] == {"ddpg": 20.0, "mps": 25.0}
    assert est["per_seed_min"] == 45.0 and est["run_min"] == 225.0 and est["sweep_min"] == 112.5
    md = durations_markdown(d)
    assert "20.0 (ddpg) + 25.0 (mps) = 45.0" in md and "112 minutes" in md and "1.88 hours" in md


def test_probe_time_counts_in_the_run_and_its_share_is_shown(tmp_path):
    run = fake_run(tmp_path, "ddpg", 0, [540.0], [300])  # 9 min of epochs, 300 steps
    pd.DataFrame({"after_epoch": [0], "after_stage": ["stage0_empty"], "episodes": [200], "wall_s": [60.0]}).to_csv(
        run / "probe_timing.csv", index=False)
    row = run_durations([run]).iloc[0]
    assert row.wall_min == 10.0 and row.probe_min == 1.0 and row.probe_share == pytest.approx(0.1)
    assert row.ms_per_step == pytest.approx(1800.0)  # epochs only
    assert ("| ddpg seed 0 | 1 | 10.0 min | 300 | 1800.00 | 1.0 min | 10.0% | 0.0 min | 0.0% | not recorded |"
            in durations_markdown(run_durations([run])))


def test_each_run_names_the_machine_it_recorded(tmp_path):
    run = fake_run(tmp_path, "ddpg", 0, [60.0], [30])
    cfg = json.loads((run / "config.json").read_text())
    cfg["numerics"] = {"cpu": {"model_name": "AMD EPYC"}, "torch_cpu_capability": "AVX2"}
    (run / "config.json").write_text(json.dumps(cfg))
    assert run_durations([run]).iloc[0].machine == "AMD EPYC, AVX2"


def test_probe_time_over_all_runs_is_summed(tmp_path):
    a = fake_run(tmp_path, "ddpg", 0, [540.0], [300])
    b = fake_run(tmp_path, "qlearning", 0, [240.0], [300])
    for run, probe_s in ((a, 60.0), (b, 60.0)):
        pd.DataFrame({"after_epoch": [0], "after_stage": ["stage0_empty"], "episodes": [200],
                      "wall_s": [probe_s]}).to_csv(run / "probe_timing.csv", index=False)
    md = durations_markdown(run_durations([a, b]))  # 10 + 5 run-minutes, 2 of them probes
    assert "Probes over all 2 runs: 2.0 of 15 run-minutes (13.3%); by method: ddpg 10.0%, qlearning 20.0%." in md


def test_greedy_evaluation_time_counts_in_the_run_and_its_share_is_shown_beside_the_probes(tmp_path):
    a = fake_run(tmp_path, "ddpg", 0, [480.0], [300])  # 8 min of epochs, 1 of probes, 1 of greedy evaluations
    b = fake_run(tmp_path, "mps", 0, [1080.0], [600])  # 18 min of epochs, 2 of greedy evaluations, no probes
    pd.DataFrame({"after_epoch": [0], "after_stage": ["stage0_empty"], "episodes": [200], "wall_s": [60.0]}).to_csv(
        a / "probe_timing.csv", index=False)
    for run, wall_s in ((a, [30.0, 30.0]), (b, [60.0, 60.0])):
        pd.DataFrame({"after_epoch": [1699, 1799], "test_epochs_done": [100, 200], "episodes": [40, 40],
                      "wall_s": wall_s}).to_csv(run / "greedy_eval_timing.csv", index=False)
    d = run_durations([a, b])
    row = d[d.method == "ddpg"].iloc[0]
    assert row.wall_min == 10.0 and row.greedy_min == 1.0 and row.greedy_share == pytest.approx(0.1)
    assert row.probe_share == pytest.approx(0.1) and row.ms_per_step == pytest.approx(1600.0)  # epochs only
    md = durations_markdown(d)
    assert "| ddpg seed 0 | 1 | 10.0 min | 300 | 1600.00 | 1.0 min | 10.0% | 1.0 min | 10.0% | not recorded |" in md
    assert "| mps seed 0 | 1 | 20.0 min | 600 | 1800.00 | 0.0 min | 0.0% | 2.0 min | 10.0% | not recorded |" in md
    assert "Probes over all 2 runs: 1.0 of 30 run-minutes (3.3%); by method: ddpg 10.0%." in md
    assert ("Greedy checkpoint evaluations over all 2 runs: 3.0 of 30 run-minutes (10.0%); by method: ddpg 10.0%, "
            "mps 10.0%.") in md


def test_the_evaluation_epochs_wall_time_is_reported_per_method(tmp_path):
    """A greedy checkpoint-evaluation episode costs an evaluation epoch: their mean wall time per method."""
    runs = []
    for seed, eval_s in ((0, [0.1, 0.3]), (1, [0.4, 0.4])):
        run = fake_run(tmp_path, "ddpg", seed, [5.0, 5.0, *eval_s], [300] * 4)
        pd.DataFrame({"epoch": range(4), "stage": ["test", "test", "eval", "eval"], "steps": [300] * 4}).to_csv(
            run / "metrics.csv", index=False)
        cfg = json.loads((run / "config.json").read_text())
        cfg["profile"] = {"stages": [{"name": "test", "learn": True}, {"name": "eval", "learn": False}]}
        (run / "config.json").write_text(json.dumps(cfg))
        runs.append(run)
    bare = fake_run(tmp_path, "mps", 0, [5.0], [300])  # no profile, no stage column: not known
    d = run_durations([*runs, bare])
    assert d[d.method == "ddpg"].sort_values("seed")["eval_epoch_s"].tolist() == pytest.approx([0.2, 0.4])
    assert d[d.method == "mps"]["eval_epoch_s"].isna().all()
    assert "wall seconds each, mean (range over runs): ddpg 0.300 (0.200-0.400)." in durations_markdown(d)


def test_the_imitation_fit_counts_in_its_run_and_is_named(tmp_path):
    run = fake_run(tmp_path, "imitation", 0, [60.0], [300])  # 1 min of evaluation epochs
    (run / "imitation").mkdir()
    (run / "imitation" / "fit.json").write_text(json.dumps({"rounds": [{"wall_s": 120.0}, {"wall_s": 240.0}]}))
    row = run_durations([run]).iloc[0]
    assert row.fit_min == 6.0 and row.wall_min == 7.0 and row.ms_per_step == pytest.approx(200.0)
    assert "The imitation bound's DAgger fits" in durations_markdown(run_durations([run]))
