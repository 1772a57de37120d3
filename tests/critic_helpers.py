"""The fallback critic's values worked out from the networks themselves (a module with a unique name: tests/
has no packages), to check :meth:`hmp.hrl.deciders.DecisionView.values` and what is built on it."""

from __future__ import annotations

import numpy as np
import torch

from hmp.hrl import FALLBACK


def values_by_hand(agent, obs: np.ndarray, candidates: list[int]) -> list[float]:
    """The fallback critic's value of each candidate's greedy action at ``obs`` (``FALLBACK`` or a library
    index), one candidate at a time through the actor and critic modules, not through ``DecisionView.values``.
    ``agent``: the agent, or a decider's view of it (both have the library and reach the fallback)."""
    fb = agent.fallback if hasattr(agent, "fallback") else agent.manager.fallback
    out = []
    for c in candidates:
        a = (fb if c == FALLBACK else agent.library[c].policy).act(obs, 0.0)
        with torch.no_grad():
            x = fb._scale(torch.from_numpy(np.asarray(obs, np.float32)[None]))
            out.append(float(fb.critic(x, torch.from_numpy(a[None]))))
    return out
