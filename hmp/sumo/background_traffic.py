"""SUMO's own traffic around the host: vehicle types and flows that SUMO inserts and drives itself.

The host and the subtask vehicles are bridge-driven (``moveToXY`` every step). *Background* vehicles are
ordinary SUMO vehicles: SUMO inserts them from flows, and moves them with its car-following model
(Krauss by default, IDM selectable), its lane-change model (LC2013) and its junction right-of-way, with
SUMO's normal speed and lane-change modes. The scenario file names them (``background`` section,
:mod:`hmp.env.background_section`); this module holds their specification as data, writes the SUMO route file
and reads the vehicles back each step (:class:`BackgroundReader`).

Every background vehicle has the bridge's footprint (``VehicleGeometry``: 4.5 m x 1.8 m), so hmp's own
collision test, the observation's nearest vehicle and the replay treat it like any other car.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from .kinematics import VehicleGeometry

CAR_FOLLOW_MODELS = ("Krauss", "IDM")
BACKGROUND_COLOR = (150, 150, 150, 255)  # grey in sumo-gui and the replay
ROLE = "background"  # the role of a background vehicle in vehicle_poses(), episode files and FCD
ID_PREFIX = "bg"  # flow ids are bg<i>, so SUMO names the vehicles bg<i>.<n>


@dataclass(frozen=True)
class VType:
    """A SUMO vehicle type (``<vType>``). Defaults are SUMO's passenger-car defaults."""

    id: str
    car_follow_model: str = "Krauss"  # "Krauss" (SUMO's default) or "IDM"
    accel_mps2: float = 2.6
    decel_mps2: float = 4.5
    sigma: float = 0.5  # Krauss driver imperfection in [0, 1] (IDM has none; not written for IDM)
    tau_s: float = 1.0  # desired time headway
    min_gap_m: float = 2.5  # standstill gap to the leader
    speed_factor: float = 1.0  # multiplies the lane's speed limit (a per-vehicle draw with speed_dev)
    speed_dev: float = 0.1  # deviation of the speed factor, drawn per vehicle from SUMO's RNG
    # SUMO's maxSpeed: no vehicle of the type drives faster, whatever its lane's limit and speed factor.
    # None: the bridge's top speed (LongitudinalLimits.v_max_mps, 12 m/s), the bound of the observation box.
    max_speed_mps: float | None = None

    def __post_init__(self) -> None:
        if self.car_follow_model not in CAR_FOLLOW_MODELS:
            raise ValueError(f"car_follow_model {self.car_follow_model!r}: choose one of {list(CAR_FOLLOW_MODELS)}")


@dataclass(frozen=True)
class Flow:
    """A SUMO flow on a route of edges. Exactly one rate: ``vehs_per_hour`` (Poisson arrivals with that
    mean, SUMO's ``period="exp(rate)"``) or ``probability_per_s`` (an insertion attempt each second with
    that probability, SUMO's ``probability``)."""

    route: tuple[str, ...]  # edge ids, consecutive edges connected in the network
    vtype: str
    vehs_per_hour: float | None = None
    probability_per_s: float | None = None
    depart_lane: str = "best"  # SUMO's departLane
    depart_speed: str = "max"  # SUMO's departSpeed

    def __post_init__(self) -> None:
        if (self.vehs_per_hour is None) == (self.probability_per_s is None):
            raise ValueError("a flow needs exactly one of vehs_per_hour and probability_per_s")


@dataclass(frozen=True)
class BackgroundSpec:
    """One named density: its flows and how an episode starts with them.

    ``warmup_s``: SUMO runs the flows this long after every reload before the host and the subtask
    vehicles are placed, so the episode starts with traffic on the road. ``spawn_clearance_m``: at that
    moment every background vehicle within this distance (front bumper to the vehicle's rear axle) of a
    bridge-driven vehicle's start is removed, so nothing starts overlapping or too close to stop.
    A density without flows is no background at all (``none``: the paper's scenario)."""

    name: str
    vtypes: tuple[VType, ...] = ()
    flows: tuple[Flow, ...] = ()
    warmup_s: float = 40.0
    spawn_clearance_m: float = 30.0

    @property
    def active(self) -> bool:
        return bool(self.flows)


NO_BACKGROUND = BackgroundSpec("none")


def max_speed_of(vtype: VType, default_max_speed_mps: float) -> float:
    """The top speed SUMO allows ``vtype``'s vehicles: its own ``max_speed_mps``, else the default."""
    return default_max_speed_mps if vtype.max_speed_mps is None else vtype.max_speed_mps


