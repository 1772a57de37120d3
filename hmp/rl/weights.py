"""Weight files of a policy artefact (``hmp.experiments.policy_artefact``): what acting needs, nothing to resume.

A file holds a flat mapping of names to plain state dicts (tensors), written atomically with
``torch.save`` and read with ``weights_only=True`` (no pickled code is ever run). :func:`acting_state`
keeps of a :class:`~hmp.rl.DDPG` only its online actor (with BatchNorm's running statistics, which
greedy acting uses) and of a :class:`~hmp.rl.DDQN` only its online Q-network: no critic, no target
networks, no optimiser state, no replay memory.
"""

from __future__ import annotations

import os
from pathlib import Path

import torch

from hmp.files import UnsafeOrCorruptFile, atomic_write, load_tensors


class WeightsError(ValueError):
    """A weight file that is missing, truncated or not what the policy's manifest says."""


def atomic_torch_save(obj, path: str | os.PathLike) -> None:
    """``torch.save`` to ``path`` atomically (:func:`hmp.files.atomic_write`)."""
    atomic_write(path, lambda f: torch.save(obj, f))


def save_weights(weights: dict[str, dict[str, torch.Tensor]], path: str | os.PathLike) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_torch_save({k: {n: t.detach().clone() for n, t in sd.items()} for k, sd in weights.items()}, path)
    return path


def load_weights(path: str | os.PathLike) -> dict[str, dict[str, torch.Tensor]]:
    path = Path(path)
    if not path.is_file():
        raise WeightsError(f"{path}: weight file not found")
    try:
        out = load_tensors(path)
    except UnsafeOrCorruptFile as exc:  # truncated zip, foreign file, pickled objects, ...
        raise WeightsError(str(exc).replace(f"{path}: ", f"{path}: corrupt weight file: ", 1)) from None
    if not isinstance(out, dict) or not all(isinstance(v, dict) for v in out.values()):
        raise WeightsError(f"{path}: not an hmp weight file (expected a mapping of state dicts)")
    return out


def acting_state(learner) -> dict[str, torch.Tensor]:
    """The state dict acting needs: a DDPG's online actor, a DDQN's online Q-network."""
    net = learner.actor if hasattr(learner, "actor") else learner.q_net
    return net.state_dict()


def load_acting_state(learner, state: dict[str, torch.Tensor], where: str) -> None:
    """Put :func:`acting_state` back into a learner built with the same sizes; WeightsError if it does not fit."""
    net = learner.actor if hasattr(learner, "actor") else learner.q_net
    try:
        net.load_state_dict(state)
    except (RuntimeError, KeyError, TypeError) as exc:
        raise WeightsError(f"{where}: the weights do not fit the network ({str(exc).splitlines()[0]})") from None


__all__ = ["WeightsError", "acting_state", "atomic_torch_save", "load_acting_state", "load_weights", "save_weights"]
