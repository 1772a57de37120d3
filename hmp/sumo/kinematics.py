"""Vehicle motion: kinematic bicycle model, throttle/brake map, pure pursuit and PID (DESIGN §3).

All functions take and return plain floats: the env calls them for every vehicle every 0.1 s step, and
scalar ``math`` is several times faster than NumPy on single values. Units are in the names.
The reference point of the bicycle model is the rear axle; the body centre is ``rear_to_centre_m`` ahead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class VehicleGeometry:
    """A mid-size car, as SUMO's default passenger type is drawn."""

    length_m: float = 4.5
    width_m: float = 1.8
    wheelbase_m: float = 2.7
    rear_overhang_m: float = 0.9
    max_steer_rad: float = 0.61  # ~35 degrees

    @property
    def rear_to_centre_m(self) -> float:
        return self.length_m / 2.0 - self.rear_overhang_m

    @property
    def rear_to_front_m(self) -> float:
        return self.length_m - self.rear_overhang_m


@dataclass(frozen=True)
class LongitudinalLimits:
    """Throttle/brake -> acceleration map of the host (DESIGN §3): a in [-1, 1] -> [-6, +3] m/s^2.

    Linear in each half, no rolling resistance or drag: action 0 holds the speed. Speed is kept in
    [0, v_max]: the car does not reverse.
    """

    max_accel_mps2: float = 3.0
    max_decel_mps2: float = 6.0
    v_max_mps: float = 12.0


@dataclass(frozen=True)
class PurePursuitParams:
    """Lookahead l_d = clip(gain * v, min, max). 2 m at 5 m/s keeps the error on the 12.75 m left-turn arc
    well under 0.3 m (tests/sumo/test_kinematics.py)."""

    lookahead_gain_s: float = 0.4
    min_lookahead_m: float = 2.0
    max_lookahead_m: float = 8.0


@dataclass(frozen=True)
class PIDGains:
    """Speed PID of the other vehicles (output: acceleration, m/s^2)."""

    kp: float = 1.2
    ki: float = 0.2
    kd: float = 0.02


def throttle_brake_to_accel(action: float, limits: LongitudinalLimits) -> float:
    """Positive action = throttle fraction, negative = brake fraction. Values outside [-1, 1] are clipped."""
    a = min(max(action, -1.0), 1.0)
    return a * limits.max_accel_mps2 if a >= 0.0 else a * limits.max_decel_mps2


def bicycle_step(
    x_m: float, y_m: float, yaw_rad: float, v_mps: float,
    accel_mps2: float, steer_rad: float, wheelbase_m: float, dt_s: float, v_max_mps: float,
) -> tuple[float, float, float, float]:
    """One step of the kinematic bicycle model about the rear axle.

    Speed is integrated first and clipped to [0, v_max]; position and yaw use the step's mean speed and
    mid-step heading, which is exact for constant acceleration on a straight line.
    """
    v_new = v_mps + accel_mps2 * dt_s
    v_new = 0.0 if v_new < 0.0 else (v_max_mps if v_new > v_max_mps else v_new)
    v_avg = 0.5 * (v_mps + v_new)
    dyaw = v_avg / wheelbase_m * math.tan(steer_rad) * dt_s
    h = yaw_rad + 0.5 * dyaw
    yaw = yaw_rad + dyaw
    yaw = (yaw + math.pi) % (2.0 * math.pi) - math.pi
    return x_m + v_avg * math.cos(h) * dt_s, y_m + v_avg * math.sin(h) * dt_s, yaw, v_new


def lookahead_m(v_mps: float, pp: PurePursuitParams) -> float:
    ld = pp.lookahead_gain_s * v_mps
    return pp.min_lookahead_m if ld < pp.min_lookahead_m else (pp.max_lookahead_m if ld > pp.max_lookahead_m else ld)


def pure_pursuit_steer(
    x_m: float, y_m: float, yaw_rad: float, target_x_m: float, target_y_m: float,
    wheelbase_m: float, max_steer_rad: float,
) -> float:
    """Steering angle that puts the rear axle on an arc through the target point (Coulter, 1992):
    delta = atan(2 L sin(alpha) / l_d), alpha = bearing of the target relative to the heading."""
    dx, dy = target_x_m - x_m, target_y_m - y_m
    ld = math.hypot(dx, dy)
    if ld < 1e-6:
        return 0.0
    alpha = math.atan2(dy, dx) - yaw_rad
    steer = math.atan2(2.0 * wheelbase_m * math.sin(alpha), ld)
    return max(-max_steer_rad, min(max_steer_rad, steer))


class SpeedPID:
    """PID on speed error with clamped output and conditional integration (anti-windup)."""

    __slots__ = ("gains", "dt_s", "out_min", "out_max", "_integral", "_prev_error")

    def __init__(self, gains: PIDGains, dt_s: float, out_min_mps2: float, out_max_mps2: float) -> None:
        self.gains, self.dt_s = gains, dt_s
        self.out_min, self.out_max = out_min_mps2, out_max_mps2
        self.reset()

    def reset(self) -> None:
        self._integral = 0.0
        self._prev_error: float | None = None

    def __call__(self, target_mps: float, v_mps: float) -> float:
        g = self.gains
        e = target_mps - v_mps
        de = 0.0 if self._prev_error is None else (e - self._prev_error) / self.dt_s
        self._prev_error = e
        u = g.kp * e + g.ki * (self._integral + e * self.dt_s) + g.kd * de
        if self.out_min < u < self.out_max:
            self._integral += e * self.dt_s
            return u
        return self.out_min if u <= self.out_min else self.out_max


def curve_speed_profile(curvature_1pm, spacing_m: float, v_set_mps: float,
                        max_lat_accel_mps2: float = 3.0, max_decel_mps2: float = 2.5):
    """Speed limit along a path: min(v_set, sqrt(a_lat / |kappa|)), made reachable by braking at
    ``max_decel`` (backward pass). Other vehicles slow down for a U-turn instead of skidding through it."""
    import numpy as np

    k = np.abs(np.asarray(curvature_1pm, float))
    v = np.minimum(v_set_mps, np.sqrt(max_lat_accel_mps2 / np.maximum(k, 1e-9)))
    for i in range(len(v) - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * max_decel_mps2 * spacing_m))
    return v