def route_file_xml(spec: BackgroundSpec, geometry: VehicleGeometry, default_max_speed_mps: float) -> str:
    """The SUMO route file of ``spec``: one ``<vType>`` per type (hmp's footprint, grey, ``maxSpeed`` from
    :func:`max_speed_of`), one ``<route>`` and ``<flow>`` per flow, flows from time 0 with SUMO's default
    end (24 h)."""
    color = ",".join(str(c) for c in BACKGROUND_COLOR[:3])
    out = ['<?xml version="1.0" encoding="UTF-8"?>', f"<!-- hmp background traffic, density {spec.name!r} -->",
           "<routes>"]
    for t in spec.vtypes:
        attrs = {"id": t.id, "carFollowModel": t.car_follow_model, "accel": t.accel_mps2, "decel": t.decel_mps2,
                 "tau": t.tau_s, "minGap": t.min_gap_m, "speedFactor": t.speed_factor, "speedDev": t.speed_dev,
                 "maxSpeed": max_speed_of(t, default_max_speed_mps), "length": geometry.length_m,
                 "width": geometry.width_m, "color": color}
        if t.car_follow_model == "Krauss":
            attrs["sigma"] = t.sigma
        out.append("    <vType " + _attrs(attrs) + "/>")
    for i, f in enumerate(spec.flows):
        out.append(f'    <route id="{ID_PREFIX}r{i}" edges={quoteattr(" ".join(f.route))}/>')
        rate = ({"period": f"exp({f.vehs_per_hour / 3600.0!r})"} if f.vehs_per_hour is not None
                else {"probability": f.probability_per_s})
        out.append("    <flow " + _attrs({"id": f"{ID_PREFIX}{i}", "type": f.vtype, "route": f"{ID_PREFIX}r{i}",
                                          "begin": 0, **rate, "departLane": f.depart_lane,
                                          "departSpeed": f.depart_speed}) + "/>")
    out.append("</routes>\n")
    return "\n".join(out)


def _attrs(d: dict) -> str:
    return " ".join(f"{k}={quoteattr(str(v))}" for k, v in d.items())


class BackgroundReader:
    """The background vehicles after a simulation step, read with plain getters (faster than
    subscriptions under libsumo): every front position each step; angle and speed only where a caller
    asks (:meth:`states`), once per vehicle and step.

    SUMO positions are front bumpers; states are body centres, as the bridge's own vehicles' are. A body
    centre lies ``half_length`` behind the front, so the vehicle whose centre is nearest to the host is
    among those whose front is within twice that of the nearest front (:meth:`candidates`)."""

    __slots__ = ("own", "half_length", "vehicle", "ids", "fronts", "front_dist", "_detail")

    def __init__(self, own_ids: set[str], geometry: VehicleGeometry, vehicle) -> None:
        self.own = own_ids
        self.vehicle = vehicle  # the session's vehicle domain: libsumo.vehicle or a TraCI connection's
        self.half_length = geometry.length_m / 2.0
        self.clear()

    def clear(self) -> None:
        self.ids: list[str] = []
        self.fronts: list[tuple[float, float]] = []
        self.front_dist: list[float] = []
        self._detail: dict[str, tuple[float, float, float, float, float]] = {}

    def read(self, x_m: float, y_m: float) -> None:
        """Every background vehicle's front position and its distance to (x_m, y_m) (the host's centre)."""
        own, gv = self.own, self.vehicle
        gp = gv.getPosition
        self.ids = [v for v in gv.getIDList() if v not in own]
        self.fronts = [gp(v) for v in self.ids]
        self.front_dist = [math.hypot(fx - x_m, fy - y_m) for fx, fy in self.fronts]
        self._detail = {}

    def candidates(self, reach_m: float) -> list[str]:
        """The vehicles that can be the nearest one (by centre) or whose centre is within ``reach_m``."""
        if not self.ids:
            return []
        limit = max(min(self.front_dist) + 2.0 * self.half_length, reach_m + self.half_length) + 1e-6
        return [vid for vid, d in zip(self.ids, self.front_dist) if d <= limit]

    def within(self, radius_m: float) -> list[str]:
        """The vehicles whose centre can be within ``radius_m`` (front within radius + half length)."""
        limit = radius_m + self.half_length + 1e-6
        return [vid for vid, d in zip(self.ids, self.front_dist) if d <= limit]

    def states(self, vids) -> dict[str, tuple[float, float, float, float, float]]:
        """vid -> (centre x_m, centre y_m, yaw_rad, v_mps, SUMO angle_deg) of ``vids`` (read once per step)."""
        gv, hl, detail, out = self.vehicle, self.half_length, self._detail, {}
        index = None
        for vid in vids:
            d = detail.get(vid)
            if d is None:
                if index is None:
                    index = {v: i for i, v in enumerate(self.ids)}
                fx, fy = self.fronts[index[vid]]
                angle = gv.getAngle(vid)
                yaw = math.radians(90.0 - angle)
                d = detail[vid] = (fx - hl * math.cos(yaw), fy - hl * math.sin(yaw), math.remainder(yaw, math.tau),
                                   gv.getSpeed(vid), angle % 360.0)
            out[vid] = d
        return out

    def all_poses(self) -> list[tuple[str, float, float, float, float, float, float, float]]:
        """Every background vehicle: (vid, centre x, centre y, yaw, v, front x, front y, SUMO angle) (for
        recording; reads the angle and speed of the far ones too)."""
        st = self.states(self.ids)
        return [(vid, *st[vid][:4], fx, fy, st[vid][4]) for vid, (fx, fy) in zip(self.ids, self.fronts)]


__all__ = ["BACKGROUND_COLOR", "BackgroundReader", "BackgroundSpec", "CAR_FOLLOW_MODELS", "Flow", "ID_PREFIX",
           "NO_BACKGROUND", "ROLE", "VType", "max_speed_of", "route_file_xml"]
