"""The observation contract, checked by driving: every observation finite and inside ``observation_space``.

:func:`observation_violations` drives seeded episodes (each ``reset(seed=...)``, a fixed throttle, as a
traffic-blind host that meets every vehicle at speed) and returns every observation that breaks the
contract. ``tests/env/test_observation_contract.py`` runs it on fixed seeds for every density of the
default scenario and for a scenario whose background traffic is faster; ``experiments/check_observation_space.py``
runs it at the issue's size (300 episodes per density) and prints the counts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import numpy as np


@dataclass(frozen=True)
class Violation:
    seed: int
    step: int  # 0: the observation reset returned
    index: int  # the first observation entry out of the box (or not finite)
    value: float
    low: float
    high: float


def _episode_observations(env, seed: int, max_steps: int, throttle: float, options):
    """The reset observation and every step's, up to ``max_steps`` steps or the episode's end."""
    obs, _ = env.reset(seed=int(seed), options=options)
    yield obs
    action = np.array([throttle], np.float32)
    for _ in range(max_steps):
        obs, _, terminated, truncated, _ = env.step(action)
        yield obs
        if terminated or truncated:
            return


@dataclass
class ContractReport:
    violations: list[Violation]  # the first out-of-space observation of each episode that has one
    checked: int  # observations checked
    max_seen: np.ndarray  # the largest value of each entry over every observation checked

    @property
    def ok(self) -> bool:
        return not self.violations


def observation_violations(env, seeds: Iterable[int], max_steps: int = 200, throttle: float = 0.5,
                           background: str | None = None) -> ContractReport:
    """Drive one episode per seed (``background``: the density for every reset, None: the env's) and report
    the first observation of each episode that ``observation_space.contains`` rejects (dtype, shape, bounds;
    a NaN fails the bounds), how many observations were checked and the largest value of each entry."""
    space = env.observation_space
    options = None if background is None else {"background": background}
    out, checked = [], 0
    max_seen = np.full(space.shape, -np.inf)
    for seed in seeds:
        for step, obs in enumerate(_episode_observations(env, seed, max_steps, throttle, options)):
            checked += 1
            max_seen = np.fmax(max_seen, np.asarray(obs, np.float64))
            if not space.contains(obs):
                flat = np.asarray(obs, np.float64).reshape(-1)
                bad = ~np.isfinite(flat) | (flat < space.low.reshape(-1)) | (flat > space.high.reshape(-1))
                i = int(np.flatnonzero(bad)[0]) if bad.any() else 0  # none out of bounds: dtype or shape
                out.append(Violation(int(seed), step, i, float(flat[i]), float(space.low.flat[i]),
                                     float(space.high.flat[i])))
                break
    return ContractReport(out, checked, max_seen)


__all__ = ["ContractReport", "Violation", "observation_violations"]
