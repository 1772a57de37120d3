"""SUMO's own background traffic (hmp.env.background_section): reproducible per seed, seen by the observation and the
collision test, and driven by SUMO with the host in view: followers brake for it, minor-road traffic yields
to it. Without it (the default `none`) SUMO holds the bridge's vehicles only."""

import dataclasses
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from hmp.sumo.background_traffic import BackgroundSpec, Flow, VType
from checker_helpers import check_on_seeds


def _with_background(scenario, name, *flows, warmup_s=40.0):
    spec = BackgroundSpec(name, (VType("car"),), tuple(Flow(route=r, vtype="car", **kw) for r, kw in flows), warmup_s)
    return dataclasses.replace(scenario, background={**scenario.background, name: spec})


def _cruise(obs, speed=5.0):
    return [float(np.clip((speed - obs[3]) / 0.5, -1.0, 1.0))]


def _traffic(env, seed, steps=120):
    """Every vehicle's (id, centre x, y) after each step of a 5 m/s host's episode, and the observations."""
    obs, _ = env.reset(seed=seed)
    out, seen = [obs], []
    for _ in range(steps):
        obs, _, term, trunc, _ = env.step(_cruise(obs))
        out.append(obs)
        seen.append(sorted((p["vid"], p["x_m"], p["y_m"]) for p in env.vehicle_poses()))
        if term or trunc:
            break
    return np.array(out), seen


def test_no_background_adds_nothing_to_sumo(make_env):
    import libsumo

    env = make_env(presence=1.0, move_probability=1.0)
    assert env.background == "none" and env.bridge.session.route_file is None
    env.reset(seed=3)
    for _ in range(20):
        env.step([0.5])
    assert set(libsumo.vehicle.getIDList()) == {v.spec.vid for v in env.bridge.vehicles()}
    assert "background" not in env.episode_spec and env.bridge.background_states() == {}
    assert {p["role"] for p in env.vehicle_poses()} <= {"host", *env.subtask_names}


@pytest.mark.long
def test_background_env_passes_the_checker(make_env):
    env = make_env(presence=1.0, background="dense")
    # 20 fixed seeds: before the vTypes' maxSpeed, seed 19's reset saw a background car above the box's 12 m/s
    check_on_seeds(check_env, env.unwrapped, seeds=range(20), skip_render_check=True)


def test_same_seed_same_traffic_after_other_resets_and_in_a_fresh_process(make_env, tmp_path):
    env = make_env(presence=1.0, move_probability=1.0, background="dense")
    first_obs, first = _traffic(env, 11)
    assert any(vid.startswith("bg") for vid, _, _ in first[-1]), "dense traffic has background vehicles"
    for seed in range(30):  # tests/env/test_history.py runs 300 episodes before the one it compares
        env.reset(seed=seed)
        env.step([1.0])
    again_obs, again = _traffic(env, 11)
    assert np.array_equal(first_obs, again_obs) and first == again
    other_obs, _ = _traffic(env, 12)
    assert not np.array_equal(first_obs[:, 4:], other_obs[:len(first_obs), 4:])
    env.close()
    out = tmp_path / "fresh.json"
    code = textwrap.dedent(f"""
        import json, sys
        sys.path[:0] = {json.dumps([str(__import__('pathlib').Path(__file__).parent), str(__import__('pathlib').Path(__file__).parents[1])])}
        from test_background import _traffic
        from hmp.env import IntersectionEnv
        env = IntersectionEnv(presence=1.0, move_probability=1.0, background="dense")
        obs, seen = _traffic(env, 11)
        json.dump({{"obs": obs.tolist(), "seen": seen}}, open({json.dumps(str(out))}, "w"))
        env.close()
    """)
    subprocess.run([sys.executable, "-c", code], check=True)
    fresh = json.loads(out.read_text())
    assert np.array_equal(np.array(fresh["obs"], dtype=np.float32), first_obs)
    assert [[tuple(v) for v in frame] for frame in fresh["seen"]] == first


def test_followers_brake_for_a_standing_host(make_env, scenario):
    """Traffic behind the host in its lane queues or changes lanes, but never runs into it."""
    sc = _with_background(scenario, "behind", (("S2C", "C2N"), {"vehs_per_hour": 900, "depart_lane": "1"}))
    env = make_env(scenario=sc, presence=0.0, background="behind")
    env.reset(seed=0)
    slowed_behind = False
    for _ in range(400):  # 40 s standing at the start
        obs, _, term, _, info = env.step([-1.0])
        assert not term and not info["sumo_collision"]
        for vid, (x, y, yaw, v, _) in env.bridge.background_states(60.0).items():
            if abs(x - obs[0]) < 1.0 and y < obs[1] and v < 1.0:  # in the host's lane, behind it, (nearly) stopped
                slowed_behind = True
    assert slowed_behind


