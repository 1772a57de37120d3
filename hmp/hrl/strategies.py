"""The hierarchical agent's variants as strategies, chosen once per config from
:class:`~hmp.hrl.agent_config.HierarchicalConfig` instead of tested by string on every step.

* Where the fallback learns (``fallback_update_mode``): ``"uncovered"`` (the default; steps it drives, or
  whose state no MP covers: where it will drive, and what a new MP will be copied from) or ``"always"``.
* Which critic an MP's actor ascends (``mp_critic``): ``"own"`` (its DDPG's, learned from its memory) or
  ``"fallback"`` (the fallback's, learned from every step; the MP then takes actor steps only).
* Who drives when nothing runs (``decision``): ``"ddqn"`` (the paper, II.E: the DDQN picks among the
  available MPs; the fallback drives only where none is available) or ``"critic"`` (critic-guided reuse,
  issue 30: the candidates are the fallback and every available MP, and the one whose greedy action the
  fallback's critic values highest drives: generalised policy improvement, Barreto et al., NeurIPS 2017;
  an MP is used only where the critic values it above the fallback, by ``decision_margin`` if set). Both
  explore epsilon-greedily over their choices with the decision layer's schedule. A decision returns
  ``None`` where there is nothing to choose (no MP available, or no DDQN yet): the fallback drives.
* Whether the fallback learns from the MPs (``cloning_margin``): never (``None``, the paper) or, in each of
  its updates, by a behaviour-cloning term towards the driving (else the first covering) MP's actions on a
  batch of that MP's memory, on the states where the fallback's critic values them above its own by more
  than the margin (issue 30, design 1: where a candidate beats the fallback, the fallback is pulled towards
  it, and the pull fades as it catches up; CUP, Zhang et al., NeurIPS 2022; the term as in TD3+BC,
  :meth:`hmp.rl.DDPG.update`).
* Whether an MP learns all its life (``mp_fit="none"``, the paper) or is fitted from what worked, then frozen
  (``"awr"``, issue 30, design 2): where a stage ends (:meth:`~hmp.hrl.agent.HierarchicalAgent.set_stage`),
  each MP created in it whose memory holds a batch is fitted to its memory's actions by advantage-weighted
  regression in the fallback's critic (Peng et al. 2019, :meth:`hmp.rl.DDPG.fit_advantage_weighted`; an
  ``mp_fitted`` event of the manager each), and an MP of an earlier stage than the current one takes no
  gradient steps (it still acts and receives transitions): what it learnt where it was made is kept, and
  the fallback goes on learning the new stage. Derived from ``option.created.stage``: no saved state.
* When a running MP yields (``interrupt_margin``): never (``None``, the paper) or where another candidate's
  greedy action beats the running MP's by more than the margin in the fallback's critic (interruption
  with a deliberation margin: Sutton, Precup & Singh 1999; Harb et al., AAAI 2018).
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from hmp.options.option import Option
from hmp.rl import DDPG, Batch
from hmp.rl.ddpg import CloningTargets

HierarchicalAgent = Any  # hmp.hrl.agent.HierarchicalAgent (not imported: the agent imports this module)

__all__ = ["FALLBACK_UPDATE_RULES", "MP_UPDATES", "DECISIONS", "DDQN_DECIDES", "STAGE_END_FITS", "MP_LEARNERS",
           "acts_on_the_critic", "candidate_values", "cloning_source", "fit_mp"]

FALLBACK = -1  # the agent's "option index" of the fallback


def _fallback_learns_always(agent: HierarchicalAgent, obs: np.ndarray) -> bool:
    return True


def _fallback_learns_where_uncovered(agent: HierarchicalAgent, obs: np.ndarray) -> bool:
    return agent._cur == FALLBACK or not agent._evaluate(obs)[2]


def _mp_update_own_critic(option: Option, batch: Batch, fallback: DDPG) -> None:
    option.policy.update(batch)


def _mp_update_fallback_critic(option: Option, batch: Batch, fallback: DDPG) -> None:
    option.policy.update_actor_against(batch, fallback)


FALLBACK_UPDATE_RULES: dict[str, Callable[[HierarchicalAgent, np.ndarray], bool]] = {
    "always": _fallback_learns_always, "uncovered": _fallback_learns_where_uncovered}
MP_UPDATES: dict[str, Callable[[Option, Batch, DDPG], None]] = {
    "own": _mp_update_own_critic, "fallback": _mp_update_fallback_critic}


def _no_cloning(agent: HierarchicalAgent, receivers: list[int]) -> CloningTargets | None:
    return None


def _cloning_from_an_mp(agent: HierarchicalAgent, receivers: list[int]) -> CloningTargets | None:
    """The cloning targets of the MP that drives, or else of the first whose initiation set holds the state
    (``receivers[0]``), on a batch of its memory: its states where its actions beat the fallback's."""
    if not receivers:
        return None
    option = agent.library[receivers[0]]
    bs = option.policy.config.batch_size
    if len(option.buffer) < bs:
        return None
    return agent.manager.fallback.cloning_targets(option.buffer.sample(bs), option.policy, agent.config.cloning_margin)


def cloning_source(config) -> Callable[[HierarchicalAgent, list[int]], CloningTargets | None]:
    """Where the fallback's update finds its cloning targets (``cloning_margin``): nowhere, or an MP."""
    return _no_cloning if config.cloning_margin is None else _cloning_from_an_mp


