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

import json
from typing import Any

from hmp.config import config_from_dict, config_to_dict
from hmp.hrl.deciders.decider import FALLBACK, Decider, DecisionView
from hmp.hrl.deciders.critic_decider import CriticDecider
from hmp.hrl.deciders.ddqn_decider import DDQNDecider

__all__ = ["DECIDERS", "FALLBACK", "Decider", "Decision", "DecisionView", "make_decider"]

DECIDERS: dict[str, type[Decider]] = {"ddqn": DDQNDecider, "critic": CriticDecider}


class Decision(dict):
    """A decision layer's tagged settings, ``{"kind": ..., **its Settings' fields}``: read-only, and a plain
    mapping in a saved config. Built from a kind's name, a mapping or another :class:`Decision`; an unknown
    kind or key, or a value its ``Settings`` refuses, is a ``ValueError``."""

    def __init__(self, value: Any = "ddqn") -> None:
        d = {"kind": value} if isinstance(value, str) else dict(value)
        kind = d.pop("kind", "ddqn")
        if kind not in DECIDERS:
            raise ValueError(f"decision.kind must be one of {sorted(DECIDERS)}, got {kind!r}")
        settings = config_from_dict(DECIDERS[kind].Settings, d, f"decision ({kind})")
        super().__init__({"kind": kind, **config_to_dict(settings)})
        object.__setattr__(self, "settings", settings)

    @property
    def kind(self) -> str:
        return self["kind"]

    def replaced(self, value: Any, where: str = "decision") -> Decision:
        """This decision with a profile's ``value`` put in (:func:`hmp.config.config_replace`): a kind's name,
        or a mapping of another kind, is that decision; a mapping of this kind, or without one, changes only
        the keys it names (nested mappings too)."""
        if isinstance(value, str) or (isinstance(value, dict) and value.get("kind", self.kind) != self.kind):
            return Decision(value)
        if not isinstance(value, dict):
            raise ValueError(f"{where}: expected a kind's name or a mapping, got {type(value).__name__}")
        return Decision(_merged(dict(self), value))

    def _read_only(self, *args, **kwargs):
        raise TypeError("a Decision is read-only: build another")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = __ior__ = _read_only  # type: ignore

    def __setattr__(self, name, value):
        self._read_only()

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(json.dumps(self, sort_keys=True))

    def __reduce__(self):
        return Decision, (dict(self),)

    def __repr__(self) -> str:
        return f"Decision({dict(self)!r})"


def _merged(base: dict, changes: dict) -> dict:
    """``base`` with ``changes``, mapping into mapping."""
    out = dict(base)
    for k, v in changes.items():
        out[k] = _merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def make_decider(layer: Any, obs_dim: int, obs_low, obs_high, seed: int) -> Decider:
    """The decider of ``layer.decision`` (``layer``: a :class:`~hmp.hrl.agent_config.HierarchicalConfig`)."""
    decision = layer.decision
    return DECIDERS[decision.kind](decision.settings, layer, obs_dim, obs_low, obs_high, seed)
