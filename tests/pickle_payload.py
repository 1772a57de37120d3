"""Plant a pickle payload in a file of any kind hmp reads (a module with a unique name: tests/ has no
packages). The payload's only effect, if anything ever unpickles it, is to create ``marker``."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np


class Payload:
    """Unpickling this calls ``open(marker, "w")``: the marker file appears (and nothing else happens)."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return open, (self.marker, "w")


def plant(path: Path, marker: Path) -> None:
    """Replace ``path`` by a file of the same kind whose content unpickles to :class:`Payload`: a torch file,
    an ``.npz`` of object arrays under the same keys, an object ``.npy``, or (JSON) raw pickle bytes."""
    bomb = Payload(marker)
    suffix = path.suffix
    if suffix == ".pt":
        import torch

        torch.save({"weights": bomb}, path)
    elif suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            keys = list(z.files)
        arrays = {k: np.array([bomb], dtype=object) for k in keys or ["x"]}
        np.savez(path, **arrays)
    elif suffix == ".npy":
        np.save(path, np.array([bomb], dtype=object), allow_pickle=True)
    elif suffix == ".json":
        path.write_bytes(pickle.dumps(bomb))
    else:
        raise ValueError(f"no payload for {path.name}")


def reseal_manifest(policy_dir: Path, name: str) -> None:
    """Update a policy manifest's size and sha256 of ``name`` so that the planted file passes the integrity
    check (as someone who shares a doctored policy would) and reaches the loader itself."""
    import hashlib

    mf = policy_dir / "policy.json"
    m = json.loads(mf.read_text())
    p = policy_dir / name
    m["files"][name] = {"bytes": p.stat().st_size, "sha256": hashlib.sha256(p.read_bytes()).hexdigest()}
    mf.write_text(json.dumps(m))


PLANTABLE = (".pt", ".npz", ".npy", ".json")
