"""Executors: the local pool and Ray give the same results for the same seeds; a failure is reported,
not fatal; the CLI runs the whole protocol end to end and writes the table and figures."""

import subprocess
import sys

import pandas as pd
import pytest

from hmp.experiments import load_profile
from hmp.experiments.executors import RunSpec, plan, run_pool, run_ray, start_ray


@pytest.fixture(scope="module")
def tiny():
    return load_profile("tiny")


def _metrics(spec):
    return pd.read_csv(f"{spec.run_dir}/metrics.csv")


@pytest.mark.long
def test_pool_and_ray_give_the_same_results(tmp_path, monkeypatch):
    ray = pytest.importorskip("ray", reason="Ray is the optional [ray] extra; `make test` installs it")
    short = load_profile("tiny", ["max_steps=60"])  # the executors are the question, not the episodes (issue 42)
    pool_specs = plan(short, tmp_path / "pool", ["qlearning"], [0, 1])
    ray_specs = plan(short, tmp_path / "ray", ["qlearning"], [0, 1])
    assert all(r.ok for r in run_pool(pool_specs, short, jobs=2))
    monkeypatch.delenv("RAY_worker_niceness", raising=False)
    start_ray(num_cpus=2)
    try:
        # a local instance's workers run at the driver's priority, not Ray's 15 (beside the other xdist worker
        # this test took 60-95 s at 15, 8 s idle)
        niceness = lambda: __import__("os").nice(0)  # noqa: E731 (a lambda travels by value, not by module)
        assert ray.get(ray.remote(niceness).remote()) == niceness()
        assert "RAY_worker_niceness" not in __import__("os").environ  # the driver's environment is as it was
        assert all(r.ok for r in run_ray(ray_specs, short, num_cpus=2))  # joins the running instance
    finally:
        ray.shutdown()
    for a, b in zip(pool_specs, ray_specs):
        pd.testing.assert_frame_equal(_metrics(a), _metrics(b))
    assert not _metrics(pool_specs[0]).equals(_metrics(pool_specs[1]))  # the seeds really differ


def test_a_failed_run_does_not_sink_the_sweep(tmp_path, tiny):
    good = plan(tiny, tmp_path, ["qlearning"], [0])[0]
    bad = RunSpec("no_such_method", 0, str(tmp_path / "bad"))
    results = {r.spec.method: r for r in run_pool([bad, good], tiny, jobs=2)}
    assert results["qlearning"].ok
    assert not results["no_such_method"].ok and "unknown method" in results["no_such_method"].error


@pytest.mark.long
def test_with_resume_a_finished_run_is_kept_without_starting_a_process(tmp_path, tiny, monkeypatch):
    """A run with its DONE marker is a skipped result made in this process (issue 42: a resume over 45
    finished runs started 45 interpreters); only the others go to the pool, and without resume every run does."""
    import hmp.experiments.executors as ex

    done, todo = plan(tiny, tmp_path, ["qlearning"], [0, 1])
    (tmp_path / "qlearning" / "seed0").mkdir(parents=True)
    (tmp_path / "qlearning" / "seed0" / "DONE").write_text("2026-12-22T10:00:00\n")
    skipped, left = ex._split_finished([done, todo], resume=True)
    assert [r.spec for r in skipped] == [done] and skipped[0].skipped and skipped[0].ok and left == [todo]
    assert ex._split_finished([done, todo], resume=False) == ([], [done, todo])

    def no_pool(*args, **kwargs):
        raise AssertionError("a process pool was started")

    monkeypatch.setattr(ex, "ProcessPoolExecutor", no_pool)
    seen = []
    results = run_pool([done], tiny, jobs=2, resume=True, on_result=seen.append)
    assert [r.spec for r in results] == [done] == [r.spec for r in seen] and results[0].skipped
    with pytest.raises(AssertionError, match="a process pool was started"):
        run_pool([done, todo], tiny, jobs=2, resume=True)


