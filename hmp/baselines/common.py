"""Checkpoint helpers shared by the agents: clear errors on corrupt files (atomic writes: hmp.rl.weights)."""

from __future__ import annotations

from pathlib import Path

import torch


class CheckpointError(RuntimeError):
    """A checkpoint that is missing, truncated or not what it claims to be."""


def load_torch(path: Path):
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint not found")
    try:
        return torch.load(path, weights_only=False, map_location="cpu")
    except Exception as exc:  # truncated zip, pickle garbage, ...
        raise CheckpointError(f"{path}: corrupt checkpoint ({type(exc).__name__}: {exc})") from None
