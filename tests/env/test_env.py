"""The Gymnasium contract: checker, determinism, reward terms, truncation, bad actions (DESIGN §3-4, §8)."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from hmp.env import ENV_ID, EnvConfig  # `import hmp` registers hmp/Intersection-v1 and -v0 (tests/env/test_registration.py)
from checker_helpers import check_on_seeds

SUBTASKS = ("lane_change", "left_turn", "u_turn")


def test_gymnasium_checker_passes(make_env):
    env = make_env(presence=1.0)
    check_on_seeds(check_env, env.unwrapped, skip_render_check=True)


def test_registered_id_makes_the_env():
    env = gym.make(ENV_ID, presence=0.0)
    try:
        obs, info = env.reset(seed=0)
        assert env.observation_space.shape == (8,) and env.action_space.shape == (1,)
        assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    finally:
        env.close()


def _rollout(env, seed, n=300):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(123)  # the same action sequence for every seed
    obs_seq, rew_seq = [obs], []
    for _ in range(n):
        obs, r, term, trunc, _ = env.step(rng.uniform(-0.3, 1.0, 1).astype(np.float32))
        obs_seq.append(obs)
        rew_seq.append(r)
        if term or trunc:
            obs, _ = env.reset()
            obs_seq.append(obs)
    return np.array(obs_seq), np.array(rew_seq)


def test_same_seed_same_trajectory_different_seed_differs(make_env):
    env = make_env(presence=1.0)
    o1, r1 = _rollout(env, 7)
    o2, r2 = _rollout(env, 7)
    o3, _ = _rollout(env, 8)
    assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
    assert o1.shape != o3.shape or not np.array_equal(o1, o3)


def test_empty_road_5mps_host_reaches_goal_with_predicted_return(make_env, scenario_5mps):
    env = make_env(scenario=scenario_5mps, presence=0.0)
    obs, info = env.reset(seed=0)
    length = info["route_length_m"]
    total, steps, terms = 0.0, 0, {"r_vel": 0.0, "r_living": 0.0, "r_col": 0.0, "r_goal": 0.0}
    while True:
        obs, r, term, trunc, info = env.step([0.0])  # action 0 holds the speed (no drag)
        total += r
        steps += 1
        for k in terms:
            terms[k] += info[k]
        assert r == pytest.approx(sum(info[k] for k in terms))
        if term or trunc:
            break
    assert term and info["goal"] and not info["collision"]
    expected_steps = math.ceil(length / (5.0 * 0.1))
    assert steps == expected_steps
    # eqs. 9-13: each step 0.25*5 - 0.5, plus +10 at the goal
    assert total == pytest.approx(expected_steps * (0.25 * 5.0 - 0.5) + 10.0)
    assert terms["r_goal"] == 10.0 and terms["r_col"] == 0.0
    assert all(info[f"subtask_{n}_passed"] for n in SUBTASKS)
    assert not any(info[f"subtask_{n}_present"] for n in SUBTASKS)


def test_reward_above_target_speed_falls():
    from hmp.env import reward_terms

    assert reward_terms(4.0, False, False)["r_vel"] == pytest.approx(1.0)
    assert reward_terms(8.0, False, False)["r_vel"] == pytest.approx(0.5)
    assert reward_terms(12.0, False, False)["r_vel"] == pytest.approx(-0.5)
    assert reward_terms(5.0, True, False)["r_col"] == -100.0


def test_truncated_after_max_steps(make_env):
    env = make_env(presence=0.0, config=EnvConfig(max_steps=25))
    env.reset(seed=0)
    for i in range(25):
        _, _, term, trunc, info = env.step([-1.0])  # stays at rest
        assert not term
    assert trunc and info["step"] == 25


def test_nan_action_rejected_and_out_of_range_clipped(make_env):
    env = make_env(presence=0.0)
    env.reset(seed=0)
    for bad in ([float("nan")], [float("inf")], [0.1, 0.2]):
        with pytest.raises(ValueError, match="finite number"):
            env.step(bad)
    env.reset(seed=1)
    big = [env.step([5.0])[0] for _ in range(10)]
    env.reset(seed=1)
    one = [env.step([1.0])[0] for _ in range(10)]
    assert np.array_equal(np.array(big), np.array(one))


def test_virtual_vehicle_fills_the_other_half_on_an_empty_road(make_env):
    env = make_env(presence=0.0)
    obs, info = env.reset(seed=0)
    x, y, yaw, v = obs[:4]
    assert obs[4] == pytest.approx(x + 100.0 * math.cos(yaw), abs=1e-3)
    assert obs[5] == pytest.approx(y + 100.0 * math.sin(yaw), abs=1e-3)
    assert obs[6] == pytest.approx(yaw) and obs[7] == pytest.approx(v)
    assert info["nearest"] == ""


def test_stage_switch_through_reset_options(make_env):
    env = make_env(presence=0.0)
    _, info = env.reset(seed=0, options={"presence": {"lane_change": 1.0}})
    assert info["subtask_lane_change_present"] and not info["subtask_u_turn_present"]
    _, info = env.reset(seed=0, options={"presence": {"lane_change": 0.0}})
    assert not info["subtask_lane_change_present"]
