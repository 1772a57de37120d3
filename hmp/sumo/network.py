"""Road-network geometry read with sumolib: lane shapes, lane chains through the junction's internal
lanes, and the drivable area (DESIGN §3). Read once per env; nothing here runs per step."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path as FsPath

import numpy as np

from hmp.input_errors import NetworkError

from .collision import DrivableArea, polyline_to_polygon


@dataclass(frozen=True)
class ChainSegment:
    lane_id: str
    start_m: float  # arclength of the lane's first point along the chain
    length_m: float  # geometric length of the lane's shape


class RoadNetwork:
    """A SUMO ``.net.xml`` read with sumolib, internal junction lanes included."""

    def __init__(self, net_file: str | FsPath) -> None:
        import sumolib  # deferred: sumolib is slow to import and only this module needs it

        self.net_file = FsPath(net_file)
        if not self.net_file.is_file():
            raise NetworkError(f"{self.net_file}: network file not found")
        try:
            self._net = sumolib.net.readNet(str(self.net_file), withInternal=True)
        except Exception as exc:  # sumolib raises whatever its XML parser raised
            raise NetworkError(f"{self.net_file}: not a readable SUMO network ({exc})") from None
        # Lanes by id. sumolib's getLane splits "EDGE_INDEX" and indexes the edge's lane list, so an
        # existing edge with a lane index it lacks raises IndexError and "S2C_-1" is the last lane.
        self._lanes = {lane.getID(): lane for edge in self._net.getEdges(withInternal=True)
                       for lane in edge.getLanes()}

    # --- lanes ---------------------------------------------------------------------------------------
    def has_lane(self, lane_id: str) -> bool:
        return lane_id in self._lanes

    def lane_ids(self) -> list[str]:
        return list(self._lanes)

    def _lane(self, lane_id: str):
        try:
            return self._lanes[lane_id]
        except (KeyError, TypeError):
            raise NetworkError(f"{self.net_file}: no lane {lane_id!r}") from None

    def edge_of(self, lane_id: str) -> str:
        return self._lane(lane_id).getEdge().getID()

    def has_edge(self, edge_id: str) -> bool:
        return isinstance(edge_id, str) and self._net.hasEdge(edge_id)

    def edges_connected(self, from_edge: str, to_edge: str) -> bool:
        """Some lane of ``from_edge`` has a connection to ``to_edge`` (SUMO can route a vehicle on)."""
        return to_edge in {e.getID() for e in self._net.getEdge(from_edge).getOutgoing()}

    def connected_prefix(self, edges: list[str]) -> tuple[str, ...]:
        """``edges`` with consecutive repeats merged, up to the first pair SUMO has no connection for (a
        scripted U-turn): the part of a scripted path a SUMO route can hold."""
        out: list[str] = []
        for e in edges:
            if out and e == out[-1]:
                continue
            if out and not self.edges_connected(out[-1], e):
                break
            out.append(e)
        return tuple(out)

    def lanes_ahead(self, lane_id: str, to_lane: str) -> list[str]:
        """The lanes from ``lane_id`` (a normal or an internal junction lane) to the next normal lane
        ``to_lane``, the internal lanes between included (sumolib lists each internal lane's connection
        to ``to_lane`` with the next internal lane as its via); [] if no connection leads there."""
        chain, lane = [lane_id], self._lane(lane_id)
        for _ in range(8):  # a junction has at most a few internal lanes in a row
            con = next((c for c in lane.getOutgoing() if c.getToLane().getID() == to_lane), None)
            if con is None:
                return []
            via = con.getViaLaneID()
            if not via:
                return chain + [to_lane]
            chain.append(via)
            lane = self._lane(via)
        return []

    def lane_shape(self, lane_id: str) -> np.ndarray:
        return np.asarray(self._lane(lane_id).getShape(), dtype=float)

    def _via_lanes(self, from_lane: str, to_lane: str) -> list[str]:
        """Internal lanes between two consecutive normal lanes (following internal-junction splits)."""
        lane = self._lane(from_lane)
        for con in lane.getOutgoing():
            if con.getToLane().getID() != to_lane:
                continue
            vias, via = [], con.getViaLaneID()
            while via:
                vias.append(via)
                nxt = [c for c in self._lane(via).getOutgoing() if c.getToLane().getID() == to_lane]
                via = nxt[0].getViaLaneID() if nxt else ""
            return vias
        raise NetworkError(f"{self.net_file}: no connection from lane {from_lane!r} to lane {to_lane!r}")

    def lane_chain(self, lane_ids: list[str]) -> tuple[np.ndarray, list[ChainSegment]]:
        """Centre line through consecutive lanes, with the junction's internal lanes inserted.

        Returns the polyline points (n, 2) and, per lane, where it starts along the chain.
        """
        for lid in lane_ids:
            if not self.has_lane(lid):
                raise NetworkError(f"{self.net_file}: no lane {lid!r}")
        full: list[str] = [lane_ids[0]]
        for a, b in zip(lane_ids, lane_ids[1:]):
            full += self._via_lanes(a, b) + [b]
        points: list[np.ndarray] = []
        segments: list[ChainSegment] = []
        s = 0.0
        for lid in full:
            shape = self.lane_shape(lid)
            if points and np.allclose(points[-1][-1], shape[0]):
                shape = shape[1:] if len(shape) > 1 else shape
                seg_pts = np.vstack([points[-1][-1:], shape])
            else:
                seg_pts = shape
                if points:  # a gap between lanes: bridge it straight
                    s += float(np.hypot(*(shape[0] - points[-1][-1])))
            length = float(np.hypot(*np.diff(seg_pts, axis=0).T).sum())
            segments.append(ChainSegment(lid, s, length))
            s += length
            points.append(shape)
        return np.vstack(points), segments

    # --- the drivable area ---------------------------------------------------------------------------
    def drivable_polygons(self) -> list[np.ndarray]:
        polys = []
        for edge in self._net.getEdges(withInternal=False):
            for lane in edge.getLanes():
                polys.append(polyline_to_polygon(np.asarray(lane.getShape(), float), lane.getWidth()))
        for node in self._net.getNodes():
            shape = node.getShape()
            if len(shape) >= 3:
                polys.append(np.asarray(shape, float))
        return polys

    def drivable_area(self, resolution_m: float = 0.2) -> DrivableArea:
        return DrivableArea.from_polygons(self.drivable_polygons(), resolution_m)

    def bounds(self) -> tuple[float, float, float, float]:
        (x0, y0), (x1, y1) = self._net.getBBoxXY()
        return float(x0), float(y0), float(x1), float(y1)
