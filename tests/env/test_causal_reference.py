"""The causal reference driver (hmp.reference.causal_yield, issue 40): it cannot read an episode's draw,
it gets through each moving and each staying subtask, and bad input gets one line."""

from __future__ import annotations

import numpy as np
import pytest

from hmp.env import SCENARIOS, ScenarioError
from hmp.env.sensed import STANDING_MPS
from hmp.reference import CausalYield, CausalYieldConfig, PrivilegedYield

SUBTASKS = ("lane_change", "left_turn", "u_turn")
V0, V1 = SCENARIOS["hmp/Intersection-v0"], SCENARIOS["hmp/Intersection-v1"]


def _only(name):
    return {n: float(n == name) for n in SUBTASKS}


def _drive(env, seed, rule, max_steps=1000):
    """One episode: the actions and, per step, every other vehicle's pose and speed (what can be seen)."""
    obs, _ = env.reset(seed=seed)
    actions, seen = [], []
    for _ in range(max_steps):
        seen.append(tuple(round(float(x), 9) for o in env.bridge.others for x in o.state()))
        a = rule.act(obs)
        actions.append(float(a[0]))
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    return actions, seen, info


def _first_visible_difference(seen_a, seen_b) -> int:
    return next(i for i, (a, b) in enumerate(zip(seen_a, seen_b)) if a != b)


@pytest.mark.parametrize("sees", ["all", "nearest"])
@pytest.mark.parametrize("name", ["left_turn", "u_turn", "lane_change"])
def test_two_episodes_that_differ_only_in_the_hidden_draw_get_the_same_actions_until_it_shows(make_env, sees, name):
    """Same seed, every draw the same but ``will_move`` (move probability 1 against 0: the same random
    numbers are drawn either way). Until the vehicle that moves is seen moving, the causal rule acts the
    same in both; the privileged rule, which reads the draw, does not (the contrast shows the test can fail)."""
    env = make_env(scenario=V1, presence=_only(name), move_probability=1.0)
    seed = 3
    moves = _drive(env, seed, CausalYield(env, CausalYieldConfig(sees=sees)))
    priv_moves = _drive(env, seed, PrivilegedYield(env))
    env.set_stage(_only(name), {n: 0.0 for n in SUBTASKS})
    stays = _drive(env, seed, CausalYield(env, CausalYieldConfig(sees=sees)))
    priv_stays = _drive(env, seed, PrivilegedYield(env))
    k = _first_visible_difference(moves[1], stays[1])
    assert k > 10  # the vehicle waited for its trigger: there is a stretch to compare
    assert moves[0][:k] == stays[0][:k]
    assert moves[2]["goal"] and stays[2]["goal"]
    if name != "lane_change":  # the privileged rule stops for a crossing vehicle that will come, before it shows
        assert priv_moves[0][:k] != priv_stays[0][:k]


def test_a_standing_vehicle_is_taken_to_stay_once_the_host_is_within_the_trigger_distance(make_env):
    """The crossing stays closed (the host slows, where the privileged rule, which knows the vehicle stays,
    does not) while the left-turn vehicle may still come, and opens once the host's front is inside the
    trigger's min_distance_m: a host never waits for a vehicle that stays."""
    env = make_env(scenario=V1, presence=_only("left_turn"), move_probability=0.0)

    def approach(rule):
        obs, _ = env.reset(seed=5)
        min_speed, settled_speed = np.inf, None
        conflict_m = env.layout.subtasks[1].conflict[0]
        for _ in range(1000):
            obs, _, term, trunc, info = env.step(rule.act(obs))
            d = conflict_m - (env.bridge.host.s + env.config.bridge.geometry.rear_to_front_m)
            if d < 25:
                min_speed = min(min_speed, info["speed_mps"])
            if d < 0 and settled_speed is None:
                settled_speed = info["speed_mps"]
            if term or trunc:
                return info, min_speed, settled_speed

    causal, privileged = approach(CausalYield(env)), approach(PrivilegedYield(env))
    assert causal[0]["goal"] and privileged[0]["goal"]
    assert causal[1] < privileged[1] - 0.3  # it slowed for the crossing that might have closed
    assert privileged[1] > 4.9  # the privileged rule did not
    assert causal[2] > causal[1]  # and it was speeding up again by the conflict point


@pytest.mark.parametrize("sees", ["all", "nearest"])
@pytest.mark.parametrize("name", SUBTASKS)
def test_the_causal_rule_gets_through_each_moving_subtask(make_env, sees, name):
    env = make_env(scenario=V1, presence=_only(name), move_probability=1.0)
    rule = CausalYield(env, CausalYieldConfig(sees=sees))
    for seed in range(8):
        _, seen, info = _drive(env, seed, rule)
        assert info["goal"], (name, sees, seed, info["collision_kind"], info["step"])


def test_with_no_subtask_vehicle_the_rule_cruises_to_the_goal(make_env):
    env = make_env(scenario=V1, presence=0.0)
    rule = CausalYield(env, CausalYieldConfig(sees="nearest"))
    actions, _, info = _drive(env, 0, rule)
    assert info["goal"] and abs(info["speed_mps"] - 5.0) < 0.05
    blind = _drive(env, 0, PrivilegedYield(env))
    assert actions == blind[0]  # nothing to yield to: the same cruise as the privileged rule


def test_a_scenario_with_other_subtasks_still_drives(make_env, tmp_path):
    """The rule reads the scenario's subtasks, not hmp's three: one with the U-turn alone."""
    from scenario_helpers import write_scenario

    f = write_scenario(tmp_path, lambda raw: raw.update(subtasks={"u_turn": raw["subtasks"]["u_turn"]}))
    env = make_env(scenario=f, presence=1.0, move_probability=1.0)
    _, _, info = _drive(env, 0, CausalYield(env))
    assert info["goal"] and info["subtask_u_turn_moved"]


def test_a_trigger_without_min_distance_gets_one_line_naming_the_field(make_env):
    env = make_env(scenario=V0)
    with pytest.raises(ScenarioError, match=r"subtasks\.left_turn\.vehicle\.trigger\.min_distance_m: the causal "):
        CausalYield(env)


def test_sees_is_checked():
    with pytest.raises(ValueError, match="CausalYieldConfig.sees: 'some'"):
        CausalYieldConfig(sees="some")


def test_set_off_is_what_a_sensor_sees(make_env):
    """The rule's 'moving' is a speed above STANDING_MPS, never the trigger's state: on the step a trigger
    fires the vehicle still stands, and the public view says so."""
    env = make_env(scenario=V1, presence=_only("left_turn"), move_probability=1.0)
    rule = CausalYield(env)
    obs, _ = env.reset(seed=2)
    for _ in range(1000):
        obs, _, term, trunc, _ = env.step(rule.act(obs))
        if env.bridge.others[0].moving:
            _, view = rule._view()
            assert view[0].v_mps <= STANDING_MPS and not view[0].moving
            break
    else:
        raise AssertionError("the left-turn vehicle never set off")


def test_hmp_eval_of_the_causal_rule_on_v0_is_one_line(tmp_path):
    from typer.testing import CliRunner

    from cli_helpers import one_error_line
    from hmp.cli import app

    r = CliRunner().invoke(app, ["eval", "--method", "causal", "--profile", "v0", "--out", str(tmp_path / "c")])
    one_error_line(r, "subtasks.left_turn.vehicle.trigger.min_distance_m: the causal reference driver needs it")
