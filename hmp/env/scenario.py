"""The declarative scenario (DESIGN §2): network, host route, zones and subtask vehicles.

A YAML file maps onto the frozen dataclasses below. Every field is checked: a missing field, an unknown
key, a wrong type or a lane the network does not have raises :class:`ScenarioError` naming the file and
the field (``intersection.yaml: subtasks.left_turn.vehicle.speed_mps: ...``).

Positions are ``{lane: LANE_ID, pos_m: P}``: P metres from the lane's start; a negative P counts back from
the lane's end (SUMO's convention), and ``pos_m: end`` is the lane's end. A range is ``[lo, hi]`` (drawn
uniformly per episode) or a single number.

A moving vehicle's ``trigger`` says when it sets off (absent: at once). Three kinds (docs/scenario.md):

- ``{kind: position, lane, pos_m}`` (or the v0 shorthand ``{lane, pos_m}``): when the host's rear axle
  passes that point of its route;
- ``{kind: time_to_arrival, offset_s: R, min_distance_m: D, speed_floor_mps: F}``: when the host's time
  to arrival at the *conflict point* (where the vehicle's path first crosses the host's route), at its
  current speed floored at F, falls to the vehicle's own travel time to that point plus an offset drawn
  from R; at the latest when the host's front is D metres from the conflict point;
- ``{kind: time_gap, gap_s: R, min_distance_m: D, speed_floor_mps: F}``: when the host's time gap to the
  waiting vehicle (along the host's route, front bumper to rear bumper, over max(speed, F)) falls below
  a threshold drawn from R; at the latest when that gap is D metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from hmp.config import yaml_problem
from hmp.input_errors import ScenarioError
from hmp.sumo.background_traffic import BackgroundSpec

from .background_section import DEFAULT_DENSITY, parse_background


@dataclass(frozen=True)
class LanePos:
    lane: str
    pos_m: float | str  # float, negative from the end, or "end"


@dataclass(frozen=True)
class Range:
    lo: float
    hi: float

    def sample(self, rng) -> float:
        return float(self.lo) if self.hi == self.lo else float(rng.uniform(self.lo, self.hi))


@dataclass(frozen=True)
class Leg:
    """Part of a scripted path: a chain of lanes from ``from_m`` on the first to ``to_m`` on the last."""

    lanes: tuple[str, ...]
    from_m: float | str | None = None
    to_m: float | str | None = None


@dataclass(frozen=True)
class PositionTrigger:
    """Sets off when the host's rear axle passes ``at`` on its route (scenario v0)."""

    at: LanePos
    kind = "position"


@dataclass(frozen=True)
class ArrivalTrigger:
    """Sets off when the host's time to arrival at the conflict point, d / max(v, floor), falls to the
    vehicle's own travel time to it plus ``offset_s`` (drawn per episode; > 0: the host would arrive
    that much after the vehicle), or when d <= ``min_distance_m`` (d: host front to conflict point)."""

    offset_s: Range
    min_distance_m: float
    speed_floor_mps: float
    kind = "time_to_arrival"


@dataclass(frozen=True)
class GapTrigger:
    """Sets off when the host's time gap to the waiting vehicle, g / max(v, floor), falls below ``gap_s``
    (drawn per episode), or when g <= ``min_distance_m`` (g: host front to vehicle rear along the route)."""

    gap_s: Range
    min_distance_m: float
    speed_floor_mps: float
    kind = "time_gap"


Trigger = PositionTrigger | ArrivalTrigger | GapTrigger
TRIGGER_KINDS = ("position", "time_to_arrival", "time_gap")


@dataclass(frozen=True)
class OtherVehicle:
    legs: tuple[Leg, ...]  # consecutive legs are joined by a smooth curve (lane change, U-turn)
    start_m: Range  # rear-axle arclength along the path at reset
    speed_mps: Range  # PID set point once moving
    trigger: Trigger | None = None  # when a moving vehicle sets off (None: at once)


@dataclass(frozen=True)
class Subtask:
    name: str
    zone_end: LanePos  # the host has passed the zone when its progress reaches this point
    vehicle: OtherVehicle
    presence_probability: float = 0.5  # test/eval stages: the subtask appears with this probability
    move_probability: float = 0.5  # a present subtask's vehicle moves with this probability, else stays put


@dataclass(frozen=True)
class HostSpec:
    lanes: tuple[str, ...]
    start: LanePos
    goal: LanePos
    start_speed_mps: float = 0.0


