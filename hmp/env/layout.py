"""A scenario laid onto its network: concrete paths and arclengths (computed once per env)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hmp.sumo import NetworkError, Path, RoadNetwork, hermite_join

from .background_section import background_edge_fields
from .scenario import ArrivalTrigger, LanePos, Leg, PositionTrigger, Scenario, ScenarioError, Subtask, scenario_lane_fields
from .triggers import conflict_point

PATH_SPACING_M = 0.25


@dataclass(frozen=True)
class SubtaskLayout:
    spec: Subtask
    path: Path
    route_edge: str
    zone_end_m: float  # along the host route
    trigger_m: float | None  # a position trigger's point along the host route (rear axle)
    conflict: tuple[float, float] | None  # where the path first meets the host route: (route m, path m)
    route_edges: tuple[str, ...] = ()  # its path's edges as far as SUMO connects them (background traffic)


@dataclass(frozen=True)
class Layout:
    host_path: Path
    host_route_edge: str
    start_m: float
    goal_m: float
    subtasks: tuple[SubtaskLayout, ...]
    host_route_edges: tuple[str, ...] = ()  # the host route's edges (its SUMO route with background traffic)


def _pos_on_chain(segments, lp: LanePos, field: str, sc: Scenario) -> float:
    for seg in segments:
        if seg.lane_id == lp.lane:
            return _pos_on_lane(seg.start_m, seg.length_m, lp.pos_m, field, sc)
    raise ScenarioError(f"{sc.file}: {field}.lane: lane {lp.lane!r} is not on this route "
                        f"({[s.lane_id for s in segments if not s.lane_id.startswith(':')]})")


def _pos_on_lane(start_m: float, length_m: float, pos: float | str, field: str, sc: Scenario) -> float:
    p = length_m if pos == "end" else (float(pos) if float(pos) >= 0 else length_m + float(pos))
    if not 0.0 <= p <= length_m + 1e-9:
        raise ScenarioError(f"{sc.file}: {field}.pos_m: {pos} is outside the lane (length {length_m:.2f} m)")
    return start_m + p


def _leg_points(net: RoadNetwork, leg: Leg, field: str, sc: Scenario) -> np.ndarray:
    pts, segs = net.lane_chain(list(leg.lanes))
    chain = Path.from_points(pts, PATH_SPACING_M)
    first, last = segs[0], segs[-1]
    a = first.start_m if leg.from_m is None else _pos_on_lane(first.start_m, first.length_m, leg.from_m, f"{field}.from_m", sc)
    b = last.start_m + last.length_m if leg.to_m is None else _pos_on_lane(last.start_m, last.length_m, leg.to_m, f"{field}.to_m", sc)
    if b - a < 1.0:
        raise ScenarioError(f"{sc.file}: {field}: the leg is shorter than 1 m (from {a:.1f} to {b:.1f} m)")
    ia, ib = int(round(a / chain.ds_m)), int(round(b / chain.ds_m))
    return chain.xy[ia:ib + 1]


def _check_background_routes(sc: Scenario, net: RoadNetwork) -> None:
    for field, route in background_edge_fields(sc.background):
        for e in route:
            if not net.has_edge(e):
                raise ScenarioError(f"{sc.file}: {field}: edge {e!r} does not exist in {net.net_file.name}")
        for a, b in zip(route, route[1:]):
            if not net.edges_connected(a, b):
                raise ScenarioError(f"{sc.file}: {field}: no connection from edge {a!r} to {b!r} in {net.net_file.name}")


def build_layout(sc: Scenario, net: RoadNetwork) -> Layout:
    for field, lane in scenario_lane_fields(sc):
        if not net.has_lane(lane):
            raise ScenarioError(f"{sc.file}: {field}: lane {lane!r} does not exist in {net.net_file.name}")
    _check_background_routes(sc, net)
    try:
        pts, segs = net.lane_chain(list(sc.host.lanes))
    except NetworkError as exc:
        raise ScenarioError(f"{sc.file}: host.lanes: {exc}") from None
    host_path = Path.from_points(pts, PATH_SPACING_M)
    start_m = _pos_on_chain(segs, sc.host.start, "host.start", sc)
    goal_m = _pos_on_chain(segs, sc.host.goal, "host.goal", sc)
    if goal_m <= start_m:
        raise ScenarioError(f"{sc.file}: host.goal: the goal ({goal_m:.1f} m) is not after the start ({start_m:.1f} m)")
    subs = []
    for s in sc.subtasks:
        f = f"subtasks.{s.name}"
        parts: list[np.ndarray] = []
        try:
            for i, leg in enumerate(s.vehicle.legs):
                p = _leg_points(net, leg, f"{f}.vehicle.legs[{i}]", sc)
                if parts:  # join the previous leg's end pose to this leg's start pose
                    q = parts[-1]
                    h0 = float(np.arctan2(*(q[-1] - q[-2])[::-1]))
                    h1 = float(np.arctan2(*(p[1] - p[0])[::-1]))
                    parts.append(hermite_join(q[-1], h0, p[0], h1)[1:-1])
                parts.append(p)
        except NetworkError as exc:
            raise ScenarioError(f"{sc.file}: {f}.vehicle.legs: {exc}") from None
        path = Path.from_points(np.vstack(parts), PATH_SPACING_M)
        if s.vehicle.start_m.hi > path.length_m:
            raise ScenarioError(f"{sc.file}: {f}.vehicle.start_m: {s.vehicle.start_m.hi} is beyond the path's "
                                f"length ({path.length_m:.1f} m)")
        trig = (_pos_on_chain(segs, s.vehicle.trigger.at, f"{f}.vehicle.trigger", sc)
                if isinstance(s.vehicle.trigger, PositionTrigger) else None)
        conflict = conflict_point(host_path, path)
        if conflict is None and isinstance(s.vehicle.trigger, ArrivalTrigger):
            raise ScenarioError(f"{sc.file}: {f}.vehicle.trigger: kind time_to_arrival needs a conflict point, but the "
                                "vehicle's path never meets the host's route")
        subs.append(SubtaskLayout(spec=s, path=path, route_edge=s.vehicle.legs[0].lanes[0].rsplit("_", 1)[0],
                                  zone_end_m=_pos_on_chain(segs, s.zone_end, f"{f}.zone_end", sc), trigger_m=trig,
                                  conflict=conflict, route_edges=net.connected_prefix(
                                      [net.edge_of(lane) for leg in s.vehicle.legs for lane in leg.lanes])))
    return Layout(host_path=host_path, host_route_edge=sc.host.lanes[0].rsplit("_", 1)[0], start_m=start_m,
                  goal_m=goal_m, subtasks=tuple(subs),
                  host_route_edges=net.connected_prefix([net.edge_of(lane) for lane in sc.host.lanes]))
