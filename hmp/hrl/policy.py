"""The hierarchical agent's policy artefact: what greedy acting needs, nothing to resume learning.

A :class:`~hmp.hrl.HierarchicalAgent` acts greedily from its MP library (each MP's initiation classifier,
termination, timeout and intra-option actor), the DDQN's online Q-network and the fallback's actor, and,
where its decision is the critic's or a running MP yields by a margin
(:attr:`~hmp.hrl.deciders.decider.Decider.acts_on_the_critic`), the fallback's online critic. This module writes
exactly those (:func:`save_mp_policy`) and rebuilds an agent that acts as the saved one did
(:func:`load_mp_policy`; every other critic is untrained, the replay memories empty, so it must not
learn). A policy of such an agent saved without its critic (hmp before 2026-12-18's fix: it then chose
by an untrained critic) is refused, with the command that exports it again from its run.
It reads the agent through its public attributes only (``config``, ``manager.library``,
``manager.fallback``, ``manager.ddqn``, the options' fields), apart from the agent's own save format, so
a new checkpoint layout leaves it working. Files::

    mp_policy.json     settings, observation bounds, seed, counters, one entry per MP (id, name, phase,
                       termination, parent, timeout, creation metadata, counters, DDPG settings), and the
                       library's `hmp mps list` table and `hmp mps show` rows as they were at export
    actors.pt          the fallback's and every MP's online actor, the DDQN's online Q-network, and the
                       fallback's online critic where acting reads it (``fallback_critic``)
    classifiers.npz    every MP's initiation classifier (support vectors, coefficients, offset, threshold)
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from hmp.config import config_from_dict, config_to_dict
from hmp.files import UnsafeOrCorruptFile, load_arrays, one_line
from hmp.hrl.agent import HierarchicalAgent
from hmp.hrl.agent_config import HierarchicalConfig, upgrade_saved_config
from hmp.hrl.library import MPLibrary
from hmp.hrl.mp_format import acting_arrays, acting_entry, check_entry, load_acting_option
from hmp.hrl.checkpoint import counters, load_counters
from hmp.options.option import Option
from hmp.rl.learners import BaseLearner
from hmp.rl.weights import WeightsError, acting_state, load_acting_state, load_weights, save_weights

FORMAT = "hmp.mp-policy/1"
FILES = ("mp_policy.json", "actors.pt", "classifiers.npz")


def _plain(o):
    """NumPy scalars as Python numbers (JSON keeps NaN, so `hmp mps show` prints what it printed before)."""
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    return o


def save_mp_policy(agent: HierarchicalAgent, directory: str | Path) -> dict:
    """Write the acting part of ``agent`` to ``directory``; returns a summary for the manifest."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    mgr, lib = agent.manager, agent.library
    weights = {"fallback": acting_state(mgr.fallback)}
    if agent.decider.acts_on_the_critic:
        weights["fallback_critic"] = mgr.fallback.critic.state_dict()
    arrays: dict[str, np.ndarray] = {}
    entries = []
    for o in lib:
        weights[f"mp_{o.id}"], clf = acting_arrays(o)
        arrays.update({f"mp_{o.id}__{k}": v for k, v in clf.items()})
        entries.append(acting_entry(o))
    weights.update(agent.decider.acting_state())
    save_weights(weights, d / "actors.pt")
    fd, tmp = tempfile.mkstemp(dir=d, suffix=".tmp")
    with os.fdopen(fd, "wb") as f:
        np.savez_compressed(f, **arrays)
    os.replace(tmp, d / "classifiers.npz")
    rows = [{k: _plain(v) for k, v in r.items()} for r in lib.describe()]
    meta = {"format": FORMAT, "config": config_to_dict(agent.config), "obs_dim": agent.obs_dim,
            "obs_low": None if agent.obs_low is None else agent.obs_low.tolist(),
            "obs_high": None if agent.obs_high is None else agent.obs_high.tolist(), "seed": agent.seed,
            "counters": counters(agent), **agent.decider.policy_meta(), "options": entries,
            "library_table": lib.table(), "library_rows": rows}
    (d / "mp_policy.json").write_text(json.dumps(meta, indent=1))
    return {"n_mps": len(lib), **agent.decider.policy_meta()}


def read_mp_policy_meta(directory: str | Path) -> dict:
    path = Path(directory) / "mp_policy.json"
    try:
        meta = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise WeightsError(f"{path}: missing or corrupt ({type(exc).__name__}: {exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise WeightsError(f"{path}: not an MP policy (format {meta.get('format') if isinstance(meta, dict) else None!r},"
                           f" expected {FORMAT!r})")
    return meta


def load_mp_policy(directory: str | Path) -> HierarchicalAgent:
    """A :class:`HierarchicalAgent` whose greedy ``act`` equals the saved agent's (it must not learn)."""
    d = Path(directory)
    meta = read_mp_policy_meta(d)
    try:
        config = config_from_dict(HierarchicalConfig, upgrade_saved_config(meta["config"]), "config")
        low = None if meta["obs_low"] is None else np.asarray(meta["obs_low"], dtype=np.float32)
        high = None if meta["obs_high"] is None else np.asarray(meta["obs_high"], dtype=np.float32)
        agent = HierarchicalAgent(int(meta["obs_dim"]), low, high, config, int(meta["seed"]))
        weights = load_weights(d / "actors.pt")
        mgr = agent.manager
        load_acting_state(mgr.fallback, weights["fallback"], f"{d / 'actors.pt'}: fallback")
        if agent.decider.acts_on_the_critic:
            _load_critic(mgr.fallback, weights, d)
        arrays = load_arrays(d / "classifiers.npz")
        lib = MPLibrary(mgr.chain.feature_map, config.chain.classifier)
        by_id: dict[int, Option] = {}
        for e in meta["options"]:
            oid = int(e["id"])
            clf = {k[len(f"mp_{oid}__"):]: v for k, v in arrays.items() if k.startswith(f"mp_{oid}__")}
            if any(k.startswith(f"optimistic_{oid}__") for k in arrays):
                check_entry({"optimistic": True}, d / "classifiers.npz")  # refused: a variant that left the core
            option = load_acting_option(e, weights[f"mp_{oid}"], clf, lib.feature_map, lib.classifier_config, low,
                                        high, by_id, d)
            lib.add(option)
            by_id[oid] = option
        mgr.library = lib
        agent.decider.load_acting_state(weights, meta, str(d / "actors.pt"))
        load_counters(agent, meta["counters"])
    except WeightsError:
        raise
    except UnsafeOrCorruptFile as exc:
        raise WeightsError(str(exc)) from None
    except (KeyError, TypeError, ValueError, OSError) as exc:
        raise WeightsError(f"{d}: corrupt MP policy ({one_line(exc)})") from None
    return agent


def _load_critic(fallback: BaseLearner, weights: dict, d: Path) -> None:
    where = d / "actors.pt"
    if "fallback_critic" not in weights:
        raise WeightsError(f"{where}: no fallback critic, which this agent acts on (its decision is the critic's or "
                           "its MPs yield by a margin); it was saved by an hmp that left the critic out, so it would "
                           "choose by an untrained one. Export it again from its run: hmp policy export RUN")
    try:
        fallback.critic.load_state_dict(weights["fallback_critic"])
    except (RuntimeError, KeyError, TypeError) as exc:
        raise WeightsError(f"{where}: fallback_critic: the weights do not fit the network "
                           f"({str(exc).splitlines()[0]})") from None


__all__ = ["FILES", "FORMAT", "load_mp_policy", "read_mp_policy_meta", "save_mp_policy"]
