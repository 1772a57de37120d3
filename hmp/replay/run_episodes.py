"""Where a run keeps its recorded evaluation episodes: ``<run>/episodes/<method>_seed<seed>_epoch<epoch>.npz``
(the runner writes them, :mod:`hmp.analysis` and ``hmp figures`` read them). Probe episodes, in the same
folder, have other names and are not listed."""

from __future__ import annotations

from pathlib import Path


def eval_episode_path(run_dir: Path, method: str, seed: int, epoch: int) -> Path:
    """The file the runner records evaluation epoch ``epoch`` of run ``run_dir`` to."""
    return Path(run_dir) / "episodes" / f"{method}_seed{seed}_epoch{epoch:05d}.npz"


def eval_episode_files(run_dir: Path) -> list[Path]:
    """The run's recorded evaluation episodes (not its probe episodes), in epoch order."""
    return sorted(Path(run_dir, "episodes").glob("*_seed*_epoch*.npz"))
