"""Every observation inside the declared space, in every configuration (issue 27).

SUMO drives its background vehicles at the lanes' limit times their speed factor; before the vTypes got a
``maxSpeed`` (the host's top speed unless the file says otherwise) they left the box's 12 m/s in most
dense episodes. The episodes here are seeded, so each test passes or fails the same way every run.
"""

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from hmp.env import IntersectionEnv, ScenarioError, load_scenario
from hmp.env.contracts import observation_violations
from hmp.sumo.background_traffic import VType, route_file_xml
from hmp.sumo.kinematics import LongitudinalLimits, VehicleGeometry
from scenario_helpers import write_scenario
from script_helpers import load_script

CHECK = Path(__file__).resolve().parents[2] / "experiments" / "check_observation_space.py"
V_MAX = LongitudinalLimits().v_max_mps


def _check_script():
    return load_script(CHECK)


@pytest.mark.parametrize("density", ["none", "light", "dense"])
def test_every_observation_is_inside_the_space(make_env, density):
    env = make_env(presence=1.0)
    rep = observation_violations(env, range(25), max_steps=200, background=density)
    assert rep.ok, rep.violations[:3]
    assert rep.checked > 25 * 50
    assert np.all(np.isfinite(rep.max_seen))
    if density != "none":  # the traffic reaches the cap: the bound is tight, not a lucky sample
        assert rep.max_seen[7] > V_MAX - 0.5
    assert env.observation_space.high[7] == V_MAX  # the default scenario keeps the paper-setting box


def test_faster_background_widens_the_box_and_stays_inside(make_env, tmp_path):
    mod = _check_script()
    env = make_env(scenario=mod.faster_scenario(tmp_path), presence=1.0)
    assert env.observation_space.high[7] == pytest.approx(mod.FAST_MAX_SPEED_MPS)
    assert env.observation_space.high[3] == V_MAX  # the host's own speed keeps its bound
    rep = observation_violations(env, range(20), max_steps=200, background="dense")
    assert rep.ok, rep.violations[:3]
    assert rep.max_seen[7] > V_MAX + 2.0  # faster than the host can go: the widened bound is needed


def test_a_faster_speed_factor_alone_is_capped_at_the_host_top_speed(make_env, scenario):
    """A file that raises only the speed factor keeps the box: SUMO's maxSpeed holds the vehicles at v_max."""
    bg = {name: dataclasses.replace(spec, vtypes=tuple(dataclasses.replace(t, speed_factor=1.5) for t in spec.vtypes))
          for name, spec in scenario.background.items()}
    env = make_env(scenario=dataclasses.replace(scenario, background=bg), presence=1.0)
    assert env.observation_space.high[7] == V_MAX
    rep = observation_violations(env, range(15), max_steps=200, background="dense")
    assert rep.ok, rep.violations[:3]
    assert V_MAX - 0.05 < rep.max_seen[7] <= V_MAX  # the speed factor would take them to 1.5 x 13.9 m/s


def test_route_file_caps_every_vtype():
    from hmp.sumo.background_traffic import BackgroundSpec, Flow

    spec = BackgroundSpec("x", (VType("a"), VType("b", max_speed_mps=20.0)),
                          (Flow(("E", "F"), "a", vehs_per_hour=10.0), Flow(("E", "F"), "b", vehs_per_hour=10.0)))
    xml = route_file_xml(spec, VehicleGeometry(), default_max_speed_mps=12.0)
    assert '<vType id="a"' in xml and 'maxSpeed="12.0"' in xml and 'maxSpeed="20.0"' in xml




def test_max_speed_is_read_from_the_file_and_checked(tmp_path):
    f = write_scenario(tmp_path, lambda r: r["background"]["vtypes"]["krauss"].update(max_speed_mps=15.0))
    assert {t.id: t.max_speed_mps for t in load_scenario(f).background["dense"].vtypes}["krauss"] == 15.0
    f = write_scenario(tmp_path, lambda r: r["background"]["vtypes"]["krauss"].update(max_speed_mps=0))
    with pytest.raises(ScenarioError, match=r"background\.vtypes\.krauss\.max_speed_mps"):
        load_scenario(f)


@pytest.mark.parametrize("field, mutate", [
    ("subtasks.left_turn.vehicle.speed_mps", lambda r: r["subtasks"]["left_turn"]["vehicle"].update(speed_mps=[6.0, 14.0])),
    ("host.start_speed_mps", lambda r: r["host"].update(start_speed_mps=13.0)),
])
def test_speeds_above_the_top_speed_are_refused(tmp_path, field, mutate):
    """The bridge caps every vehicle at v_max: a file that asks for more is an error, not a silent clip."""
    with pytest.raises(ScenarioError, match=re.escape(f"scenario.yaml: {field}: ") + ".* exceeds"):
        IntersectionEnv(scenario=write_scenario(tmp_path, mutate))
