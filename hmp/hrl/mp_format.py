"""An MP's save format, the one place it is written and read (issue 43): the library directory, the
checkpoint (its library and its gathering MP) and the policy artefact all call it.

* :func:`save_option` / :func:`load_option`: everything, to resume learning: the JSON entry
  (:func:`option_entry`: the option's metadata, its DDPG's constructor arguments with the observation bounds,
  its memory's capacity and its samples' cap) and, in the MP's directory, ``classifier.npz``, ``samples.npz``,
  ``policy.pt`` (``DDPG.state_dict()``) and, with ``include_buffers``, ``buffer.npz``.
* :func:`acting_entry` / :func:`acting_arrays` / :func:`load_acting_option`: what greedy acting needs, for
  the policy artefact: the entry's acting fields (:data:`ACTING_FIELDS`; the DDPG's arguments without the
  bounds, which are the agent's), the online actor and the classifier's arrays. The option comes back with an
  empty memory and no samples.

Both rebuild the option through :func:`_rebuild`, which refuses an MP of a pilot variant that left the core.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from hmp.config import RETIRED_VARIANTS_COMMIT
from hmp.files import load_arrays, load_tensors
from hmp.options.classifier import ClassifierConfig, InitiationClassifier
from hmp.options.features import FeatureMap
from hmp.options.option import CreationInfo, Option, OptionStats, Phase, TerminationKind
from hmp.rl import ReplayBuffer
from hmp.rl.learners import BaseLearner, Learner, learner_setting, make_learner
from hmp.rl.weights import acting_state, load_acting_state

__all__ = ["ACTING_FIELDS", "acting_arrays", "acting_entry", "check_entry", "load_acting_option", "load_option",
           "option_entry", "save_option"]

# The entry's fields a policy artefact keeps (mp_policy.json's "options")
ACTING_FIELDS = ("id", "name", "phase", "termination", "parent_id", "timeout_steps", "created", "stats",
                 "n_policy_steps", "max_samples", "ddpg_updates")


def _policy_init(policy: BaseLearner, bounds: bool) -> dict:
    """The learner's constructor arguments, its config as the tagged setting (with its scaler's observation
    bounds where ``bounds``)."""
    out = {"obs_dim": policy.obs_dim, "act_dim": policy.act_dim, "config": dict(learner_setting(policy)),
           "seed": policy.seed}
    if bounds:
        out["obs_low"] = None if policy.scaler is None else policy.scaler.low.tolist()
        out["obs_high"] = None if policy.scaler is None else policy.scaler.high.tolist()
    return out


def option_entry(o: Option) -> dict:
    """The JSON entry of the full format (a library's ``library.json``, a checkpoint's gathering MP)."""
    return {**o.metadata(), "policy_init": _policy_init(o.policy, bounds=True), "buffer_capacity": o.buffer.capacity,
            "max_samples": o.positives.cap}


def acting_entry(o: Option) -> dict:
    """The JSON entry of the acting format (the policy artefact)."""
    full = {**o.metadata(), "max_samples": o.positives.cap}
    return {**{k: full[k] for k in ACTING_FIELDS}, "policy_init": _policy_init(o.policy, bounds=False)}


def save_option(o: Option, directory: Path, include_buffers: bool = False) -> dict:
    """Write one option's arrays and networks to ``directory``; returns its JSON entry."""
    directory.mkdir(parents=True, exist_ok=True)
    np.savez(directory / "classifier.npz", **o.classifier.state_dict())
    np.savez(directory / "samples.npz", positives=o.positives.data, negatives=o.negatives.data,
             positives_seen=o.positives.seen, negatives_seen=o.negatives.seen)
    torch.save(o.policy.state_dict(), directory / "policy.pt")
    if include_buffers:
        np.savez(directory / "buffer.npz", **o.buffer.state_dict())
    return option_entry(o)


def acting_arrays(o: Option) -> tuple[dict, dict[str, np.ndarray]]:
    """The online actor's weights and the classifier's arrays (the artefact's ``actors.pt`` entry ``mp_<id>``
    and ``classifiers.npz`` entries ``mp_<id>__<key>``)."""
    return acting_state(o.policy), {k: np.asarray(v) for k, v in o.classifier.state_dict().items()}