@dataclass(frozen=True)
class Scenario:
    file: Path
    net_file: Path
    sumocfg: Path
    host: HostSpec
    subtasks: tuple[Subtask, ...]
    # named densities of SUMO's own background traffic (hmp.env.background_section); "none" is always there
    background: dict[str, BackgroundSpec] = field(default_factory=lambda: parse_background(None, None))

    @property
    def subtask_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.subtasks)

    def background_density(self, name: str | None) -> BackgroundSpec:
        """The density ``name`` (None: ``none``); ScenarioError naming the ones this file has."""
        name = DEFAULT_DENSITY if name is None else name
        if name not in self.background:
            raise ScenarioError(f"{self.file}: background: no density {name!r}; this scenario has "
                                f"{sorted(self.background)}")
        return self.background[name]


# --- parsing ------------------------------------------------------------------------------------------
class _Reader:
    def __init__(self, file: Path) -> None:
        self.file = file

    def fail(self, field: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.file}: {field}: {msg}")

    def mapping(self, obj: Any, field: str, required: set[str], optional: set[str] = frozenset()) -> dict:
        if not isinstance(obj, dict):
            raise self.fail(field, f"expected a mapping, got {type(obj).__name__}")
        unknown = set(obj) - required - set(optional)
        if unknown:
            raise self.fail(field, f"unknown key(s) {sorted(map(str, unknown))}; allowed: {sorted(required | set(optional))}")
        missing = required - set(obj)
        if missing:
            raise self.fail(field, f"missing field(s) {sorted(missing)}")
        return obj

    def number(self, obj: Any, field: str, lo: float | None = None, hi: float | None = None) -> float:
        if isinstance(obj, bool) or not isinstance(obj, (int, float)):
            raise self.fail(field, f"expected a number, got {obj!r}")
        if (lo is not None and obj < lo) or (hi is not None and obj > hi):
            raise self.fail(field, f"{obj} is outside [{lo}, {hi}]")
        return float(obj)

    def range(self, obj: Any, field: str, lo: float | None = None) -> Range:
        if isinstance(obj, list):
            if len(obj) != 2:
                raise self.fail(field, f"a range is [lo, hi], got {obj!r}")
            a, b = (self.number(v, field, lo) for v in obj)
            if a > b:
                raise self.fail(field, f"range [{a}, {b}] has lo > hi")
            return Range(a, b)
        v = self.number(obj, field, lo)
        return Range(v, v)

    def pos(self, obj: Any, field: str) -> float | str:
        if obj == "end":
            return "end"
        return self.number(obj, f"{field}")

    def lanes(self, obj: Any, field: str) -> tuple[str, ...]:
        if not isinstance(obj, list) or not obj or not all(isinstance(x, str) for x in obj):
            raise self.fail(field, f"expected a non-empty list of lane ids, got {obj!r}")
        return tuple(obj)

    def trigger(self, obj: Any, field: str) -> Trigger:
        if not isinstance(obj, dict):
            raise self.fail(field, f"expected a mapping, got {type(obj).__name__}")
        kind = obj.get("kind", "position")  # v0 shorthand: {lane, pos_m}
        if kind == "position":
            m = self.mapping(obj, field, {"lane", "pos_m"}, {"kind"})
            return PositionTrigger(self.lane_pos({k: m[k] for k in ("lane", "pos_m")}, field))
        common = {"min_distance_m", "speed_floor_mps"}
        if kind == "time_to_arrival":
            m = self.mapping(obj, field, {"kind", "offset_s", *common})
            return ArrivalTrigger(self.range(m["offset_s"], f"{field}.offset_s"),
                                  self.number(m["min_distance_m"], f"{field}.min_distance_m", 0.0),
                                  self.number(m["speed_floor_mps"], f"{field}.speed_floor_mps", 0.01))
        if kind == "time_gap":
            m = self.mapping(obj, field, {"kind", "gap_s", *common})
            return GapTrigger(self.range(m["gap_s"], f"{field}.gap_s", 0.0),
                              self.number(m["min_distance_m"], f"{field}.min_distance_m", 0.0),
                              self.number(m["speed_floor_mps"], f"{field}.speed_floor_mps", 0.01))
        raise self.fail(f"{field}.kind", f"unknown trigger kind {kind!r}; known: {list(TRIGGER_KINDS)}")

    def lane_pos(self, obj: Any, field: str) -> LanePos:
        m = self.mapping(obj, field, {"lane", "pos_m"})
        if not isinstance(m["lane"], str):
            raise self.fail(f"{field}.lane", f"expected a lane id, got {m['lane']!r}")
        return LanePos(m["lane"], self.pos(m["pos_m"], f"{field}.pos_m"))

    def path_file(self, obj: Any, field: str) -> Path:
        if not isinstance(obj, str):
            raise self.fail(field, f"expected a file path, got {obj!r}")
        p = (self.file.parent / obj).resolve()
        if not p.is_file():
            raise self.fail(field, f"file not found: {p}")
        return p


