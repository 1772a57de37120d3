"""Schedules: when a learner learns (:class:`LearnSchedule`, one concept for every learner) and epsilon for
epsilon-greedy exploration (paper II.E(2): "we use Epsilon-Greedy as the exploration strategy" in both
layers; the paper gives no schedule, so these defaults are hmp's).

A :class:`LearnSchedule` says on which env steps a learner takes gradient steps and how many
(Stable-Baselines3's ``train_freq`` and ``gradient_steps``): flat DDPG's and flat TD3's ``schedule``, and
the MP agent's ``fallback_schedule``, ``mp_schedule`` and ``ddqn_schedule``.

An epsilon schedule maps a counter ``t`` (whatever the caller counts: env steps for an intra-option DDPG,
decisions for the DDQN) to epsilon. Proposed defaults (:data:`DDPG_EPSILON`, :data:`DDQN_EPSILON`):

* DDPG (execution layer), per env step of *that* learner: linear 1.0 -> 0.05 over 20,000 steps.
  At ~340 steps per stage-0 epoch (170 m at 5 m/s, 0.1 s steps) that is ~60 epochs of the 400, after
  which 5% of actions stay random. Note: uniform actions in [-1, 1] average a negative acceleration
  (+3 / -6 m/s^2), so fully random driving mostly stands still; the decay is kept short for that.
* DDQN (decision layer), per decision (one option run): linear 1.0 -> 0.05 over 2,000 decisions,
  about one offline stage with a handful of options per epoch.

Whether an epsilon schedule restarts at each stage is the experiment protocol's choice, not this module's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol

__all__ = [
    "LearnSchedule",
    "Schedule",
    "LinearSchedule",
    "ExponentialSchedule",
    "ConstantSchedule",
    "EpsilonConfig",
    "DDPG_EPSILON",
    "DDQN_EPSILON",
]


@dataclass(frozen=True)
class LearnSchedule:
    """When one learner learns: ``gradient_steps`` updates on every ``train_every_steps``-th env step.
    The defaults are the MP agent's (:class:`~hmp.hrl.agent_config.HierarchicalConfig`); flat DDPG and TD3
    set their own. Before issue 43 the MP agent's field was ``every_steps`` and flat DDPG's and TD3's two
    fields stood in their configs; saved configs of that form load (``upgrade_saved_config``,
    ``upgrade_flat_config``)."""

    train_every_steps: int = 8
    gradient_steps: int = 1

    def __post_init__(self) -> None:
        for name, low in (("train_every_steps", 1), ("gradient_steps", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"LearnSchedule.{name} must be an integer >= {low}, got {value!r}")

    def due(self, step: int) -> bool:
        """Whether env step ``step`` (counted from 1) is one to learn on."""
        return step % self.train_every_steps == 0


class Schedule(Protocol):
    def __call__(self, t: int) -> float: ...


@dataclass(frozen=True)
class LinearSchedule:
    """``start`` at ``t <= 0``, linear to ``end`` at ``t = duration``, ``end`` afterwards."""

    start: float
    end: float
    duration: int

    def __post_init__(self) -> None:
        if self.duration < 0:
            raise ValueError(f"duration must be >= 0, got {self.duration}")

    def __call__(self, t: int) -> float:
        if self.duration == 0 or t >= self.duration:
            return float(self.end)
        frac = max(t, 0) / self.duration
        return float(self.start + frac * (self.end - self.start))


@dataclass(frozen=True)
class ExponentialSchedule:
    """``end + (start - end) * decay**t`` for ``t >= 0`` (``0 < decay <= 1``); tends to ``end``."""

    start: float
    end: float
    decay: float

    def __post_init__(self) -> None:
        if not 0.0 < self.decay <= 1.0:
            raise ValueError(f"decay must be in (0, 1], got {self.decay}")

    def __call__(self, t: int) -> float:
        return float(self.end + (self.start - self.end) * self.decay ** max(t, 0))

    @classmethod
    def from_half_life(cls, start: float, end: float, half_life: float) -> ExponentialSchedule:
        """Decay such that the distance to ``end`` halves every ``half_life`` steps."""
        return cls(start, end, math.pow(0.5, 1.0 / half_life))


@dataclass(frozen=True)
class ConstantSchedule:
    value: float

    def __call__(self, t: int) -> float:
        return float(self.value)


@dataclass(frozen=True)
class EpsilonConfig:
    """Declarative epsilon schedule (for config files).

    ``kind="linear"`` uses ``start``, ``end``, ``duration``; ``kind="exponential"`` uses ``start``,
    ``end``, ``decay``; ``kind="constant"`` uses ``start``.
    """

    kind: Literal["linear", "exponential", "constant"] = "linear"
    start: float = 1.0  # epsilon at t = 0
    end: float = 0.05  # final epsilon
    duration: int = 20_000  # linear: counts (steps or decisions) from start to end
    decay: float = 0.9998  # exponential: per-count factor on (epsilon - end)

    def make(self) -> Schedule:
        if self.kind == "linear":
            return LinearSchedule(self.start, self.end, self.duration)
        if self.kind == "exponential":
            return ExponentialSchedule(self.start, self.end, self.decay)
        if self.kind == "constant":
            return ConstantSchedule(self.start)
        raise ValueError(f"EpsilonConfig.kind must be linear, exponential or constant, got {self.kind!r}")


DDPG_EPSILON = EpsilonConfig(kind="linear", start=1.0, end=0.05, duration=20_000)  # per env step
DDQN_EPSILON = EpsilonConfig(kind="linear", start=1.0, end=0.05, duration=2_000)  # per decision
