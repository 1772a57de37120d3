"""The kept variants of the hierarchical agent as strategies, chosen once at construction from
:class:`~hmp.hrl.agent_config.HierarchicalConfig` (``fallback_update_mode``, ``mp_critic``) instead of tested
by string on every step.

* Where the fallback learns: ``"uncovered"`` (the default; steps it drives, or whose state no MP covers:
  where it will drive, and what a new MP will be copied from) or ``"always"`` (every step).
* Which critic an MP's actor ascends: ``"own"`` (its DDPG's, learned from its memory) or ``"fallback"``
  (the fallback's, learned from every step; the MP then takes actor steps only).
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from hmp.options.option import Option
from hmp.rl import DDPG, Batch

HierarchicalAgent = Any  # hmp.hrl.agent.HierarchicalAgent (not imported: the agent imports this module)

__all__ = ["FALLBACK_UPDATE_RULES", "MP_UPDATES"]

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