def _mps_learn_all_their_life(agent: HierarchicalAgent, ended_stage: str) -> None:
    """``mp_fit="none"``: nothing happens to the MPs at a stage's end."""


def _fit_the_ended_stages_mps(agent: HierarchicalAgent, ended_stage: str) -> None:
    """``mp_fit="awr"``: every MP created in ``ended_stage`` is fitted (:func:`fit_mp`) before it freezes."""
    for option in agent.library:
        if option.created.stage == ended_stage:
            fit_mp(agent, option)


def fit_mp(agent: HierarchicalAgent, option: Option) -> dict | None:
    """``config.mp_fit_steps`` AWR steps of ``option``'s actor on batches of its memory (its buffer's own
    sampling) against the fallback's critic, recorded as an ``mp_fitted`` event of the manager (with the mean
    weight over the steps and the last step's loss), which it returns; ``None`` where the memory holds less
    than a batch (an acting-only policy has none): the MP is not fitted."""
    cfg, policy, fallback = agent.config, option.policy, agent.manager.fallback
    batch_size = policy.config.batch_size
    if len(option.buffer) < batch_size:
        return None
    steps = [policy.fit_advantage_weighted(option.buffer.sample(batch_size), fallback, cfg.mp_fit_beta,
                                           cfg.mp_fit_max_weight) for _ in range(cfg.mp_fit_steps)]
    agent.manager._event("mp_fitted", option, agent.epoch, agent.step, fit_steps=len(steps),
                         mean_weight=float(np.mean([m["awr_mean_weight"] for m in steps])),
                         final_loss=steps[-1]["awr_loss"])
    return agent.manager.events[-1]


def _every_receiver_learns(agent: HierarchicalAgent, receivers: list[int]) -> list[int]:
    return receivers


def _receivers_of_this_stage(agent: HierarchicalAgent, receivers: list[int]) -> list[int]:
    """The receivers not frozen: those created in the current stage (an earlier stage's MP was fitted and kept)."""
    stage = agent.manager.stage
    return [j for j in receivers if agent.library[j].created.stage == stage]


# What a stage's end does to the MPs (called by set_stage with the ended stage's label), and which of a step's
# receivers (library indices, the running MP first) may learn on it, by ``mp_fit``
STAGE_END_FITS: dict[str, Callable[[HierarchicalAgent, str], None]] = {
    "none": _mps_learn_all_their_life, "awr": _fit_the_ended_stages_mps}
MP_LEARNERS: dict[str, Callable[[HierarchicalAgent, list[int]], list[int]]] = {
    "none": _every_receiver_learns, "awr": _receivers_of_this_stage}


def candidate_values(agent: HierarchicalAgent, obs: np.ndarray, candidates: list[int]) -> np.ndarray:
    """The fallback critic's value of each candidate's greedy action at ``obs`` (``FALLBACK`` or a library
    index), ``(len(candidates),)``."""
    policies = [agent.manager.fallback if c == FALLBACK else agent.library[c].policy for c in candidates]
    actions = np.concatenate([p.act_batch(obs) for p in policies])
    return agent.manager.fallback.q_values(obs, actions)


def _ddqn_decision(agent: HierarchicalAgent, obs: np.ndarray, avail: np.ndarray, explore: bool) -> int | None:
    if not avail.any() or agent.ddqn is None:
        return None
    return agent.ddqn.act(obs, avail, agent.upper_epsilon() if explore else 0.0, agent.rng)


def _critic_decision(agent: HierarchicalAgent, obs: np.ndarray, avail: np.ndarray, explore: bool) -> int | None:
    if not avail.any():
        return None
    candidates = [FALLBACK, *(int(j) for j in np.flatnonzero(avail))]
    eps = agent.upper_epsilon() if explore else 0.0
    if eps > 0.0 and agent.rng.random() < eps:
        return candidates[int(agent.rng.integers(len(candidates)))]
    values = candidate_values(agent, obs, candidates)
    values[1:] -= agent.config.decision_margin  # an MP must beat the fallback by the margin; a tie is the fallback's
    return candidates[int(np.argmax(values))]


DECISIONS: dict[str, Callable[[HierarchicalAgent, np.ndarray, np.ndarray, bool], int | None]] = {
    "ddqn": _ddqn_decision, "critic": _critic_decision}
# Whether the DDQN decides, and so learns: the critic-guided decision never reads it (its updates took 13% of
# a critic-reuse pilot's wall time, py-spy, 2026-12-18), and with no steps the agent acts exactly as with them
DDQN_DECIDES = {"ddqn": True, "critic": False}


def acts_on_the_critic(config) -> bool:
    """Whether greedy acting reads the fallback's critic (the critic-guided decision, or yielding by a
    margin), so that a policy artefact must carry it (:mod:`hmp.hrl.policy`)."""
    return config.decision == "critic" or config.interrupt_margin is not None


def yields(agent: HierarchicalAgent, obs: np.ndarray, running: int, avail: np.ndarray, margin: float) -> bool:
    """Whether the running MP ``running`` yields at ``obs``: some other candidate (the fallback, or an MP
    available there) beats its greedy action by more than ``margin`` in the fallback's critic."""
    candidates = [running, FALLBACK, *(int(j) for j in np.flatnonzero(avail) if int(j) != running)]
    values = candidate_values(agent, obs, candidates)
    return bool(values[1:].max() > values[0] + margin)
