"""The subtasks are real (DESIGN §2).

v1 (the default): a traffic-blind host fails most moving conflicts at any speed, because each vehicle's
departure is timed to the host's arrival: blind at 5 m/s collides with each moving subtask vehicle in
>= 50% of the episodes, blind at 3 m/s in >= 40% (creeping does not dodge it), while the privileged
yielding rule gets through every one. v0 (position triggers) keeps its own check. In both a host that
stops never collides and a stopped vehicle never blocks the host's lane. The full-size calibration is
`hmp bench calibrate` (README)."""

import numpy as np
import pytest

from hmp.env import SCENARIOS
from hmp.reference import BlindCruise, BlindCruiseConfig, PrivilegedYield

SUBTASKS = ("lane_change", "left_turn", "u_turn")
V0, V1 = str(SCENARIOS["hmp/Intersection-v0"]), str(SCENARIOS["hmp/Intersection-v1"])
EPISODES = 40
SEED0 = 8_000_000  # apart from the runs' epoch seeds and from `hmp bench calibrate`'s


def _only(name):
    return {n: float(n == name) for n in SUBTASKS}


def _drive(env, seed, policy):
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, term, trunc, info = env.step(policy(obs))
        if term or trunc:
            return info


def _conflict_rate(env, name, policy):
    hits = 0
    for seed in range(SEED0, SEED0 + EPISODES):
        info = _drive(env, seed, policy)
        assert info[f"subtask_{name}_moved"]
        hits += info["collision"] and info["collided_with"] == name
    return hits / EPISODES


@pytest.mark.parametrize("name", SUBTASKS)
def test_v1_blind_host_collides_with_each_moving_subtask_at_5_and_at_3_mps(make_env, name):
    env = make_env(scenario=V1, presence=_only(name), move_probability=1.0)
    for speed, floor in ((5.0, 0.5), (3.0, 0.4)):
        blind = BlindCruise(BlindCruiseConfig(speed_mps=speed))
        rate = _conflict_rate(env, name, lambda o: blind.act(o))
        assert rate >= floor, f"{name}: blind {speed} m/s collided in only {rate:.0%}"


@pytest.mark.parametrize("name", SUBTASKS)
def test_v1_privileged_yielding_rule_gets_through_each_moving_subtask(make_env, name):
    env = make_env(scenario=V1, presence=_only(name), move_probability=1.0)
    rule = PrivilegedYield(env)
    for seed in range(SEED0, SEED0 + 15):
        info = _drive(env, seed, rule.act)
        assert info["goal"], (name, seed, info["collision_kind"], info["step"])


@pytest.mark.parametrize("name", SUBTASKS)
def test_v0_traffic_blind_5mps_host_collides_with_each_moving_subtask(make_env, scenario_5mps_v0, name):
    env = make_env(scenario=scenario_5mps_v0, presence=_only(name), move_probability=1.0)
    hits = 0
    for seed in range(EPISODES):
        info = _drive(env, seed, lambda o: [0.0])
        assert info[f"subtask_{name}_moved"]
        hits += info["collision"] and info["collided_with"] == name
    assert hits / EPISODES >= 0.30, f"{name}: only {hits}/{EPISODES} collisions"
    assert hits < EPISODES  # and it is not hopeless either


@pytest.mark.parametrize("scenario", [V0, V1])
def test_a_host_that_brakes_to_a_stop_never_collides(make_env, scenario):
    env = make_env(scenario=scenario, presence=1.0, move_probability=1.0)
    for seed in range(15):
        info = _drive(env, seed, lambda o: [-1.0])
        assert not info["collision"] and info["step"] == 1000


@pytest.mark.parametrize("scenario", [V0, V1])
def test_stopped_vehicles_never_block_the_host_lane(make_env, scenario):
    env = make_env(scenario=scenario, presence=1.0, move_probability=0.0)
    blind = BlindCruise()
    for seed in range(20):
        info = _drive(env, seed, blind.act)
        assert info["goal"] and not info["collision"], info
        assert all(info[f"subtask_{n}_present"] and not info[f"subtask_{n}_moved"] for n in SUBTASKS)


def test_v1_a_waiting_host_is_passed_and_can_go_on(make_env):
    """Stop short of the junction, wait: the oncoming vehicle (released by the minimum distance) passes,
    and then the way is clear: a blind 5 m/s run from there reaches the goal."""
    env = make_env(scenario=V1, presence=_only("left_turn"), move_probability=1.0)
    stop_line_m = next(st.zone_end_m for st in env.layout.subtasks if st.spec.name == "lane_change")  # S2C_1's end
    for seed in range(SEED0, SEED0 + 10):
        obs, _ = env.reset(seed=seed)
        blind, waited = BlindCruise(BlindCruiseConfig(speed_mps=2.0)), 0
        while True:
            front_to_stop_line = stop_line_m - (env.bridge.host.s + env.config.bridge.geometry.rear_to_front_m)
            if front_to_stop_line < 1.0 and waited < 150:  # hold at the stop line for 15 s
                action, waited = [-1.0], waited + 1
            else:
                action = blind.act(obs) if waited < 150 else BlindCruise().act(obs)
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                break
        assert env.episode_spec["subtasks"]["left_turn"]["set_off_step"] is not None
        assert info["goal"], (seed, info["collision_kind"])


def test_presence_probability_half_is_honoured(make_env):
    env = make_env(presence=0.5)
    counts = np.zeros(3)
    for seed in range(200):
        _, info = env.reset(seed=seed)
        counts += [info[f"subtask_{n}_present"] for n in SUBTASKS]
    assert np.all((counts > 70) & (counts < 130))
