"""Paths that saved files hold (episode files, a run's ``config.json``): relative to the repository root,
so that a clone anywhere, and a results folder moved inside the repository, still finds the scenario and
the network a run used.

A file inside the repository is stored as its POSIX path from the root
(``experiments/scenarios/intersection.yaml``, ``sumo_net/intersection.net.xml``); a file outside it (a
user's own scenario) is stored absolute, since nothing else would find it again. Imports nothing from hmp.
"""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]


def repo_relative(path: str | os.PathLike) -> str:
    """``path`` as it is stored: relative to :data:`REPO_ROOT` (POSIX) when inside it, else absolute."""
    p = Path(path).resolve()
    try:
        return p.relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return str(p)


def resolve_stored(stored: str | os.PathLike, *also: str | os.PathLike) -> Path:
    """The file a stored path names: an absolute one as it is; a relative one under :data:`REPO_ROOT`,
    or else under the first of the folders ``also`` where it exists (e.g. the episode file's folder)."""
    p = Path(stored)
    if p.is_absolute():
        return p
    for base in (REPO_ROOT, *also):
        if (Path(base) / p).is_file():
            return Path(base) / p
    return REPO_ROOT / p


__all__ = ["REPO_ROOT", "repo_relative", "resolve_stored"]
