"""Checkpoint helpers shared by the agents: clear errors on corrupt or unsafe files (atomic writes:
hmp.rl.weights, hmp.files). Nothing here unpickles code (hmp.files). And :func:`upgrade_flat_config`, the
one translation of a flat learner's settings of an earlier version."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hmp.config import config_from_dict, config_to_dict, move_setting
from hmp.input_errors import CheckpointError
from hmp.files import UnsafeOrCorruptFile, load_arrays, load_tensors, one_line, unsafe_globals
from hmp.rl.weights import acting_state, load_acting_state, load_weights, save_weights


# Flat DDPG's and flat TD3's fields before issue 43 -> where they are now (one LearnSchedule, as every learner's)
_MOVED = {"train_every_steps": ("schedule", "train_every_steps"), "gradient_steps": ("schedule", "gradient_steps")}


def upgrade_flat_config(d: dict | None, where: str = "config") -> dict | None:
    """A flat learner's settings (``FlatDDPGConfig``, ``FlatTD3Config``, ``ImitationConfig``) as a dict of
    any hmp version, in this version's form: a run's ``config.json``, a checkpoint's or a policy manifest's
    ``config``, a profile's ``agents: {ddpg: ...}``. Before issue 43 the learn schedule's two fields stood at
    the top (``train_every_steps: 1``); they are ``schedule: {train_every_steps: 1}``. ``d`` is not changed."""
    if not isinstance(d, dict):
        return d
    for old, new in _MOVED.items():
        d = move_setting(d, old, new, where)
    return d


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


def load_replay_memory(path: Path, buffer, writer) -> None:
    """Restore a replay memory and its n-step writer from the checkpoint file ``path`` (``buffer.npz``,
    ``demos.npz``); anything wrong with it is one ``CheckpointError`` line naming the file."""
    arrays = load_checkpoint_arrays(path)
    try:
        buffer.load_state_dict(arrays)
        writer.load_state_dict(arrays)
    except Exception as exc:  # missing arrays, wrong sizes or dtypes
        raise CheckpointError(f"{path}: corrupt checkpoint ({one_line(exc)})") from None


def _named(exc: UnsafeOrCorruptFile, path: Path) -> str:
    """``<path>: corrupt checkpoint: <why>`` from hmp.files' ``<path>: <why>``."""
    text = str(exc)
    if text.startswith(f"{path}: corrupt "):  # "corrupt checkpoint: corrupt (...)" said nothing twice
        return text.replace(f"{path}: corrupt ", f"{path}: corrupt checkpoint ", 1)
    return text.replace(f"{path}: ", f"{path}: corrupt checkpoint: ", 1)


class ActorPolicyArtefact:
    """The policy artefact of a flat actor-critic agent (``hmp.experiments.policy_artefact``): its online actor in
    ``actor.pt`` (with BatchNorm's statistics where it has them) and the manifest entry to rebuild it; no
    critic, targets, optimisers or replay memory. A subclass names its learner's attribute (``LEARNER``)
    and its config class (``CONFIG``) and has ``config``, ``seed``, ``obs_low``, ``obs_high``, ``steps``."""

    POLICY_FILES = ("actor.pt",)
    LEARNER: str
    CONFIG: type

    def save_policy(self, directory: str | Path) -> dict:
        """The online actor in ``actor.pt``; returns the manifest's agent entry (settings, observation bounds)."""
        save_weights({"actor": acting_state(getattr(self, self.LEARNER))}, Path(directory) / "actor.pt")
        return {"config": config_to_dict(self.config), "seed": self.seed, "obs_low": self.obs_low.tolist(),
                "obs_high": self.obs_high.tolist(), "steps": self.steps}

    @classmethod
    def load_policy(cls, directory: str | Path, meta: dict):
        """An agent that acts greedily exactly as the one :meth:`save_policy` saved (its critics are untrained)."""
        path = Path(directory) / "actor.pt"
        agent = cls(np.asarray(meta["obs_low"], np.float32), np.asarray(meta["obs_high"], np.float32),
                    config_from_dict(cls.CONFIG, upgrade_flat_config(meta["config"])), int(meta["seed"]))
        load_acting_state(getattr(agent, cls.LEARNER), load_weights(path).get("actor", {}), str(path))
        agent.steps = int(meta["steps"])
        return agent