def test_cli_reproduce_end_to_end_writes_table_and_figures(tmp_path):
    """Two learners and a reference driver (which drives the evaluation epochs only) in a pool of 2: what it
    prints while it runs and at the end, the tables, figures and durations; then a refusal and a resume."""
    out = tmp_path / "results"
    r = subprocess.run([sys.executable, "-m", "hmp.cli", "reproduce", "--profile", "tiny", "--out", str(out),
                        "--jobs", "2", "--methods", "blind,ddpg,qlearning", "--seeds", "1"],  # tiny's 2 seeds: twice the time
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    # run k of n with an ETA, and a short summary on stdout (no 200 lines of tables: they stay in their files)
    assert "profile tiny (14 epochs each)" in r.stderr and "3 to run; about " in r.stderr, r.stderr
    overall = [ln for ln in r.stderr.splitlines() if ln.startswith("run ") and " of 3 started" in ln]
    assert overall and "ETA" in overall[-1] and overall[-1].startswith("run 3 of 3"), r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) <= 4, r.stdout
    assert lines[0].startswith("wrote ") and f"files into {out}: " in lines[0] and "table2.md" in lines[0]
    assert "Table II goal (mean [95% CI] over seeds): blind 0.00" in r.stdout
    md = (out / "table2.md").read_text()
    assert "Table II" in md and "Unprotected left turn" in md and "(paper 49%)" in md
    t = pd.read_csv(out / "table2.csv")
    assert set(t["method"]) == {"blind", "ddpg", "qlearning"}
    assert {"lane_change", "left_turn", "u_turn", "goal", "collision", "timeout"} <= set(t["row"])
    goal = t[t["row"] == "goal"].set_index("method")
    for m in ("ddpg", "qlearning"):  # the summary line is the table's goal row
        g = goal.loc[m]
        assert f"{m} {g['mean']:.2f} [{g['ci_low']:.2f}, {g['ci_high']:.2f}]" in r.stdout, r.stdout
    for fig in ("fig4_offline.png", "fig5_test.png"):
        assert (out / fig).stat().st_size > 10_000
    d = pd.read_csv(out / "durations.csv")
    assert sorted(d["method"]) == ["blind", "ddpg", "qlearning"]
    tiny = load_profile("tiny")
    epochs = d.set_index("method")["epochs"]  # every epoch of every run timed; the driver runs the evaluation only
    assert epochs["ddpg"] == epochs["qlearning"] == tiny.total_epochs and epochs["blind"] == tiny.stages[-1].epochs
    runs = [out / "runs" / m / f"seed{s}" for m, s in zip(d["method"], d["seed"])]
    assert d["env_steps"].tolist() == [pd.read_csv(r / "metrics.csv")["steps"].sum() for r in runs]
    assert "run-minutes per seed" in (out / "durations.md").read_text()
    # a second run into the same place is refused without --resume/--force
    r2 = subprocess.run([sys.executable, "-m", "hmp.cli", "reproduce", "--profile", "tiny", "--out", str(out),
                         "--methods", "qlearning"], capture_output=True, text=True)
    assert r2.returncode == 2 and "already exist" in r2.stderr
    # with --resume the finished runs are kept, not rerun, and the tables say this call ran none
    before = (out / "runs" / "ddpg" / "seed0" / "metrics.csv").read_text()
    r3 = subprocess.run([sys.executable, "-m", "hmp.cli", "reproduce", "--profile", "tiny", "--out", str(out),
                         "--methods", "blind,ddpg,qlearning", "--seeds", "1", "--resume"], capture_output=True,
                        text=True, timeout=300)
    assert r3.returncode == 0, r3.stderr[-2000:]
    assert "kept 3 run(s) that had finished before" in " ".join((r3.stdout + r3.stderr).split())
    assert "this call ran no run (3 had finished before) and only rebuilt the tables" in (out / "table2.md").read_text()
    assert (out / "runs" / "ddpg" / "seed0" / "metrics.csv").read_text() == before
