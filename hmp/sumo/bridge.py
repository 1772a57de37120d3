"""The bridge between hmp's kinematics and SUMO (DESIGN §3).

hmp computes every vehicle's motion itself (bicycle model + pure pursuit; PID speed for the other
vehicles), places each vehicle in SUMO with ``moveToXY(keepRoute=2)`` every step so SUMO draws, records
and cross-checks exactly what hmp computed, and decides collisions with its own geometry.

Optional *background* traffic (:mod:`hmp.sumo.background_traffic`, off by default) is SUMO's own: flows that SUMO
inserts and drives with its car-following, lane-change and right-of-way models. The bridge then gives
every bridge-driven vehicle its whole route in SUMO (so that SUMO sees where it is heading and junction
foes yield to it), runs the flows ``warmup_s`` before placing its vehicles, clears their start areas,
reads the background vehicles back after every step and tests the host against them as well. Without
background nothing of this runs: not one SUMO call more.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path as FsPath

import numpy as np

from .background_traffic import NO_BACKGROUND, ROLE, BackgroundReader, BackgroundSpec, route_file_xml
from .collision import DrivableArea, obb_overlap
from .kinematics import (LongitudinalLimits, PIDGains, PurePursuitParams, SpeedPID, VehicleGeometry,
                         bicycle_step, curve_speed_profile, lookahead_m, pure_pursuit_steer)
from .network import RoadNetwork
from .path import Path
from .backend import DEFAULT_BACKEND
from .session import SumoError, SumoSession


@dataclass(frozen=True)
class VehicleSpec:
    """What the env asks the bridge to put on the road at reset."""

    vid: str
    role: str  # "host" or the subtask's name
    path: Path
    route_edge: str  # a SUMO edge for the vehicle's initial route (moveToXY remaps it anyway)
    start_m: float  # arclength along ``path`` of the rear axle at reset
    speed_mps: float = 0.0
    target_speed_mps: float = 0.0  # PID set point of an other vehicle once it moves
    moving: bool = False  # other vehicles: start moving now (else wait for ``set_moving``)
    color: tuple[int, int, int, int] = (30, 100, 255, 255)
    # the SUMO route given with background traffic (its whole path's connected edges, so that SUMO's
    # junction model sees where it goes); () or without background: just ``route_edge``
    route_edges: tuple[str, ...] = ()


class Vehicle:
    """Live kinematic state of one vehicle (rear axle reference)."""

    __slots__ = ("spec", "path", "x", "y", "yaw", "v", "idx", "s", "lateral", "pid", "moving", "target", "profile",
                 "half_length", "half_width", "rear_to_centre", "rear_to_front")

    def __init__(self, spec: VehicleSpec, geom: VehicleGeometry) -> None:
        self.spec, self.path = spec, spec.path
        self.x, self.y, self.yaw = spec.path.pose_at(spec.start_m)
        self.v = spec.speed_mps
        self.idx = spec.path.nearest_index(self.x, self.y)
        self.idx, self.s, self.lateral = spec.path.track(self.x, self.y, self.idx)
        self.pid: SpeedPID | None = None
        self.moving = spec.moving
        self.target = spec.target_speed_mps
        self.profile: list[float] | None = None
        self.half_length, self.half_width = geom.length_m / 2.0, geom.width_m / 2.0
        self.rear_to_centre, self.rear_to_front = geom.rear_to_centre_m, geom.rear_to_front_m

    @property
    def centre(self) -> tuple[float, float]:
        return self.x + self.rear_to_centre * math.cos(self.yaw), self.y + self.rear_to_centre * math.sin(self.yaw)

    def box(self) -> tuple[float, float, float, float, float]:
        yaw, r = self.yaw, self.rear_to_centre  # the centre, inline (called several times a step)
        return self.x + r * math.cos(yaw), self.y + r * math.sin(yaw), yaw, self.half_length, self.half_width

    def state(self) -> tuple[float, float, float, float]:
        """(x_m, y_m, yaw_rad, v_mps) of the body centre: the paper's per-vehicle state (eq. 1)."""
        yaw, r = self.yaw, self.rear_to_centre
        return self.x + r * math.cos(yaw), self.y + r * math.sin(yaw), yaw, self.v


