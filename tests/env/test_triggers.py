"""Trigger geometry and timing (hmp.env.triggers) against hand-made cases and closed forms."""

import math

import numpy as np
import pytest

from hmp.env.triggers import EpisodeTrigger, conflict_point, route_offsets, travel_time_s
from hmp.sumo import LongitudinalLimits, Path, PIDGains


def _line(x0, y0, x1, y1):
    return Path.from_points([[x0, y0], [x1, y1]], 0.25)


def test_conflict_of_crossing_paths_is_their_intersection():
    route = _line(0, -50, 0, 50)  # northbound
    path = _line(-30, 10, 30, 10)  # eastbound, crosses at (0, 10)
    route_m, path_m = conflict_point(route, path)
    assert route_m == pytest.approx(60.0, abs=0.05) and path_m == pytest.approx(30.0, abs=0.05)
    oblique = _line(-20, -10, 20, 30)  # 45 degrees, crosses at (0, 10)
    route_m, path_m = conflict_point(route, oblique)
    assert route_m == pytest.approx(60.0, abs=0.05) and path_m == pytest.approx(20 * math.sqrt(2), abs=0.05)


def test_a_merging_path_meets_where_it_joins_and_parallel_paths_never():
    route = _line(0, 0, 0, 100)
    merge = Path.from_points([[3.5, 0], [3.5, 20], [0, 40], [0, 100]], 0.25)
    route_m, path_m = conflict_point(route, merge)
    assert 38.0 < route_m <= 40.5 and 40.0 < path_m < 45.0
    assert conflict_point(route, _line(3.5, 0, 3.5, 100)) is None
    assert conflict_point(route, _line(-10, 150, 10, 150)) is None  # crosses the route's extension only


def test_route_offsets_sign_and_arclength():
    s, lat, inside = route_offsets(_line(0, 0, 100, 0), np.array([[10, 2], [50, -3], [120, 0]]))
    assert s[:2].tolist() == pytest.approx([10, 50]) and lat[:2].tolist() == pytest.approx([2, -3])
    assert inside.tolist() == [True, True, False]


def test_travel_time_matches_constant_acceleration_then_cruise():
    n, ds = 2000, 0.25
    lim = LongitudinalLimits()
    bang = PIDGains(kp=10.0, ki=0.0, kd=0.0)  # kp * dt = 1: full 3 m/s^2, then exactly the set speed
    t = travel_time_s([100.0] * n, ds, 0.0, 100.0, 6.0, bang, lim, 0.1)
    # 2 s to reach 6 m/s over 6 m, then 94 m at 6 m/s: 17.67 s (one 0.1 s step of resolution)
    assert t == pytest.approx(2.0 + 94.0 / 6.0, abs=0.11)
    assert travel_time_s([100.0] * n, ds, 50.0, 40.0, 6.0, bang, lim, 0.1) == 0.0  # already there
    assert math.isinf(travel_time_s([0.0] * n, ds, 0.0, 10.0, 6.0, bang, lim, 0.1))  # a zero profile: never


def test_arrival_trigger_fires_on_time_to_arrival_or_distance():
    t = EpisodeTrigger("v", "time_to_arrival", point_m=100.0, threshold_s=5.0, min_distance_m=10.0, speed_floor_mps=1.0)
    assert not t.fires(0.0, 50.0, 5.0)  # 50 m at 5 m/s: 10 s
    assert t.fires(0.0, 75.0, 5.0)  # 25 m at 5 m/s: 5 s
    assert not t.fires(0.0, 80.0, 0.0)  # stopped 20 m away: 20 s at the 1 m/s floor
    assert t.fires(0.0, 90.0, 0.0)  # within 10 m
    gap = EpisodeTrigger("v", "time_gap", point_m=40.0, threshold_s=2.0, min_distance_m=3.0, speed_floor_mps=1.0)
    assert not gap.fires(0.0, 25.0, 5.0) and gap.fires(0.0, 31.0, 5.0) and gap.fires(0.0, 37.5, 0.0)
    pos = EpisodeTrigger("v", "position", point_m=30.0)
    assert not pos.fires(29.9, 40.0, 5.0) and pos.fires(30.0, 33.6, 5.0)  # the rear axle counts
