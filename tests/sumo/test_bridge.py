"""SUMO draws exactly what the bridge computed: every vehicle's SUMO pose equals the pose hmp sent."""

import pytest


def test_sumo_positions_equal_the_bridge_poses(make_env, scenario_5mps):
    env = make_env(scenario=scenario_5mps, presence=1.0, move_probability=1.0)
    env.reset(seed=4)
    for _ in range(120):
        _, _, term, trunc, _ = env.step([0.0])
        sent = {v.spec.vid: env.bridge.front_pose(v) for v in env.bridge.vehicles()}
        got = {vid: (x, y, ang) for vid, x, y, ang, _ in env.bridge.sumo_poses()}
        assert set(got) == set(sent)
        for vid, (x, y, ang) in sent.items():
            gx, gy, gang = got[vid]
            assert gx == pytest.approx(x, abs=1e-6) and gy == pytest.approx(y, abs=1e-6)
            assert (gang - ang + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-6)
        if term or trunc:
            break
