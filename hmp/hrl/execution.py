"""The rules of one run of a driver (an MP or the fallback; paper II.B, II.E), apart from the agent's state:
why a run ends, how a finished MP run is labelled for its initiation classifier, and an episode's summary."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hmp.hrl.deciders import FALLBACK
from hmp.hrl.library import MPLibrary

__all__ = ["end_reason", "execution_label", "episode_summary", "EPISODE_COUNTS"]

EPISODE_COUNTS = ("decisions", "fallback_steps", "mp_steps", "interrupts", "timeouts", "terminations")


def end_reason(library: MPLibrary, running: int, k: int, evaluation: tuple[np.ndarray, np.ndarray, bool], goal: bool,
               done: bool, yields: Callable[[np.ndarray], bool]) -> str | None:
    """Why the run of ``running`` (``FALLBACK`` or a library index), ``k`` steps long, ends at a state whose
    ``(inside, available, covered)`` is ``evaluation``, or None while it goes on. The fallback hands over
    where an MP is available; an MP terminates at the goal, in its termination set or at its timeout, and is
    interrupted where the state is uncovered or where ``yields(available)`` (the decider's ``should_yield``)."""
    inside, avail, covered = evaluation
    if running == FALLBACK:
        if done:
            return "episode_end"
        return "mp_available" if avail.any() else None
    if goal:
        return "goal"
    if done:
        return "episode_end"
    if library.terminal_from_inside(running, inside):
        return "termination"
    if k >= library[running].timeout_steps:
        return "timeout"
    if not covered:
        return "novel"
    if yields(avail):
        return "yield"
    return None


def execution_label(reason: str, terminated: bool, goal: bool) -> tuple[bool | None, str | None]:
    """A finished MP run's label for its classifier (success, failure, or None: none) and the episode count
    it adds to: it reached its termination set or the goal; it timed out, or the episode terminated without
    the goal (a collision); or the episode was truncated, or it was interrupted (a novel state, a yield)."""
    if reason in ("goal", "termination"):
        return True, "terminations"
    if reason == "timeout" or (reason == "episode_end" and terminated and not goal):
        return False, "timeouts" if reason == "timeout" else None
    return None, "interrupts" if reason in ("novel", "yield") else None


def episode_summary(epoch: int, n_mps: int, ep: dict, s: dict, upper_epsilon: float, fallback_epsilon: float) -> dict:
    """A learning episode's metrics: the agent's counts ``ep`` and the manager's episode end ``s``."""
    return {"epoch": epoch, "n_mps": n_mps, "mps_used": list(ep["mps_used"]), "decisions": ep["decisions"],
            "fallback_steps": ep["fallback_steps"], "mp_steps": ep["mp_steps"], "mp_terminations": ep["terminations"],
            "mp_timeouts": ep["timeouts"], "mp_interrupts": ep["interrupts"], "uncovered_steps": s["uncovered_steps"],
            "novel": s["novel"], "mps_added": s["added"], "mps_started": s["started"], "mps_discarded": s["discarded"],
            "chain_complete": s["chain_complete"], "gathering": s["gathering"], "upper_epsilon": upper_epsilon,
            "fallback_epsilon": fallback_epsilon}