def _new_policy(pi: dict, low: np.ndarray | None, high: np.ndarray | None) -> BaseLearner:
    """The entry's learner (its config without ``kind``, every entry before issue 43: a DDPG)."""
    return make_learner(Learner(pi["config"]), int(pi["obs_dim"]), int(pi["act_dim"]), low, high, seed=int(pi["seed"]))


def _classifier(state: dict, fmap: FeatureMap, ccfg: ClassifierConfig) -> InitiationClassifier:
    clf = InitiationClassifier(fmap, ccfg)
    clf.load_state_dict(state)
    return clf


def _rebuild(entry: dict, policy: BaseLearner, clf: InitiationClassifier, buffer: ReplayBuffer, by_id: dict[int, Option],
             where: Path) -> Option:
    """The option of ``entry`` around its loaded parts (``by_id``: the options loaded before it, its parent)."""
    parent_id = entry.get("parent_id")
    parent = by_id.get(int(parent_id)) if parent_id is not None else None
    if entry["termination"] == TerminationKind.PARENT.value and parent is None:
        raise ValueError(f"{where}: parent mp {parent_id} not found (parents must be saved first)")
    o = Option(id=int(entry["id"]), classifier=clf, policy=policy, buffer=buffer,
               termination=TerminationKind(entry["termination"]), parent=parent,
               timeout_steps=int(entry["timeout_steps"]), created=CreationInfo(**entry["created"]),
               phase=Phase(entry["phase"]), name=entry["name"], max_samples=int(entry.get("max_samples", 2000)))
    o.stats = OptionStats(**entry["stats"])
    o.n_policy_steps = int(entry.get("n_policy_steps", 0))
    return o


def load_option(entry: dict, directory: Path, fmap: FeatureMap, ccfg: ClassifierConfig,
                by_id: dict[int, Option], include_buffers: bool = True) -> Option:
    """Rebuild an option from its JSON entry and ``directory`` (``by_id``: already loaded parents)."""
    check_entry(entry, directory)
    pi = entry["policy_init"]
    low = None if pi["obs_low"] is None else np.asarray(pi["obs_low"], dtype=np.float32)
    high = None if pi["obs_high"] is None else np.asarray(pi["obs_high"], dtype=np.float32)
    policy = _new_policy(pi, low, high)
    policy.load_state_dict(load_tensors(directory / "policy.pt"))
    buffer = ReplayBuffer(int(entry["buffer_capacity"]), policy.obs_dim, policy.act_dim)
    if include_buffers and (directory / "buffer.npz").exists():
        buffer.load_state_dict(load_arrays(directory / "buffer.npz"))
    o = _rebuild(entry, policy, _classifier(load_arrays(directory / "classifier.npz"), fmap, ccfg), buffer, by_id,
                 directory)
    z = load_arrays(directory / "samples.npz")
    o.positives.set(z["positives"], int(z["positives_seen"]))
    o.negatives.set(z["negatives"], int(z["negatives_seen"]))
    return o


def load_acting_option(entry: dict, actor: dict, arrays: dict[str, np.ndarray], fmap: FeatureMap,
                       ccfg: ClassifierConfig, low, high, by_id: dict[int, Option], where: Path) -> Option:
    """Rebuild an acting option from its artefact entry, its actor's weights and its classifier's arrays
    (``low``/``high``: the agent's observation bounds; ``where``: the artefact's directory); an empty memory
    of one row."""
    check_entry(entry, where / "mp_policy.json")
    policy = _new_policy(entry["policy_init"], low, high)
    load_acting_state(policy, actor, f"{where / 'actors.pt'}: mp_{int(entry['id'])}")
    policy.n_updates = int(entry["ddpg_updates"])
    buffer = ReplayBuffer(1, policy.obs_dim, policy.act_dim)
    return _rebuild(entry, policy, _classifier(arrays, fmap, ccfg), buffer, by_id, where)


def check_entry(entry: dict, where: Path) -> None:
    """Refuse a saved MP of a pilot variant that left the core (issue 29): a "situation" termination, an
    own K (the manager's novelty_k_steps) or an optimistic set (ChainConfig's two-class initiation)."""
    if entry.get("termination") == "situation" or entry.get("k_steps") is not None \
            or entry.get("optimistic") is not None:
        raise ValueError(f"{where}: an MP of a pilot variant that left hmp's core (issue 29); the code of commit "
                         f"{RETIRED_VARIANTS_COMMIT} runs it (experiments/results/pilots/README.md)")