def test_minor_road_traffic_yields_to_the_host(make_env, scenario):
    """E-W is the minor road: crossing traffic waits for a host that drives through its left turn, which
    SUMO sees only because the bridge gives the host its whole route (S2C, C2W)."""
    sc = _with_background(scenario, "minor", (("W2C", "C2E"), {"vehs_per_hour": 1200}),
                          (("E2C", "C2W"), {"vehs_per_hour": 1200}))
    env = make_env(scenario=sc, presence=0.0, background="minor")
    waited = 0
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        while True:
            obs, _, term, trunc, info = env.step(_cruise(obs))
            waited += any(v < 0.1 and abs(y) < 4.0 and 8.0 < abs(x) < 30.0
                          for x, y, _, v, _ in env.bridge.background_states(40.0).values())
            if term or trunc:
                break
        assert info["goal"], f"seed {seed}: {info['collision_kind']} {info['collided_with']}"
    assert waited > 0


def test_the_nearest_vehicle_and_the_collision_test_include_background(make_env):
    env = make_env(presence=0.0, background="dense")
    obs, info = env.reset(seed=5)
    for _ in range(600):
        if info["nearest"].startswith("bg"):
            break
        obs, _, term, trunc, info = env.step(_cruise(obs))
        assert not (term or trunc)
    else:
        pytest.fail("no background vehicle came nearest in 60 s of dense traffic")
    x, y, yaw, v, _ = env.bridge.background_states()[info["nearest"]]
    assert np.allclose(obs[4:], np.array([x, y, math_wrap(yaw), v], dtype=np.float32))
    # put the host's body onto that vehicle: hmp's own geometry reports the crash at the next step
    rc = env.config.bridge.geometry.rear_to_centre_m
    env.bridge.teleport(env.bridge.host, x - rc * np.cos(yaw), y - rc * np.sin(yaw), yaw)
    _, reward, term, _, info = env.step([0.0])
    assert term and info["collision_kind"] == "vehicle" and info["collided_with"].startswith("bg")
    assert reward == pytest.approx(info["r_vel"] + info["r_living"] - 100.0)


def math_wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def test_privileged_state_lists_background_vehicles_with_their_lanes(make_env):
    env = make_env(presence=0.0, background="dense")
    obs, _ = env.reset(seed=2)
    for _ in range(100):
        obs, *_ = env.step(_cruise(obs))
    host, others = env.privileged_state()
    bg = [o for o in others if o.name == "background"]
    assert bg and all(o.vid.startswith("bg") and o.profile is None and o.moving for o in bg)
    crossing = [o for o in bg if o.conflict is not None]
    assert crossing, "some background vehicle's lanes cross the host's route"
    for o in bg:  # its pose lies on the path of its lanes (rear axle at s_m)
        px, py = o.path.point_at(o.s_m + env.config.bridge.geometry.rear_to_centre_m)
        assert np.hypot(px - o.x_m, py - o.y_m) < 1.5


def test_priority_traffic_brakes_for_a_host_that_takes_the_junction_without_right_of_way(make_env, scenario):
    """N-S is the major road: the oncoming traffic has the right of way over the host's left turn, yet
    SUMO's drivers brake for a host already in their way (docs/scenario.md#background-traffic), so a
    traffic-blind host gets through; what background traffic asks of a policy is mostly perception
    and following, not yielding to save itself."""
    from hmp.reference import BlindCruise

    sc = _with_background(scenario, "oncoming", (("N2C", "C2S"), {"vehs_per_hour": 900}))
    env = make_env(scenario=sc, presence=0.0, background="oncoming")
    blind, stopped_for_host = BlindCruise(), False
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        while True:
            obs, _, term, trunc, info = env.step(blind.act(obs))
            if abs(obs[0]) < 11.0 and abs(obs[1]) < 11.0:  # the host is in the junction
                stopped_for_host |= any(v < 1.0 and abs(x) < 6.0 and -5.0 < y < 25.0 for x, y, _, v, _ in
                                        env.bridge.background_states(30.0).values())
            if term or trunc:
                break
        assert info["goal"], (seed, info["collided_with"])
    assert stopped_for_host
