"""The hierarchical agent's save format: everything to act identically and, with the replay memories, to
resume learning exactly (``agent.json`` + the library, the fallback, the DDQN and the buffers).

Files in a directory::

    agent.json             format, settings, observation bounds, seed, counters, RNG state, the manager's
                           counters and events, the gathering MP's entry
    library/               the MPs (:meth:`hmp.hrl.library.MPLibrary.save`)
    gathering/             the MP gathering data, if any
    fallback.pt            the fallback's networks and optimisers
    fallback_buffer.npz    its replay memory (checkpoints only)
    ...                    the decider's files (:meth:`~hmp.hrl.deciders.decider.Decider.save`; the DDQN's:
                           ddqn.pt, and upper_buffer.npz in checkpoints), its counters in agent.json's

A config saved by an earlier hmp version loads through :func:`hmp.hrl.agent_config.upgrade_saved_config`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hmp.config import config_from_dict, config_to_dict, json_default
from hmp.files import load_arrays, load_json, load_tensors
from hmp.hrl.agent_config import HierarchicalConfig, upgrade_saved_config
from hmp.hrl.library import MPLibrary
from hmp.hrl.mp_format import load_option, save_option
from hmp.options.option import Phase

HierarchicalAgent = Any  # hmp.hrl.agent.HierarchicalAgent (not imported: the agent imports this module)

__all__ = ["FORMAT", "save_agent", "load_agent", "counters", "load_counters"]

FORMAT = "hmp.hierarchical/1"


def counters(agent: HierarchicalAgent) -> dict:
    """The agent's counters and its decider's (a checkpoint's and a policy artefact's ``counters``)."""
    return {"epoch": agent.epoch, "step": agent.step, "fallback_steps": agent.fallback_steps,
            **agent.decider.counters()}


def load_counters(agent: HierarchicalAgent, c: dict) -> None:
    agent.epoch, agent.step, agent.fallback_steps = int(c["epoch"]), int(c["step"]), int(c["fallback_steps"])
    agent.decider.load_counters(c)


def save_agent(agent: HierarchicalAgent, directory: str | Path, include_buffers: bool = False) -> None:
    """Library, fallback, DDQN, counters (and, with ``include_buffers``, every replay memory). With n-step
    returns, a checkpoint mid-episode would lose the steps held back (:mod:`hmp.hrl.replay`): refused."""
    if include_buffers and agent.replay.pending():
        raise ValueError(f"{directory}: {agent.replay.pending()} n-step steps are pending mid-episode; the MP agent "
                         "checkpoints at an episode's end (as the runner does)")
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    mgr = agent.manager
    agent.library.save(d / "library", include_buffers)
    torch.save(mgr.fallback.state_dict(), d / "fallback.pt")
    agent.decider.save(d, include_buffers)
    g = mgr.chain.gathering
    gathering = save_option(g, d / "gathering", include_buffers) if g is not None else None
    if include_buffers:
        np.savez(d / "fallback_buffer.npz", **mgr.fallback_buffer.state_dict())
    meta = {
        "format": FORMAT,
        "config": config_to_dict(agent.config),
        "obs_dim": agent.obs_dim,
        "obs_low": None if agent.obs_low is None else agent.obs_low.tolist(),
        "obs_high": None if agent.obs_high is None else agent.obs_high.tolist(),
        "seed": agent.seed,
        "counters": counters(agent),
        "rng_state": agent.rng.bit_generator.state,
        "manager": mgr.state(),
        "gathering": gathering,
    }
    (d / "agent.json").write_text(json.dumps(meta, indent=2, default=json_default))


def load_agent(cls: type, directory: str | Path) -> HierarchicalAgent:
    """The agent :func:`save_agent` wrote to ``directory``."""
    d = Path(directory)
    meta = load_json(d / "agent.json")
    if meta.get("format") != FORMAT:
        raise ValueError(f"{d / 'agent.json'}: format {meta.get('format')!r}, expected {FORMAT!r}")
    config = config_from_dict(HierarchicalConfig, upgrade_saved_config(meta["config"]), "config")
    low = None if meta["obs_low"] is None else np.asarray(meta["obs_low"], dtype=np.float32)
    high = None if meta["obs_high"] is None else np.asarray(meta["obs_high"], dtype=np.float32)
    agent = cls(int(meta["obs_dim"]), low, high, config, int(meta["seed"]))
    mgr = agent.manager
    lib = MPLibrary.load(d / "library")
    lib.feature_map = mgr.chain.feature_map
    for o in lib:
        o.classifier.feature_map = mgr.chain.feature_map
    mgr.library = lib
    mgr.fallback.load_state_dict(load_tensors(d / "fallback.pt"))
    agent.decider.load(d)
    if (d / "fallback_buffer.npz").exists():
        mgr.fallback_buffer.load_state_dict(load_arrays(d / "fallback_buffer.npz"))
    mgr.load_state(meta["manager"])
    if meta.get("gathering") is not None:
        by_id = {o.id: o for o in lib}
        g = load_option(meta["gathering"], d / "gathering", mgr.chain.feature_map, config.chain.classifier, by_id)
        g.phase = Phase.GATHERING
        mgr.chain.gathering = g
    load_counters(agent, meta["counters"])
    agent.rng.bit_generator.state = meta["rng_state"]
    return agent
