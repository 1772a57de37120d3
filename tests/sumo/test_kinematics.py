"""Physics against known answers: pure pursuit, throttle/brake limits, PID (DESIGN §3)."""

import math

import numpy as np
import pytest

from hmp.sumo import RoadNetwork, Path
from hmp.sumo.kinematics import (LongitudinalLimits, PIDGains, PurePursuitParams, SpeedPID, VehicleGeometry,
                                 bicycle_step, lookahead_m, pure_pursuit_steer, throttle_brake_to_accel)

DT = 0.1
GEOM, LIM, PP = VehicleGeometry(), LongitudinalLimits(), PurePursuitParams()


def _lateral_errors(path: Path, s0: float, s1: float, v: float = 5.0,
                    lateral0: float = 0.0) -> list[tuple[float, float]]:
    """Drive the bicycle model at constant speed with pure pursuit from s0 to s1, starting ``lateral0`` to
    the left of the path: ``(s, lateral error)`` at the start and after every step."""
    x, y, yaw = path.pose_at(s0)
    x -= lateral0 * math.sin(yaw)
    y += lateral0 * math.cos(yaw)
    idx = path.nearest_index(x, y)
    idx, s, lat = path.track(x, y, idx)
    out = [(s, lat)]
    while s < s1:
        tx, ty = path.point_at(s + lookahead_m(v, PP))
        steer = pure_pursuit_steer(x, y, yaw, tx, ty, GEOM.wheelbase_m, GEOM.max_steer_rad)
        x, y, yaw, v = bicycle_step(x, y, yaw, v, 0.0, steer, GEOM.wheelbase_m, DT, LIM.v_max_mps)
        idx, s, lat = path.track(x, y, idx)
        out.append((s, lat))
    return out


def _track(path: Path, s0: float, s1: float, v: float = 5.0) -> float:
    """Max |lateral error| driving from s0 to s1 on the path."""
    return max(abs(lat) for _, lat in _lateral_errors(path, s0, s1, v)[1:])


@pytest.fixture(scope="module")
def host_route():
    net = RoadNetwork("sumo_net/intersection.net.xml")
    pts, segs = net.lane_chain(["S2C_1", "C2W_1"])
    return Path.from_points(pts), segs


def test_route_includes_internal_junction_lanes(host_route):
    _, segs = host_route
    ids = [s.lane_id for s in segs]
    assert ids[0] == "S2C_1" and ids[-1] == "C2W_1"
    assert any(i.startswith(":C_") for i in ids), ids


def test_pure_pursuit_tracks_straight_approach(host_route):
    path, _ = host_route
    assert _track(path, 100.0, 185.0) < 0.3


def test_pure_pursuit_converges_from_a_1m_offset(host_route):
    """From 1 m left of the lane's centre line the error falls under 5 cm within 10 m (the lookahead is 2 m
    at 5 m/s) and stays there to 30 m, without swinging more than 5 cm past the line."""
    path, _ = host_route
    errors = _lateral_errors(path, 100.0, 130.0, lateral0=1.0)
    assert errors[0][1] == pytest.approx(1.0, abs=1e-6)  # it really starts 1 m off
    later = [lat for s, lat in errors if s >= 110.0]
    assert len(later) >= 40 and max(abs(lat) for lat in later) < 0.05
    assert min(lat for _, lat in errors) > -0.05  # no overshoot past the line


def test_pure_pursuit_tracks_left_turn_arc_at_5mps(host_route):
    path, segs = host_route
    junction = [s for s in segs if s.lane_id.startswith(":")]
    s0, s1 = junction[0].start_m - 5.0, junction[-1].start_m + junction[-1].length_m + 5.0
    assert path.curvature_1pm[int(s0 / path.ds_m):int(s1 / path.ds_m)].max() > 0.05  # it really is a curve
    assert _track(path, s0, s1) < 0.3


def test_full_throttle_from_rest_matches_limit():
    a = throttle_brake_to_accel(1.0, LIM)
    assert a == pytest.approx(3.0)
    x, v = 0.0, 0.0
    for _ in range(20):  # 2 s
        x, _, _, v = bicycle_step(x, 0.0, 0.0, v, a, 0.0, GEOM.wheelbase_m, DT, LIM.v_max_mps)
    assert v == pytest.approx(6.0)
    assert x == pytest.approx(0.5 * 3.0 * 2.0**2)  # exact for constant acceleration
    for _ in range(100):
        x, _, _, v = bicycle_step(x, 0.0, 0.0, v, a, 0.0, GEOM.wheelbase_m, DT, LIM.v_max_mps)
    assert v == pytest.approx(LIM.v_max_mps)  # capped


def test_full_brake_from_10mps_matches_limit():
    a = throttle_brake_to_accel(-1.0, LIM)
    assert a == pytest.approx(-6.0)
    x, v, t = 0.0, 10.0, 0.0
    while v > 0.0:
        x, _, _, v = bicycle_step(x, 0.0, 0.0, v, a, 0.0, GEOM.wheelbase_m, DT, LIM.v_max_mps)
        t += DT
    assert t == pytest.approx(10.0 / 6.0, abs=DT)  # stops in v/a
    assert x == pytest.approx(10.0**2 / (2 * 6.0), abs=0.05)  # within v^2 / 2a
    x2, _, _, v2 = bicycle_step(x, 0.0, 0.0, 0.0, a, 0.0, GEOM.wheelbase_m, DT, LIM.v_max_mps)
    assert v2 == 0.0 and x2 == x  # never reverses


def test_action_is_clipped():
    assert throttle_brake_to_accel(7.0, LIM) == throttle_brake_to_accel(1.0, LIM)
    assert throttle_brake_to_accel(-3.0, LIM) == throttle_brake_to_accel(-1.0, LIM)


@pytest.mark.parametrize("target", [2.0, 6.0, 8.0])
def test_pid_settles_within_5_percent(target):
    pid = SpeedPID(PIDGains(), DT, -LIM.max_decel_mps2, LIM.max_accel_mps2)
    v, speeds = 0.0, []
    for _ in range(300):  # 30 s
        v = max(0.0, v + pid(target, v) * DT)
        speeds.append(v)
    settled = np.array(speeds[150:])  # the last 15 s
    assert np.all(np.abs(settled - target) <= 0.05 * target)
    assert max(speeds) <= 1.15 * target  # and no wild overshoot on the way
