"""The decision layer's strategies (issue 43), one file each behind :class:`~hmp.hrl.deciders.decider.Decider`:

* :mod:`hmp.hrl.deciders.decider`   - the interface, :class:`DecisionView` (what a decider sees), ``FALLBACK``
* :mod:`hmp.hrl.deciders.ddqn_decider`   - :class:`DDQNDecider`, the paper's (II.E): a DDQN over the available MPs
* :mod:`hmp.hrl.deciders.critic_decider` - :class:`CriticDecider`, critic-guided reuse (issue 30)

A config chooses one by a tagged mapping, ``decision: {kind: critic, margin: 0.5}`` (the kind's ``Settings``
fields beside ``kind``: the DDQN's ``epsilon``, ``epsilon_after_new_mp`` and ``schedule``, the critic's
``margin``); :class:`Decision` is that mapping, checked and filled with the kind's defaults. A bare kind
(``decision: critic``, the spelling of issue 30's profiles and runs) is the kind with its defaults, a
mapping without ``kind`` the DDQN's. In a profile's overrides (:func:`hmp.config.config_replace`) a mapping
of the same kind, or without one, changes only the keys it names (``decision: {schedule:
{train_every_steps: 4}}``).
A new decider is a file with a :class:`Decider` subclass and a line in :data:`DECIDERS`.
"""

from __future__ import annotations

from typing import Any

from hmp.config import Tagged
from hmp.hrl.deciders.decider import FALLBACK, Decider, DecisionView
from hmp.hrl.deciders.critic_decider import CriticDecider
from hmp.hrl.deciders.ddqn_decider import DDQNDecider

__all__ = ["DECIDERS", "FALLBACK", "Decider", "Decision", "DecisionView", "make_decider"]

DECIDERS: dict[str, type[Decider]] = {"ddqn": DDQNDecider, "critic": CriticDecider}


class Decision(Tagged):
    """A decision layer's tagged settings, ``{"kind": ..., **its Settings' fields}`` (:class:`hmp.config.Tagged`):
    read-only, and a plain mapping in a saved config; a mapping without ``kind`` is the DDQN's."""

    where, default = "decision", "ddqn"

    def __init__(self, value: Any = "ddqn", where: str = "") -> None:
        super().__init__(value, where)

    @classmethod
    def settings_classes(cls) -> dict[str, type]:
        return {kind: decider.Settings for kind, decider in DECIDERS.items()}


def make_decider(layer: Any, obs_dim: int, obs_low, obs_high, seed: int) -> Decider:
    """The decider of ``layer.decision`` (``layer``: a :class:`~hmp.hrl.agent_config.HierarchicalConfig`)."""
    decision = layer.decision
    return DECIDERS[decision.kind](decision.settings, layer, obs_dim, obs_low, obs_high, seed)
