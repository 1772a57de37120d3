"""A tiny drive-to-goal problem with the intersection env's interface, for tests and quick checks.

:class:`PointMassRoadEnv`: the host is a point mass on a straight road along +x (``y = 0``, yaw 0),
starting at rest at ``x = 0``; the goal is ``x >= length_m``. Action ``[-1, 1]``: ``+`` throttle
(``accel_mps2`` at full), ``-`` brake (``brake_mps2`` at full), speed kept in ``[0, v_max_mps]``
(the intersection's +3 / -6 m/s^2 limits by default). Reward: the paper's eqs. 9-13 (``0.25 v`` or
``0.25 (10 - v)``, -0.5 living, -100 collision, +10 goal). ``dt_s = 0.1``, at most ``max_steps``.

Observation: the same 8-d layout as :class:`hmp.env.IntersectionEnv`: ``[x, y, yaw, v]`` of the host
then of the nearest other vehicle; with none within ``sensing_range_m`` a *virtual* vehicle 100 m
ahead of the host with the host's yaw and speed.

Switchable "other vehicle" (``crossing_presence``: probability per episode): a vehicle crossing the road
at ``x = crossing_x_m``, driving along +y (yaw pi/2) from ``y`` drawn in ``crossing_start_y_m`` at a
speed drawn in ``crossing_speed_mps``; it collides with the host when ``|x_host - crossing_x_m| <
2.5 m`` and ``|y_other| < 1.5 m``. ``info`` has ``goal``, ``collision``, ``progress_m``,
``route_length_m`` and ``subtask_crossing_present/moved/passed``.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["PointMassRoadEnv"]

VIRTUAL_AHEAD_M = 100.0


class PointMassRoadEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(
        self,
        length_m: float = 30.0,
        dt_s: float = 0.1,
        max_steps: int = 200,
        accel_mps2: float = 3.0,
        brake_mps2: float = 6.0,
        v_max_mps: float = 10.0,
        crossing_presence: float = 0.0,
        crossing_x_m: float = 18.0,
        crossing_start_y_m: tuple[float, float] = (-22.0, -14.0),
        crossing_speed_mps: tuple[float, float] = (3.0, 5.0),
        sensing_range_m: float = 30.0,
    ) -> None:
        self.length_m = float(length_m)
        self.dt_s = float(dt_s)
        self.max_steps = int(max_steps)
        self.accel_mps2 = float(accel_mps2)
        self.brake_mps2 = float(brake_mps2)
        self.v_max_mps = float(v_max_mps)
        self.crossing_presence = float(crossing_presence)
        self.crossing_x_m = float(crossing_x_m)
        self.crossing_start_y_m = crossing_start_y_m
        self.crossing_speed_mps = crossing_speed_mps
        self.sensing_range_m = float(sensing_range_m)
        far = self.length_m + VIRTUAL_AHEAD_M + 50.0
        low = np.array([-5, -5, -math.pi, 0, -5, -50, -math.pi, 0], dtype=np.float32)
        high = np.array([far, 5, math.pi, v_max_mps, far, 50, math.pi, v_max_mps], dtype=np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        self._x = self._v = 0.0
        self._t = 0
        self._present = False
        self._oy = self._ov = 0.0

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._x, self._v, self._t = 0.0, 0.0, 0
        self._present = bool(self.np_random.random() < self.crossing_presence)
        self._oy = float(self.np_random.uniform(*self.crossing_start_y_m))
        self._ov = float(self.np_random.uniform(*self.crossing_speed_mps))
        return self._obs(), self._info(False, False)

    def step(self, action):
        a = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1.0, 1.0))
        acc = a * (self.accel_mps2 if a >= 0 else self.brake_mps2)
        v0 = self._v
        self._v = float(np.clip(v0 + acc * self.dt_s, 0.0, self.v_max_mps))
        self._x += 0.5 * (v0 + self._v) * self.dt_s
        if self._present:
            self._oy += self._ov * self.dt_s
        self._t += 1
        collision = self._present and abs(self._x - self.crossing_x_m) < 2.5 and abs(self._oy) < 1.5
        goal = (not collision) and self._x >= self.length_m
        v = self._v
        reward = (0.25 * v if v <= 5.0 else 0.25 * (10.0 - v)) - 0.5
        reward += -100.0 if collision else 0.0
        reward += 10.0 if goal else 0.0
        terminated = bool(collision or goal)
        truncated = bool(not terminated and self._t >= self.max_steps)
        return self._obs(), float(reward), terminated, truncated, self._info(goal, collision)

    # ------------------------------------------------------------------ helpers
    def _obs(self) -> np.ndarray:
        host = [self._x, 0.0, 0.0, self._v]
        if self._present and math.hypot(self.crossing_x_m - self._x, self._oy) <= self.sensing_range_m:
            other = [self.crossing_x_m, self._oy, math.pi / 2, self._ov]
        else:
            other = [self._x + VIRTUAL_AHEAD_M, 0.0, 0.0, self._v]
        return np.asarray(host + other, dtype=np.float32)

    def _info(self, goal: bool, collision: bool) -> dict:
        return {
            "goal": bool(goal),
            "collision": bool(collision),
            "progress_m": float(self._x),
            "route_length_m": self.length_m,
            "subtask_crossing_present": self._present,
            "subtask_crossing_moved": self._present,
            "subtask_crossing_passed": bool(self._x > self.crossing_x_m + 2.5 and not collision),
        }
