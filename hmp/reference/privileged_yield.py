"""The ceiling of Table II: a yielding rule that knows what no learner can see.

Each step it reads the simulation's ground truth (``env.privileged_state()``: every vehicle's scripted
path, arclength, speed, set point, whether and when it will set off) and takes the smallest of three
accelerations:

1. **cruise**: a P controller to ``speed_mps`` (5 m/s, the speed the reward favours);
2. **follow**: the Intelligent Driver Model behind any vehicle in the host's lane ahead, or one that has
   set off on a path that merges into the host's lane ahead of it (the cut-in);
3. **gap acceptance** at each crossing (the left turn's oncoming lane, the U-turn): the vehicle's
   occupancy window of the conflict zone is predicted from its true path, speed profile and PID (the
   same longitudinal model the bridge drives it with). If the host clears the zone before the vehicle
   enters it with a margin, it goes; otherwise it treats the zone entry as a stop line (IDM to a standing
   obstacle) while the vehicle has not set off, and once it has, plans to arrive there just after the
   vehicle has left, so it slows rather than stops where it can.

Background traffic (SUMO's own vehicles, when the env has it) enters the same three rules from its true
SUMO state (``hmp.env.ground_truth``): a background vehicle in the host's lane ahead is followed with the
IDM, and one whose next lanes (as SUMO plans them) cross the host's route is a crossing whose occupancy
window is predicted at the vehicle's current speed (SUMO decides its speed; a stopped one, e.g. yielding
at the minor road's stop line, is not expected to come). So the ceiling stays a ceiling under traffic as
far as constant-speed prediction reaches; what it still hits is in ``robustness.md``.

It is a reference, not a learner: no learning, no exploration, and it cheats by design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hmp.env.triggers import route_offsets, travel_time_s

from .base import ReferenceDriver, accel_to_action


BACKGROUND_STOPPED_MPS = 0.1  # a background vehicle slower than this is taken to stay where it is


def background_time_s(o, target_m: float) -> float:
    """When a background vehicle (SUMO decides its speed) reaches ``target_m`` on its path: at its current
    speed; never, if it stands."""
    if o.s_m >= target_m:
        return 0.0
    return (target_m - o.s_m) / o.v_mps if o.v_mps > BACKGROUND_STOPPED_MPS else math.inf


@dataclass(frozen=True)
class PrivilegedYieldConfig:
    speed_mps: float = 5.0  # cruise speed
    cruise_gain_per_s: float = 2.0  # acceleration per m/s of speed error
    # Intelligent Driver Model (Treiber et al. 2000) for following and for stopping at a closed zone
    idm_accel_mps2: float = 3.0
    idm_decel_mps2: float = 3.0
    idm_headway_s: float = 1.0
    idm_min_gap_m: float = 2.0
    stop_gap_m: float = 1.0  # standstill distance before a closed conflict zone
    lane_half_width_m: float = 2.4  # a vehicle whose centre is this close to the route is in the lane
    zone_margin_m: float = 1.5  # extra length of each conflict zone, both ends
    time_margin_s: float = 0.8  # the host enters a zone at least this long after the vehicle left it

    def __post_init__(self) -> None:
        if not self.speed_mps > 0.0:
            raise ValueError("PrivilegedYieldConfig.speed_mps must be > 0")


class PrivilegedYield(ReferenceDriver):
    """The privileged yielding rule (module docstring); it needs the env it drives in."""

    name = "privileged"
    config_cls = PrivilegedYieldConfig

    def __init__(self, env=None, config: PrivilegedYieldConfig = PrivilegedYieldConfig()) -> None:
        self.config = config
        self.env = None if env is None else env.unwrapped
        if self.env is not None:
            p = self.env.config.bridge
            self._pid, self._limits, self._dt = p.pid, p.limits, p.step_length_s

    def bind(self, env) -> "PrivilegedYield":
        return PrivilegedYield(env, self.config)

    @classmethod
    def load(cls, directory: str | Path) -> "PrivilegedYield":
        return cls(None, cls.load_config(directory))  # unbound: bind(env) before acting

    # --- the rule ------------------------------------------------------------------------------------
    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        if self.env is None:
            raise RuntimeError(f"{type(self).__name__} needs the env it drives in: bind(env) first")
        host, others = self._state(obs)
        c = self.config
        accel = c.cruise_gain_per_s * (c.speed_mps - host.v_mps)
        centre_m = host.s_m + host.rear_to_centre_m
        for o in others:
            route_m, lat, inside = (a[0] for a in route_offsets(host.path, np.array([[o.x_m, o.y_m]])))
            heading_gap = abs(math.remainder(o.yaw_rad - host.path.heading_at(route_m), math.tau))
            aligned = heading_gap < math.radians(45)
            ahead = route_m > centre_m
            merging = (o.moving and o.conflict is not None and aligned and o.conflict[0] > centre_m
                       and abs(math.remainder(o.path.heading_at(o.conflict[1]) - host.path.heading_at(o.conflict[0]),
                                              math.tau)) < math.radians(30))
            if inside and ahead and aligned and (abs(lat) < c.lane_half_width_m or merging):
                gap = route_m - centre_m - host.length_m
                accel = min(accel, self._idm(host.v_mps, gap, o.v_mps))
            elif o.conflict is not None and not aligned and self._may_cross(o, host):
                accel = min(accel, self._crossing(host, o, centre_m))
        return accel_to_action(accel)

    # --- what the rule knows: the ground truth (a causal rule overrides these three) -----------------
    def _state(self, obs: np.ndarray):
        """The host and the other vehicles this rule reads, this step."""
        return self.env.privileged_state()

    def _may_cross(self, o, host) -> bool:
        """Whether ``o`` can still come through its crossing: the episode's draw (it moves or stays)."""
        return o.will_move

    def _window(self, o, enter_m: float, exit_m: float) -> tuple[float, float]:
        """When a vehicle that has set off reaches ``enter_m`` and ``exit_m`` on its path (s): its true
        set point and speed profile."""
        return self._time_to(o, enter_m), self._time_to(o, exit_m)

    def _idm(self, v: float, gap_m: float, v_lead: float) -> float:
        c = self.config
        s_star = c.idm_min_gap_m + max(0.0, v * c.idm_headway_s + v * (v - v_lead) / (2 * math.sqrt(c.idm_accel_mps2 * c.idm_decel_mps2)))
        return c.idm_accel_mps2 * (1.0 - (v / c.speed_mps) ** 4 - (s_star / max(gap_m, 0.1)) ** 2)

    def _crossing(self, host, o, centre_m: float) -> float:
        """Gap acceptance at one crossing: no constraint, or the acceleration that keeps the host out of
        the conflict zone until the vehicle has left it."""
        c = self.config
        route_m, path_m = o.conflict
        angle = abs(math.sin(o.path.heading_at(path_m) - host.path.heading_at(route_m)))
        half = 0.5 * host.length_m + 0.5 * host.width_m / max(angle, 0.3) + c.zone_margin_m  # zone half-length
        o_centre = o.s_m + host.rear_to_centre_m  # same geometry for every car
        if o_centre > path_m + half:
            return math.inf  # it has passed the crossing
        if centre_m > route_m + half:
            return math.inf  # so has the host
        entry_gap = route_m - half - centre_m  # host centre to the zone's entry
        if not o.moving:
            t_in, t_out = math.inf, math.inf  # it will come, when is not settled yet: the zone is closed
        else:
            rc = host.rear_to_centre_m
            t_in, t_out = self._window(o, path_m - half - rc, path_m + half - rc)
            v = max(host.v_mps, 0.5)
            host_clear_s = (route_m + half - centre_m) / v
            if host_clear_s + c.time_margin_s < t_in:
                return math.inf  # the host is through before the vehicle comes: go
        if entry_gap <= 0.0:  # already inside (it went first, or the vehicle set off late): get out
            return math.inf
        if math.isinf(t_out):  # a closed zone: stop before it
            return self._idm(host.v_mps, entry_gap - c.stop_gap_m + c.idm_min_gap_m, 0.0)
        v_arrive = entry_gap / (t_out + c.time_margin_s)  # arrive just after it has left
        return min(c.cruise_gain_per_s * (v_arrive - host.v_mps), c.idm_accel_mps2)

    def _time_to(self, o, target_m: float) -> float:
        if o.profile is None:  # a background vehicle: SUMO decides its speed; predicted at its current one
            return background_time_s(o, target_m)
        if o.s_m >= target_m:
            return 0.0
        return travel_time_s(o.profile, o.path.ds_m, o.s_m, target_m, o.target_mps, self._pid, self._limits,
                             self._dt, v0_mps=o.v_mps)
