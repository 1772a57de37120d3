"""Geometry against hand-made cases, and collisions seen by the bridge and by SUMO (DESIGN §3)."""

import math

import pytest

from hmp.sumo.collision import obb_corners, obb_overlap


@pytest.mark.parametrize("a,b,expected", [
    ((0, 0, 0, 2, 1), (3.9, 0, 0, 2, 1), True),  # end to end, 0.1 m overlap
    ((0, 0, 0, 2, 1), (4.1, 0, 0, 2, 1), False),  # 0.1 m gap
    ((0, 0, 0, 2, 1), (0, 1.9, 0, 2, 1), True),  # side by side, overlapping
    ((0, 0, 0, 2, 1), (0, 2.1, 0, 2, 1), False),  # side by side, 0.1 m apart: SUMO misses this class
    ((0, 0, 0, 2, 1), (3.5, 3.5, math.pi / 4, 2, 1), False),  # rotated, rear corners 0.8 m clear
    ((0, 0, 0, 2, 1), (2.5, 2.5, math.pi / 4, 2, 1), True),  # rotated, rear-right corner at (1.79, 0.38): inside
    ((0, 0, 0, 2, 1), (2.2, 1.2, math.pi / 4, 2, 1), True),  # rotated corner inside
    ((0, 0, math.pi / 2, 2, 1), (1.5, 0, 0, 2, 1), True),  # T-bone
    ((0, 0, math.pi / 2, 2, 1), (3.1, 0, 0, 2, 1), False),
    ((10, 10, 0.3, 2.25, 0.9), (10, 10, 2.0, 2.25, 0.9), True),  # same centre
])
def test_obb_hand_made_cases(a, b, expected):
    assert obb_overlap(a, b) is expected
    assert obb_overlap(b, a) is expected  # symmetric


def test_obb_corners_are_where_they_should_be():
    c = obb_corners(1.0, 2.0, math.pi / 2, 2.0, 1.0)  # facing north
    assert c[0] == pytest.approx([0.0, 4.0])  # front-left
    assert c[2] == pytest.approx([2.0, 0.0])  # rear-right


def test_host_pushed_off_road_is_a_collision(make_env):
    env = make_env(presence=0.0)
    env.reset(seed=0)
    h = env.bridge.host
    x, y, yaw = h.x, h.y, h.yaw
    env.bridge.teleport(h, x + 12.0, y, yaw)  # 12 m east of the south arm's left lane: the SE building
    _, r, term, trunc, info = env.step([0.0])
    assert term and not trunc
    assert info["collision"] and info["collision_kind"] == "offroad"
    assert info["r_col"] == -100.0 and r == pytest.approx(-100.0 + info["r_vel"] + info["r_living"])


def test_host_on_the_road_is_not_off_road(make_env):
    env = make_env(presence=0.0)
    env.reset(seed=0)
    for _ in range(50):
        _, _, term, _, info = env.step([1.0])
        assert not info["collision"]


def test_crash_forced_in_the_junction_seen_by_bridge_and_sumo(make_env):
    env = make_env(presence={"left_turn": 1.0, "lane_change": 0.0, "u_turn": 0.0}, move_probability=0.0)
    env.reset(seed=0)
    b = env.bridge
    h, o = b.host, b.others[0]
    i_other = o.path.nearest_index(-1.75, 0.5)  # its front bumper at (-1.75, -3.1), across the host
    hits = []
    for _ in range(3):  # SUMO reports a moveToXY-placed crash a step later than hmp does
        b.teleport(h, *h.path.pose_at(200.0))  # rear axle 11 m past the stop line, mid-turn
        b.teleport(o, *o.path.pose_at(o.path.s_m[i_other]))
        hits.append(b.step(0.0))
    assert all(out.collision == "vehicle" and out.collided_with == "left_turn" for out in hits)
    assert any(out.sumo_collision for out in hits)
