"""The runner's epoch loop and its callbacks (hmp.experiments.callbacks): every epoch reaches each callback
with its row, in order, a callback is closed when the call ends however it ends, and a resumed run builds
its agent once (from its checkpoint)."""

import csv

from hmp.experiments import load_profile, run_one
from hmp.experiments import runner as runner_module
from hmp.experiments.callbacks import RunCallback


class Recording(RunCallback):
    def __init__(self) -> None:
        self.seen, self.closed = [], 0

    def on_epoch_end(self, run, end) -> None:
        self.seen.append((end.epoch, end.stage.name, end.stage_epoch, end.last_of_stage, dict(end.row)))

    def close(self) -> None:
        self.closed += 1


def _rows(run_dir):
    with open(run_dir / "metrics.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_a_callback_sees_every_epochs_row_and_is_closed_once(tmp_path):
    tiny = load_profile("tiny")
    cb = Recording()
    run = run_one("qlearning", 0, tiny, tmp_path / "run", callbacks=[cb])
    rows = _rows(run)
    assert [s[0] for s in cb.seen] == list(range(tiny.total_epochs)) == [int(r["epoch"]) for r in rows]
    for (epoch, stage, stage_epoch, last, row), written in zip(cb.seen, rows):
        assert (stage, str(stage_epoch), str(row["goal"])) == (written["stage"], written["stage_epoch"], written["goal"])
        assert last == (stage_epoch == tiny.stages[[s.name for s in tiny.stages].index(stage)].epochs - 1)
    assert cb.closed == 1
    stopped = Recording()
    run_one("qlearning", 0, tiny, tmp_path / "stopped", stop_after=2, callbacks=[stopped])
    assert [s[0] for s in stopped.seen] == [0, 1] and stopped.closed == 1


def test_a_resumed_run_builds_its_agent_once_from_the_checkpoint(tmp_path, monkeypatch):
    tiny = load_profile("tiny")
    whole = run_one("ddpg", 0, tiny, tmp_path / "whole")
    part = tmp_path / "part"
    run_one("ddpg", 0, tiny, part, stop_after=4)  # checkpoint after epoch 3 (tiny: every 3)
    built = []
    real = runner_module.make_agent
    monkeypatch.setattr(runner_module, "make_agent", lambda *a, **k: built.append(a[0]) or real(*a, **k))
    run_one("ddpg", 0, tiny, part, resume=True)
    assert built == []  # loaded from its checkpoint, no fresh agent built and thrown away
    assert (part / "metrics.csv").read_bytes() == (whole / "metrics.csv").read_bytes()
    run_one("ddpg", 1, tiny, tmp_path / "fresh", stop_after=1)
    assert built == ["ddpg"]  # a new run builds one
