"""The subtasks are real (DESIGN §2): a traffic-blind 5 m/s host crashes into each moving vehicle in a
clear share of episodes, a host that stops never crashes, and a stopped vehicle never blocks the lane."""

import numpy as np
import pytest

SUBTASKS = ("lane_change", "left_turn", "u_turn")
EPISODES = 40


def _only(name):
    return {n: float(n == name) for n in SUBTASKS}


def _drive(env, seed, action):
    env.reset(seed=seed)
    while True:
        _, _, term, trunc, info = env.step([action])
        if term or trunc:
            return info


@pytest.mark.parametrize("name", SUBTASKS)
def test_traffic_blind_5mps_host_collides_with_each_moving_subtask(make_env, scenario_5mps, name):
    env = make_env(scenario=scenario_5mps, presence=_only(name), move_probability=1.0)
    hits = 0
    for seed in range(EPISODES):
        info = _drive(env, seed, 0.0)
        assert info[f"subtask_{name}_moved"]
        hits += info["collision"] and info["collided_with"] == name
    assert hits / EPISODES >= 0.30, f"{name}: only {hits}/{EPISODES} collisions"
    assert hits < EPISODES  # and it is not hopeless either


def test_a_host_that_brakes_to_a_stop_never_collides(make_env, scenario_5mps):
    env = make_env(scenario=scenario_5mps, presence=1.0, move_probability=1.0)
    for seed in range(15):
        info = _drive(env, seed, -1.0)
        assert not info["collision"] and info["step"] == 1000


def test_stopped_vehicles_never_block_the_host_lane(make_env, scenario_5mps):
    env = make_env(scenario=scenario_5mps, presence=1.0, move_probability=0.0)
    for seed in range(20):
        info = _drive(env, seed, 0.0)
        assert info["goal"] and not info["collision"], info
        assert all(info[f"subtask_{n}_present"] and not info[f"subtask_{n}_moved"] for n in SUBTASKS)


def test_presence_probability_half_is_honoured(make_env):
    env = make_env(presence=0.5)
    counts = np.zeros(3)
    for seed in range(200):
        _, info = env.reset(seed=seed)
        counts += [info[f"subtask_{n}_present"] for n in SUBTASKS]
    assert np.all((counts > 70) & (counts < 130))
