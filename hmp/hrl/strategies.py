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
  an MP is used only where the critic values it above the fallback). Both explore epsilon-greedily over
  their choices with the decision layer's schedule. A decision returns ``None`` where there is nothing to
  choose (no MP available, or no DDQN yet): the fallback drives.
* Whether the fallback learns from the MPs (``cloning_margin``): never (``None``, the paper) or, in each of
  its updates, by a behaviour-cloning term towards the driving (else the first covering) MP's actions on a
  batch of that MP's memory, on the states where the fallback's critic values them above its own by more
  than the margin (issue 30, design 1: where a candidate beats the fallback, the fallback is pulled towards
  it, and the pull fades as it catches up; CUP, Zhang et al., NeurIPS 2022; the term as in TD3+BC,
  :meth:`hmp.rl.DDPG.update`).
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

__all__ = ["FALLBACK_UPDATE_RULES", "MP_UPDATES", "DECISIONS", "DDQN_DECIDES", "candidate_values", "cloning_source"]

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
    return candidates[int(np.argmax(candidate_values(agent, obs, candidates)))]


DECISIONS: dict[str, Callable[[HierarchicalAgent, np.ndarray, np.ndarray, bool], int | None]] = {
    "ddqn": _ddqn_decision, "critic": _critic_decision}
# Whether the DDQN decides, and so learns: the critic-guided decision never reads it (its updates took 13% of
# a critic-reuse pilot's wall time, py-spy, 2026-12-18), and with no steps the agent acts exactly as with them
DDQN_DECIDES = {"ddqn": True, "critic": False}


def yields(agent: HierarchicalAgent, obs: np.ndarray, running: int, avail: np.ndarray, margin: float) -> bool:
    """Whether the running MP ``running`` yields at ``obs``: some other candidate (the fallback, or an MP
    available there) beats its greedy action by more than ``margin`` in the fallback's critic."""
    candidates = [running, FALLBACK, *(int(j) for j in np.flatnonzero(avail) if int(j) != running)]
    values = candidate_values(agent, obs, candidates)
    return bool(values[1:].max() > values[0] + margin)
