"""A run directory (DESIGN §6): resolved config, code version, per-epoch metrics, checkpoints, episodes.

    <run>/config.json          method, seed, profile (resolved), scenario, code version, started, the
                               agent's settings (agent_config) and whether a custom agent_factory made it
    <run>/metrics.csv          one row per epoch, appended and fsynced after every epoch
    <run>/timing.csv           wall seconds per epoch (apart, so metrics.csv is identical for the same seed)
    <run>/checkpoints/LATEST   name of the newest complete checkpoint directory (replaced atomically)
    <run>/checkpoints/ckpt-<next epoch>/   agent state + runner.json
    <run>/probes.csv           one row per stage-end probe episode (hmp.experiments.probes), probe_timing.csv
    <run>/greedy_evals.csv     one row per greedy checkpoint-evaluation episode of the test stage
                               (hmp.experiments.greedy_evals), greedy_eval_timing.csv
    <run>/episodes/*.npz       recorded episodes (hmp.replay format) for replay and Fig. 6: evaluation epochs
                               as <method>_seed<S>_epoch<E>.npz, probes as <method>_probe_<stage>_<task>_<k>.npz
    <run>/policy/              the finished run's trained agent, acting only (hmp.experiments.policy_artefact), written
                               before DONE; `hmp policy export` makes it from checkpoints/LATEST
    <run>/DONE                 written when the last epoch is done
    <run>/robustness/          the policy's evaluation under background traffic (hmp.experiments.robustness_eval)

A checkpoint directory is complete before LATEST names it, so a run killed at any moment resumes from
the last complete one; metrics rows after that checkpoint are dropped and re-run (no gaps, no duplicates).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from hmp import __version__
from hmp.files import UnsafeOrCorruptFile, one_line
from hmp.paths import resolve_stored

from .profile import Profile


class RunDirError(RuntimeError):
    pass


def eval_env(cfg: dict, background: str | None = None):
    """The env of a run's evaluation stage, from its ``config.json`` (``cfg``): its scenario, the last
    stage's presence and the profile's episode cap; ``background``: SUMO's own traffic, if any."""
    from hmp.env import EnvConfig, IntersectionEnv  # libsumo: not on `hmp`'s start-up path

    prof = Profile.from_dict(cfg["profile"])
    return IntersectionEnv(scenario=resolve_stored(cfg["scenario"]), presence=prof.stages[-1].presence,
                           config=EnvConfig(max_steps=prof.max_steps), background=background)


def code_version() -> str:
    root = Path(__file__).resolve().parents[2]
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root, capture_output=True,
                               text=True, check=True).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return f"hmp-{__version__} (no git)"


def atomic_write_text(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class MetricsWriter:
    """Appends one CSV row per epoch, flushed and fsynced, so a crash loses at most the current epoch."""

    def __init__(self, path: Path, columns: list[str]) -> None:
        self.path, self.columns = path, columns
        new = not path.exists() or path.stat().st_size == 0
        self._f = open(path, "a", newline="")
        self._w = csv.DictWriter(self._f, fieldnames=columns, extrasaction="raise")
        if new:
            self._w.writeheader()
            self._f.flush()

    def append(self, row: dict) -> None:
        self._w.writerow(row)
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()


def truncate_metrics(path: Path, next_epoch: int) -> None:
    """Keep the complete rows of epochs < next_epoch (the ones a checkpoint covers); drop the rest,
    including a half-written last line left by a kill."""
    if not path.exists():
        return
    with open(path, newline="") as f:  # as written: csv's "\r\n" kept (read_text would make it "\n")
        text = f.read()
    lines = text.splitlines(keepends=True)
    if not lines or not lines[0].endswith("\n"):
        path.unlink()
        return
    header = next(csv.reader([lines[0]]))
    kept = [lines[0]]
    for line in lines[1:]:
        if not line.endswith("\n"):
            break  # a partial row from a kill mid-write
        fields = next(csv.reader([line]))
        if len(fields) != len(header) or int(fields[0]) >= next_epoch:
            break
        kept.append(line)
    atomic_write_text(path, "".join(kept))


class Checkpoints:
    def __init__(self, run_dir: Path) -> None:
        self.dir = run_dir / "checkpoints"

    def latest(self) -> Path | None:
        pointer = self.dir / "LATEST"
        if not pointer.is_file():
            return None
        d = self.dir / pointer.read_text().strip()
        if not (d / "runner.json").is_file():
            raise RunDirError(f"{pointer}: names {d.name}, which is incomplete; the run directory is damaged")
        return d

    KEEP = "KEEP"  # a checkpoint holding this file is never pruned (profile keep_stage_checkpoints)

    def save(self, next_epoch: int, save_agent, runner_state: dict, keep: bool = False) -> Path:
        """Write a complete checkpoint, point LATEST at it, and prune the older ones (but kept ones)."""
        self.dir.mkdir(parents=True, exist_ok=True)
        name = f"ckpt-{next_epoch:06d}"
        tmp = Path(tempfile.mkdtemp(dir=self.dir, prefix=f".{name}."))
        save_agent(tmp / "agent")
        atomic_write_text(tmp / "runner.json", json.dumps({**runner_state, "next_epoch": next_epoch}))
        if keep:
            (tmp / self.KEEP).write_text("kept: a stage end\n")
        final = self.dir / name
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
        atomic_write_text(self.dir / "LATEST", name)
        for old in self.dir.glob("ckpt-*"):
            if old.name != name and not (old / self.KEEP).exists():
                shutil.rmtree(old, ignore_errors=True)
        return final


CORRUPT_ADVICE = ("the run cannot continue from it: start it again with --force (`hmp train`, `hmp reproduce`), "
                  "or put an intact copy of that checkpoint in its place")


def checkpoint_next_epoch(latest: Path) -> int:
    """The epoch a checkpoint directory continues from (its ``runner.json``); ``CheckpointError`` if damaged."""
    from hmp.baselines import CheckpointError  # torch: not on `hmp`'s start-up path

    try:
        return int(json.loads((latest / "runner.json").read_text())["next_epoch"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(f"{latest / 'runner.json'}: corrupt checkpoint ({type(exc).__name__}: {exc}); "
                              f"{CORRUPT_ADVICE}") from None


def load_checkpoint(cls, latest: Path):
    """``(agent, next_epoch)`` from a checkpoint directory. A damaged one raises ``CheckpointError``
    naming the file (or the agent's directory) and saying what to do (:data:`CORRUPT_ADVICE`)."""
    from hmp.baselines import CheckpointError  # torch: not on `hmp`'s start-up path

    next_epoch = checkpoint_next_epoch(latest)
    try:
        return cls.load(latest / "agent"), next_epoch
    except (CheckpointError, UnsafeOrCorruptFile) as exc:  # the file and why, in one line (hmp.files)
        raise CheckpointError(f"{exc}; {CORRUPT_ADVICE}") from None
    except Exception as exc:  # whatever a truncated or foreign file makes torch/json/numpy raise
        raise CheckpointError(f"{latest / 'agent'}: corrupt checkpoint ({one_line(exc)}); "
                              f"{CORRUPT_ADVICE}") from None
