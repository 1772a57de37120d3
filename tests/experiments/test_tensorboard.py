"""TensorBoard event files beside metrics.csv, read back with tensorboard's own reader: they hold the
run's numbers, they change none of them, and a resumed run's curves are contiguous."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hmp.experiments import load_profile, run_one

pytest.importorskip("tensorboard", reason="the [tensorboard] extra; `make test` installs it")


def read_events(run_dir):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run_dir), size_guidance={"scalars": 0, "tensors": 0, "histograms": 0})
    acc.Reload()
    return acc


def scalars(acc, tag) -> list[tuple[int, float]]:
    return [(e.step, e.value) for e in acc.Scalars(tag)]


def texts(acc, tag) -> list[tuple[int, str]]:
    return [(e.step, e.tensor_proto.string_val[0].decode()) for e in acc.Tensors(f"{tag}/text_summary")]


@pytest.fixture(scope="module")
def tiny():
    return load_profile("tiny")


def test_a_run_logs_its_epochs_updates_exploration_and_stages(tmp_path, tiny):
    run = run_one("ddpg", 1, tiny, tmp_path / "ddpg")
    assert list(run.glob("events.out.tfevents.*"))  # beside metrics.csv
    m = pd.read_csv(run / "metrics.csv")
    acc = read_events(run)
    ends = list(np.cumsum(m["steps"]))  # x axis: the run's env step at each epoch's last step
    for tag, col in [("epoch/return", "return"), ("epoch/goal", "goal"), ("epoch/collision", "collision"),
                     ("epoch/mean_speed_mps", "mean_speed_mps"), ("epoch/epoch", "epoch")]:
        steps, values = zip(*scalars(acc, tag))
        assert list(steps) == ends, tag
        np.testing.assert_allclose(values, m[col].astype(np.float32), rtol=0, atol=0, err_msg=tag)
    learning = [i for i, s in enumerate(m["stage"]) if s != "eval"]
    assert [s for s, _ in scalars(acc, "explore/epsilon")] == [ends[i] for i in learning]
    eps = [v for _, v in scalars(acc, "explore/epsilon")]
    assert eps[0] > eps[-1] > 0.0  # the schedule decays
    starts = [e - n + 1 for e, n in zip(ends, m["steps"])]
    assert texts(acc, "stage") == [(starts[i], f"{s.name}: {s.epochs} epoch{'s' * (s.epochs != 1)} from epoch "
                                    f"{tiny.stage_start(s.name)}, {'learning' if s.learn else 'greedy, no learning'}")
                                   for s in tiny.stages for i in [tiny.stage_start(s.name)]]
    for tag in ("update/critic_loss", "update/actor_loss", "update/q_mean"):
        steps = [s for s, _ in scalars(acc, tag)]
        assert 3 <= len(steps) < sum(m["steps"]) / 100 and steps == sorted(steps) and steps[-1] <= ends[-1], tag


def test_the_mp_agent_logs_its_library_drivers_and_mp_events(tmp_path, tiny):
    run = run_one("mps", 0, tiny, tmp_path / "mps", stop_after=6)
    m = pd.read_csv(run / "metrics.csv")
    acc = read_events(run)
    assert [v for _, v in scalars(acc, "mps/library_size")] == list(m["n_mps"].astype(float))
    share = [v for _, v in scalars(acc, "mps/fallback_share")]
    assert len(share) == 6 and all(0.0 <= v <= 1.0 for v in share)
    hist = acc.Histograms("mps/driver")
    assert [h.step for h in hist] == list(np.cumsum(m["steps"]))
    assert [h.histogram_value.num for h in hist] == list(m["steps"].astype(float))  # one entry per env step
    events = texts(acc, "mps/events")
    assert events and events[0][1].startswith("started MP 0 (chain, goal) at epoch 0 in stage0_empty")
    assert "update/fallback_critic_loss" in acc.Tags()["scalars"]


def test_logging_changes_no_metric(tmp_path, tiny, monkeypatch):
    from hmp.experiments.tensorboard_log import RunLog

    logged = run_one("qlearning", 2, tiny, tmp_path / "logged", stop_after=6)
    monkeypatch.setattr(RunLog, "open", classmethod(lambda cls, *a, **k: None))
    silent = run_one("qlearning", 2, tiny, tmp_path / "silent", stop_after=6)
    assert list(logged.glob("events.out.tfevents.*")) and not list(silent.glob("events.out.tfevents.*"))
    assert (logged / "metrics.csv").read_bytes() == (silent / "metrics.csv").read_bytes()
    acc = read_events(logged)
    assert {"update/td_error", "update/q_value"} <= set(acc.Tags()["scalars"])