def load_scenario(file: str | Path) -> Scenario:
    """Read and check a scenario file (structure only; :func:`check_against_network` checks lanes)."""
    file = Path(file)
    if not file.is_file():
        raise ScenarioError(f"{file}: scenario file not found")
    try:
        raw = yaml.safe_load(file.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{file}: not valid YAML ({yaml_problem(exc)})") from None
    r = _Reader(file)
    top = r.mapping(raw, "(top level)", {"network", "host", "subtasks"}, {"background"})
    net = r.mapping(top["network"], "network", {"net_file", "sumocfg"})
    h = r.mapping(top["host"], "host", {"lanes", "start", "goal"}, {"start_speed_mps"})
    host = HostSpec(
        lanes=r.lanes(h["lanes"], "host.lanes"),
        start=r.lane_pos(h["start"], "host.start"),
        goal=r.lane_pos(h["goal"], "host.goal"),
        start_speed_mps=r.number(h.get("start_speed_mps", 0.0), "host.start_speed_mps", 0.0),
    )
    subs_raw = top["subtasks"]
    if not isinstance(subs_raw, dict) or not subs_raw:
        raise r.fail("subtasks", "expected a mapping of subtask name -> definition")
    subtasks = []
    for name, s_raw in subs_raw.items():
        f = f"subtasks.{name}"
        s = r.mapping(s_raw, f, {"zone_end", "vehicle"}, {"presence_probability", "move_probability"})
        v = r.mapping(s["vehicle"], f"{f}.vehicle", {"legs", "start_m", "speed_mps"}, {"trigger"})
        if not isinstance(v["legs"], list) or not v["legs"]:
            raise r.fail(f"{f}.vehicle.legs", "expected a non-empty list of legs")
        legs = []
        for i, leg_raw in enumerate(v["legs"]):
            lf = f"{f}.vehicle.legs[{i}]"
            leg = r.mapping(leg_raw, lf, {"lanes"}, {"from_m", "to_m"})
            legs.append(Leg(r.lanes(leg["lanes"], f"{lf}.lanes"),
                            None if "from_m" not in leg else r.pos(leg["from_m"], f"{lf}.from_m"),
                            None if "to_m" not in leg else r.pos(leg["to_m"], f"{lf}.to_m")))
        subtasks.append(Subtask(
            name=str(name),
            zone_end=r.lane_pos(s["zone_end"], f"{f}.zone_end"),
            vehicle=OtherVehicle(
                legs=tuple(legs),
                start_m=r.range(v["start_m"], f"{f}.vehicle.start_m", 0.0),
                speed_mps=r.range(v["speed_mps"], f"{f}.vehicle.speed_mps", 0.0),
                trigger=None if v.get("trigger") is None else r.trigger(v["trigger"], f"{f}.vehicle.trigger"),
            ),
            presence_probability=r.number(s.get("presence_probability", 0.5), f"{f}.presence_probability", 0.0, 1.0),
            move_probability=r.number(s.get("move_probability", 0.5), f"{f}.move_probability", 0.0, 1.0),
        ))
    return Scenario(file=file, net_file=r.path_file(net["net_file"], "network.net_file"),
                    sumocfg=r.path_file(net["sumocfg"], "network.sumocfg"), host=host, subtasks=tuple(subtasks),
                    background=parse_background(r, top.get("background")))


def scenario_lane_fields(sc: Scenario) -> list[tuple[str, str]]:
    """Every (field, lane id) the scenario names, for checking against the network."""
    out = [(f"host.lanes[{i}]", lane) for i, lane in enumerate(sc.host.lanes)]
    out += [("host.start.lane", sc.host.start.lane), ("host.goal.lane", sc.host.goal.lane)]
    for s in sc.subtasks:
        f = f"subtasks.{s.name}"
        out.append((f"{f}.zone_end.lane", s.zone_end.lane))
        for i, leg in enumerate(s.vehicle.legs):
            out += [(f"{f}.vehicle.legs[{i}].lanes", lane) for lane in leg.lanes]
        if isinstance(s.vehicle.trigger, PositionTrigger):
            out.append((f"{f}.vehicle.trigger.lane", s.vehicle.trigger.at.lane))
    return out