@dataclass(frozen=True)
class BridgeParams:
    step_length_s: float = 0.1
    geometry: VehicleGeometry = field(default_factory=VehicleGeometry)
    limits: LongitudinalLimits = field(default_factory=LongitudinalLimits)
    pure_pursuit: PurePursuitParams = field(default_factory=PurePursuitParams)
    pid: PIDGains = field(default_factory=PIDGains)
    other_max_lat_accel_mps2: float = 3.0  # other vehicles slow down in curves (U-turn) to this
    match_threshold_m: float = 3.0  # moveToXY lane-matching radius: small is ~3x cheaper
    sumo_crosscheck: bool = True  # also read SUMO's collision list every step


@dataclass
class StepOutcome:
    collision: str = ""  # "" | "vehicle" | "offroad"
    collided_with: str = ""
    sumo_collision: bool = False  # SUMO's own detector saw the host in a collision


class SumoBridge:
    """Owns the SUMO session and every vehicle's kinematics."""

    HOST_ID = "host"

    def __init__(self, network: RoadNetwork, sumocfg: str, params: BridgeParams = BridgeParams(),
                 extra_sumo_args: tuple[str, ...] = (), backend: str = DEFAULT_BACKEND) -> None:
        self.network, self.params = network, params
        self.area: DrivableArea = network.drivable_area()
        self.session = SumoSession(sumocfg, params.step_length_s, extra_sumo_args, backend)
        self._bind(None)
        self.host: Vehicle | None = None
        self.others: list[Vehicle] = []
        self.background_spec: BackgroundSpec = NO_BACKGROUND
        self.background: BackgroundReader | None = None  # set while background traffic is on
        self._route_dir: str | None = None
        # Curve speed limit of each path at an unbounded set speed, keyed by the path object itself (kept
        # alive here, so its id is never reused while cached). The profile for a set speed v is exactly
        # min(v, that limit) (see _profile), so every episode gets the profile of its own drawn speed and
        # the cache holds one array per path, whatever the speeds drawn.
        self._curve_limits: dict[int, tuple[Path, np.ndarray]] = {}

    # --- lifecycle -----------------------------------------------------------------------------------
    def set_background(self, spec: BackgroundSpec | None) -> None:
        """Background traffic from the next reset on (``None`` or a density without flows: none)."""
        spec = spec or NO_BACKGROUND
        self.background_spec = spec
        if not spec.active:
            self.session.route_file = None
            return
        if self._route_dir is None:
            self._route_dir = tempfile.mkdtemp(prefix="hmp-background-")
        path = FsPath(self._route_dir) / f"{spec.name}.rou.xml"
        path.write_text(route_file_xml(spec, self.params.geometry, self.params.limits.v_max_mps))
        self.session.route_file = path

    def reset(self, seed: int, host: VehicleSpec, others: list[VehicleSpec]) -> None:
        self.session.start(seed)  # starts, or reloads a running session
        if self.session.sim is not self._sim:
            self._bind(self.session.sim)
        geom = self.params.geometry
        self.host = Vehicle(host, geom)
        self.others = [Vehicle(spec, geom) for spec in others]
        spec = self.background_spec
        if spec.active:
            self._sim_step(spec.warmup_s)  # the flows fill the road before the episode starts
            self._clear_starts(spec.spawn_clearance_m)
            self.background = BackgroundReader({v.spec.vid for v in (self.host, *self.others)}, geom,
                                               self._sim.vehicle)
        else:
            self.background = None
        lim = self.params.limits
        for veh in self.others:
            veh.pid = SpeedPID(self.params.pid, self.params.step_length_s, -lim.max_decel_mps2, lim.max_accel_mps2)
            veh.profile = self._profile(veh.path, max(veh.target, 0.1))
        for veh in [self.host, *self.others]:
            self._add(veh)
        self._place_all()
        self._sim_step()
        self.session.move_pending = False
        self._read_background()

    def _bind(self, sim) -> None:
        """Bind the session's SUMO API (libsumo or a TraCI connection) and its per-step commands once, so
        a step looks up no more than it did with libsumo named directly."""
        self._sim = sim
        if sim is None:
            self._sim_step = self._move = self._get_collisions = None
        else:
            self._sim_step, self._move = sim.simulationStep, sim.vehicle.moveToXY
            self._get_collisions = sim.simulation.getCollisions

    def close(self) -> None:
        self.session.close()
        self._bind(None)
        if self._route_dir is not None:
            shutil.rmtree(self._route_dir, ignore_errors=True)
            self._route_dir = None

    def _clear_starts(self, clearance_m: float) -> None:
        """Remove the background vehicles whose front bumper is within ``clearance_m`` of a bridge-driven
        vehicle's body centre at its start."""
        starts = [v.centre for v in (self.host, *self.others)]
        r2, gv = clearance_m ** 2, self._sim.vehicle
        for vid in gv.getIDList():
            fx, fy = gv.getPosition(vid)
            if any((fx - x) ** 2 + (fy - y) ** 2 <= r2 for x, y in starts):
                gv.remove(vid)

    def _read_background(self) -> None:
        if self.background is not None:
            hx, hy = self.host.centre
            self.background.read(hx, hy)

    MAX_CACHED_PATHS = 64  # a scenario has a handful; a caller making new paths every reset cannot grow it

    def _profile(self, path: Path, v_set: float) -> list[float]:
        """The speed profile of ``path`` at set speed ``v_set``, computed for exactly this speed.

        The backward braking pass commutes with capping by a constant (sqrt(min(v, p)^2 + c) =
        min(sqrt(v^2 + c), sqrt(p^2 + c)) >= min(v, ...)), so min(v_set, limit) equals the profile computed
        at ``v_set`` directly; only the speed-independent limit is cached, per path."""
        entry = self._curve_limits.get(id(path))
        if entry is None or entry[0] is not path:
            if len(self._curve_limits) >= self.MAX_CACHED_PATHS:
                self._curve_limits.clear()
            limit = curve_speed_profile(path.curvature_1pm, path.ds_m, math.inf, self.params.other_max_lat_accel_mps2)
            entry = self._curve_limits[id(path)] = (path, limit)
        return np.minimum(entry[1], v_set).tolist()

    def _add(self, veh: Vehicle) -> None:
        spec, geom = veh.spec, self.params.geometry
        edges = list(spec.route_edges) if self.background_spec.active and spec.route_edges else [spec.route_edge]
        route_id = "r_" + "_".join(edges)
        sim = self._sim
        gv = sim.vehicle
        try:
            if route_id not in sim.route.getIDList():
                sim.route.add(route_id, edges)
            gv.add(spec.vid, route_id, typeID="DEFAULT_VEHTYPE", departSpeed="0")
            gv.setLength(spec.vid, geom.length_m)
            gv.setWidth(spec.vid, geom.width_m)
            gv.setMinGap(spec.vid, 0.0)
            gv.setSpeedMode(spec.vid, 0)
            gv.setLaneChangeMode(spec.vid, 0)
            gv.setColor(spec.vid, spec.color)
        except self.session.errors as exc:
            raise SumoError(f"SUMO refused vehicle {spec.vid!r} on edge {spec.route_edge!r}: {exc}") from None

    # --- stepping ------------------------------------------------------------------------------------
    def set_moving(self, vid: str, moving: bool = True) -> None:
        for veh in self.others:
            if veh.spec.vid == vid:
                veh.moving = moving

    def step(self, host_accel_mps2: float) -> StepOutcome:
        if not math.isfinite(host_accel_mps2):
            raise ValueError(f"host acceleration must be finite, got {host_accel_mps2!r}")
        p = self.params
        dt, geom, pp, vmax = p.step_length_s, p.geometry, p.pure_pursuit, p.limits.v_max_mps
        L, max_steer = geom.wheelbase_m, geom.max_steer_rad
        h = self.host
        tx, ty = h.path.point_at(h.s + lookahead_m(h.v, pp))
        steer = pure_pursuit_steer(h.x, h.y, h.yaw, tx, ty, L, max_steer)
        h.x, h.y, h.yaw, h.v = bicycle_step(h.x, h.y, h.yaw, h.v, host_accel_mps2, steer, L, dt, vmax)
        h.idx, h.s, h.lateral = h.path.track(h.x, h.y, h.idx)
        for o in self.others:
            if not o.moving:
                continue
            target = min(o.target, o.profile[o.idx])
            accel = o.pid(target, o.v)
            tx, ty = o.path.point_at(o.s + lookahead_m(o.v, pp))
            steer = pure_pursuit_steer(o.x, o.y, o.yaw, tx, ty, L, max_steer)
            o.x, o.y, o.yaw, o.v = bicycle_step(o.x, o.y, o.yaw, o.v, accel, steer, L, dt, vmax)
            o.idx, o.s, o.lateral = o.path.track(o.x, o.y, o.idx)
        self._place_all()
        self._sim_step()
        self.session.move_pending = False
        self._read_background()
        return self._collisions()

    def _place_all(self) -> None:
        move, thr = self._move, self.params.match_threshold_m
        self.session.move_pending = True
        for veh in (self.host, *self.others):
            c, s = math.cos(veh.yaw), math.sin(veh.yaw)
            fx, fy = veh.x + veh.rear_to_front * c, veh.y + veh.rear_to_front * s
            move(veh.spec.vid, "", -1, fx, fy, 90.0 - math.degrees(veh.yaw), 2, thr)

    def _collisions(self) -> StepOutcome:
        out = StepOutcome()
        h = self.host
        hb = h.box()
        if not self.area.footprint_on_road(*hb):
            out.collision = "offroad"
        for o in self.others:
            if obb_overlap(hb, o.box()):
                out.collision, out.collided_with = "vehicle", o.spec.vid
                break
        if self.background is not None and out.collision != "vehicle":
            hl, hw = h.half_length, h.half_width
            reach = 2.0 * math.hypot(hl, hw)  # two footprints cannot overlap with centres farther apart
            for vid, (cx, cy, yaw, _, _) in self.background.states(self.background.within(reach)).items():
                if obb_overlap(hb, (cx, cy, yaw, hl, hw)):
                    out.collision, out.collided_with = "vehicle", vid
                    break
        if self.params.sumo_crosscheck:
            for col in self._get_collisions():
                if self.HOST_ID in (col.collider, col.victim):
                    out.sumo_collision = True
        return out

    # --- read-outs -----------------------------------------------------------------------------------
    def sumo_poses(self) -> list[tuple[str, float, float, float, float]]:
        """(vid, x_front_m, y_front_m, angle_deg, speed_mps) as SUMO reports them (for tests and replay)."""
        gv = self._sim.vehicle
        return [(vid, *gv.getPosition(vid), gv.getAngle(vid), gv.getSpeed(vid)) for vid in gv.getIDList()]

    def front_pose(self, veh: Vehicle) -> tuple[float, float, float]:
        """The pose hmp sends to SUMO: front bumper (x_m, y_m) and SUMO angle (deg, 0 = north, clockwise)."""
        c, s = math.cos(veh.yaw), math.sin(veh.yaw)
        return veh.x + veh.rear_to_front * c, veh.y + veh.rear_to_front * s, (90.0 - math.degrees(veh.yaw)) % 360.0

    def vehicles(self) -> list[Vehicle]:
        return [self.host, *self.others]

    def background_states(self, radius_m: float | None = None) -> dict[str, tuple[float, float, float, float, float]]:
        """Background vehicles this step, vid -> (centre x_m, centre y_m, yaw_rad, v_mps, SUMO angle_deg):
        with ``radius_m`` every one whose centre may be that close to the host's; without, those that can
        be the nearest to it (and any within a car's reach). Empty without background."""
        if self.background is None:
            return {}
        bg = self.background
        return bg.states(bg.within(radius_m) if radius_m is not None else bg.candidates(self.params.geometry.length_m))

    def background_poses(self) -> list[tuple[str, float, float, float, float, float, float, float]]:
        """Every background vehicle this step: (vid, centre x, y, yaw, v, front x, y, SUMO angle)."""
        return [] if self.background is None else self.background.all_poses()

    def background_lanes(self, vids) -> dict[str, tuple[str, float, tuple[str, ...]]]:
        """For the privileged reference driver: each background vehicle's lane, position on it (m) and the
        lanes it will take next (internal junction lanes included) as SUMO plans them."""
        gv, out = self._sim.vehicle, {}
        for vid in vids:
            lane, pos = gv.getLaneID(vid), gv.getLanePosition(vid)
            links = gv.getNextLinks(vid)
            nxt = () if not links else tuple(x for x in (links[0][4], links[0][0]) if x)
            out[vid] = (lane, pos, nxt)
        return out

    def teleport(self, veh: Vehicle, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Put a vehicle's rear axle somewhere (tests: push the host off the road, force a crash)."""
        veh.x, veh.y, veh.yaw = x_m, y_m, yaw_rad
        veh.idx = veh.path.nearest_index(x_m, y_m)
        veh.idx, veh.s, veh.lateral = veh.path.track(x_m, y_m, veh.idx)


__all__ = ["BACKGROUND_ROLE", "BridgeParams", "SumoBridge", "StepOutcome", "Vehicle", "VehicleSpec"]

BACKGROUND_ROLE = ROLE
