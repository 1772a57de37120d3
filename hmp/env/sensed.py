"""What a driver can know without any of the episode's draws: the public view the causal reference driver
reads (``hmp.reference.causal_yield``), beside the ground truth that only the privileged rule reads
(:mod:`hmp.env.ground_truth`).

Public (the same in every episode of a scenario, or sensed this step):

- the map and each subtask's scripted path, its conflict point with the host's route, and the path's curve
  speed limit (the speed profile at an unlimited set point: it depends on the path's geometry only);
- the scenario file's numbers: each subtask vehicle's speed *range* and its trigger's kind and
  ``min_distance_m`` (the distance at which a waiting vehicle that moves has set off at the latest);
- every vehicle's pose and speed, and its arclength along its own path (the projection of its pose on a
  public path: the bridge keeps it, so it is read rather than recomputed).

Never in it: whether a vehicle moves this episode (``will_move``), its trigger's drawn threshold or offset,
its drawn set speed, whether its trigger has fired. "It has set off" is what a sensor sees: a speed above
:data:`STANDING_MPS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hmp.sumo import Path
from hmp.sumo.kinematics import curve_speed_profile

from .ground_truth import HostTruth, _background_truths
from .scenario import ArrivalTrigger, GapTrigger, ScenarioError

STANDING_MPS = 0.05  # a vehicle slower than this is seen as standing
CONFLICT_ENTRY_M = 5.0  # the failure decomposition's "enters the conflict zone": front this close to the conflict point


@dataclass(frozen=True)
class PublicTrigger:
    """A subtask trigger's public part: ``kind`` and the distance by which a vehicle that moves has set off
    (host front to the conflict point for ``time_to_arrival``; to the vehicle's rear for ``time_gap``)."""

    kind: str
    min_distance_m: float


@dataclass(frozen=True)
class SensedVehicle:
    name: str  # the subtask, or "background"
    vid: str
    path: Path  # its scripted path (public); a background vehicle's: the lanes SUMO plans for it
    s_m: float  # rear-axle arclength along it
    v_mps: float
    x_m: float  # body centre
    y_m: float
    yaw_rad: float
    conflict: tuple[float, float] | None  # where its path first meets the host's route: (route m, path m)
    limit_profile: list[float] | None  # curve speed limit along the path, per path point (None: background)
    speed_range_mps: tuple[float, float] | None  # the scenario's range of its set speed (None: background)
    trigger: PublicTrigger | None  # None: no trigger (it moves from the start or never), or background

    @property
    def moving(self) -> bool:
        """Seen moving this step (a background vehicle always counts as one that can move)."""
        return self.name == "background" or self.v_mps > STANDING_MPS


def public_trigger(scenario, subtask) -> PublicTrigger | None:
    """The public part of a subtask's trigger; one line naming the field when it has no ``min_distance_m``
    (a v0 position trigger): without it no causal rule can tell a vehicle that stays from one yet to come."""
    trig = subtask.vehicle.trigger
    if trig is None:
        return None
    if isinstance(trig, (ArrivalTrigger, GapTrigger)):
        return PublicTrigger(trig.kind, float(trig.min_distance_m))
    raise ScenarioError(f"{scenario.file}: subtasks.{subtask.name}.vehicle.trigger.min_distance_m: the causal "
                        f"reference driver needs it, and a {trig.kind!r} trigger has none (use a time_to_arrival "
                        f"or time_gap trigger, scenario v1)")


class SensedView:
    """Builds the public view of one env each step; the per-subtask public data are computed once."""

    def __init__(self, env) -> None:
        self.env = env
        p = env.config.bridge
        self._public = {}
        for st in env.layout.subtasks:
            spec = st.spec
            limit = curve_speed_profile(st.path.curvature_1pm, st.path.ds_m, math.inf, p.other_max_lat_accel_mps2)
            self._public[spec.name] = (list(map(float, limit)), (spec.vehicle.speed_mps.lo, spec.vehicle.speed_mps.hi),
                                       public_trigger(env.scenario, spec), st.conflict)

    def __call__(self) -> tuple[HostTruth, list[SensedVehicle]]:
        env = self.env
        b, geom = env.bridge, env.config.bridge.geometry
        h = b.host
        host = HostTruth(h.path, h.s, h.v, geom.rear_to_centre_m, geom.rear_to_front_m, geom.length_m, geom.width_m)
        out = []
        for o in b.others:
            limit, speeds, trigger, conflict = self._public[o.spec.role]
            cx, cy, yaw, v = o.state()
            out.append(SensedVehicle(o.spec.role, o.spec.vid, o.path, o.s, v, cx, cy, yaw, conflict, limit, speeds,
                                     trigger))
        for t in _background_truths(env, h.path, geom.rear_to_front_m):  # SUMO's own traffic: nothing is drawn
            out.append(SensedVehicle(t.name, t.vid, t.path, t.s_m, t.v_mps, t.x_m, t.y_m, t.yaw_rad, t.conflict,
                                     None, None, None))
        return host, out


__all__ = ["CONFLICT_ENTRY_M", "PublicTrigger", "STANDING_MPS", "SensedVehicle", "SensedView", "public_trigger"]
