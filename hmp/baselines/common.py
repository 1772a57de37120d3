"""Checkpoint helpers shared by the agents: clear errors on corrupt or unsafe files (atomic writes:
hmp.rl.weights, hmp.files). Nothing here unpickles code (hmp.files)."""

from __future__ import annotations

from pathlib import Path

from hmp.files import UnsafeOrCorruptFile, load_arrays, load_tensors, unsafe_globals


class CheckpointError(RuntimeError):
    """A checkpoint that is missing, truncated, not what it claims to be, or holds pickled objects."""


# What a flat-DDPG checkpoint written before 2026-12-18 pickled besides tensors: its NumPy arrays
_OLD_FORMAT_GLOBALS = {"builtins.bytes", "numpy.dtype", "numpy.ndarray", "numpy._core.multiarray._reconstruct",
                       "numpy.core.multiarray._reconstruct"}


def load_torch(path: Path):
    """A checkpoint's tensors and plain data (``weights_only=True``); ``CheckpointError`` (one line) if it is
    missing, corrupt, of the old pickling format, or holds anything else."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint not found")
    try:
        return load_tensors(path)
    except UnsafeOrCorruptFile as exc:
        found = set(unsafe_globals(path))
        if found and found <= _OLD_FORMAT_GLOBALS and any(g.startswith("numpy") for g in found):
            raise CheckpointError(f"{path}: a checkpoint of hmp's old format (NumPy arrays pickled inside, before "
                                  "2026-12-18), which hmp no longer unpickles; start the run again with --force") from None
        raise CheckpointError(_named(exc, path)) from None


def load_checkpoint_arrays(path: Path) -> dict:
    """A checkpoint's ``.npz`` arrays (``allow_pickle=False``); ``CheckpointError`` (one line) if it is missing,
    corrupt or holds pickled objects."""
    try:
        return load_arrays(path)
    except UnsafeOrCorruptFile as exc:
        raise CheckpointError(_named(exc, Path(path))) from None


def _named(exc: UnsafeOrCorruptFile, path: Path) -> str:
    """``<path>: corrupt checkpoint: <why>`` from hmp.files' ``<path>: <why>``."""
    return str(exc).replace(f"{path}: ", f"{path}: corrupt checkpoint: ", 1)
