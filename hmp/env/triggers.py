"""When a waiting vehicle sets off (scenario v1; docs/scenario.md).

v0 set a vehicle off when the host passed a fixed point of its route, so a host that crept arrived after
the conflict had gone. v1 times the departure to the host's arrival, as CARLA ScenarioRunner's
time-to-arrival conditions do: a vehicle sets off when the host's time to arrival at the *conflict point*
(where the two paths meet) falls to the vehicle's own travel time there plus a per-episode offset, or, for
the cut-in, when the host's time gap to it falls below a per-episode threshold. Both also fire at the
latest when the host comes within a minimum distance, so a host that waits is passed and can go on.

Pure geometry and arithmetic; the env evaluates :meth:`EpisodeTrigger.fires` once per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hmp.sumo import LongitudinalLimits, Path, PIDGains
from hmp.sumo.kinematics import SpeedPID

from .scenario import ArrivalTrigger, GapTrigger, PositionTrigger

MERGE_TOLERANCE_M = 0.1  # a path that joins the route (a cut-in) meets it where it comes this close


def route_offsets(route: Path, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each point: arclength of its projection on ``route`` (m), signed lateral offset (m, + = left of
    the route) and whether the projection falls inside the route (not beyond either end)."""
    pts = np.asarray(points, float)
    d2 = ((pts[:, None, :] - route.xy[None, :, :]) ** 2).sum(-1)
    idx = d2.argmin(1)
    h = route.heading_rad[idx]
    tx, ty = np.cos(h), np.sin(h)
    dx, dy = pts[:, 0] - route.xy[idx, 0], pts[:, 1] - route.xy[idx, 1]
    along = dx * tx + dy * ty
    s = route.s_m[idx] + along
    inside = (s >= 0.0) & (s <= route.length_m)
    return s, tx * dy - ty * dx, inside


def conflict_point(route: Path, path: Path) -> tuple[float, float] | None:
    """Where ``path`` first meets ``route``: (route arclength, path arclength) in metres, or None.

    "Meets" is the first crossing (the lateral offset changes sign, interpolated) or the first point
    within ``MERGE_TOLERANCE_M`` of the route (a path that merges into it); points whose projection falls
    beyond the route's ends do not count."""
    s, lat, inside = route_offsets(route, path.xy)
    near = np.flatnonzero(inside & (np.abs(lat) <= MERGE_TOLERANCE_M))
    cross = np.flatnonzero(inside[1:] & inside[:-1] & (np.sign(lat[1:]) != np.sign(lat[:-1]))
                           & (np.abs(lat[1:] - lat[:-1]) < 1.0)) + 1
    if len(cross) and (not len(near) or cross[0] - near[0] <= 4):  # a crossing: interpolate the zero offset
        i = int(cross[0])
        t = lat[i - 1] / (lat[i - 1] - lat[i])
        return float(s[i - 1] + t * (s[i] - s[i - 1])), float(path.s_m[i - 1] + t * path.ds_m)
    if len(near):  # a path that merges into the route without crossing it
        return float(s[near[0]]), float(path.s_m[near[0]])
    return None


def travel_time_s(profile: list[float], ds_m: float, start_m: float, target_m: float, v_set_mps: float,
                  gains: PIDGains, limits: LongitudinalLimits, dt_s: float, v0_mps: float = 0.0,
                  max_s: float = 120.0) -> float:
    """Time for a vehicle at ``start_m`` with speed ``v0_mps`` (default: at rest) to reach ``target_m``
    along its path, driven by the same PID and curve speed profile as the bridge (longitudinal only;
    the PID starts afresh). ``inf`` if it does not get there within ``max_s``."""
    pid = SpeedPID(gains, dt_s, -limits.max_decel_mps2, limits.max_accel_mps2)
    s, v, t, n = start_m, v0_mps, 0.0, len(profile)
    while s < target_m:
        if t >= max_s:
            return math.inf
        target = min(v_set_mps, profile[min(max(int(round(s / ds_m)), 0), n - 1)])
        v_new = min(max(v + pid(target, v) * dt_s, 0.0), limits.v_max_mps)
        s += 0.5 * (v + v_new) * dt_s
        v, t = v_new, t + dt_s
    return t


@dataclass
class EpisodeTrigger:
    """One waiting vehicle's departure condition, with this episode's draws filled in.

    ``kind`` is the scenario's trigger kind; ``point_m`` the route arclength it measures to (position:
    the host's rear axle passes it; time_to_arrival: the conflict point; time_gap: the waiting
    vehicle's rear); ``threshold_s`` the time the host's time to arrival (gap) must fall to."""

    vid: str
    kind: str
    point_m: float
    threshold_s: float = math.inf
    min_distance_m: float = 0.0
    speed_floor_mps: float = 1.0

    def fires(self, host_rear_m: float, host_front_m: float, host_v_mps: float) -> bool:
        if self.kind == "position":
            return host_rear_m >= self.point_m
        d = self.point_m - host_front_m
        return d <= self.min_distance_m or d / max(host_v_mps, self.speed_floor_mps) <= self.threshold_s


def episode_trigger(spec, vid: str, draw: float, position_m: float | None, conflict_route_m: float | None,
                    vehicle_time_s: float | None, vehicle_rear_route_m: float | None) -> EpisodeTrigger:
    """Fill in a scenario trigger for one episode; ``draw`` is this episode's offset (time_to_arrival) or
    gap threshold (time_gap), unused by a position trigger."""
    if isinstance(spec, PositionTrigger):
        return EpisodeTrigger(vid, spec.kind, position_m)
    if isinstance(spec, ArrivalTrigger):
        return EpisodeTrigger(vid, spec.kind, conflict_route_m, vehicle_time_s + draw, spec.min_distance_m,
                              spec.speed_floor_mps)
    if isinstance(spec, GapTrigger):
        return EpisodeTrigger(vid, spec.kind, vehicle_rear_route_m, draw, spec.min_distance_m, spec.speed_floor_mps)
    raise TypeError(f"unknown trigger {spec!r}")
