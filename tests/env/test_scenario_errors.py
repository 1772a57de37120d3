"""A bad scenario file gives one clear error naming the file and the field (DESIGN §2)."""


import pytest

from hmp.env import IntersectionEnv, ScenarioError, load_scenario
from scenario_helpers import write_scenario




def test_missing_field(tmp_path):
    f = write_scenario(tmp_path, lambda r: r["host"].pop("goal"))
    with pytest.raises(ScenarioError, match=r"scenario\.yaml: host: missing field\(s\) \['goal'\]"):
        load_scenario(f)


def test_unknown_key(tmp_path):
    f = write_scenario(tmp_path, lambda r: r["subtasks"]["left_turn"]["vehicle"].update(sped_mps=3))
    with pytest.raises(ScenarioError, match=r"scenario\.yaml: subtasks\.left_turn\.vehicle: unknown key\(s\) \['sped_mps'\]"):
        load_scenario(f)


def test_nonexistent_edge(tmp_path):
    f = write_scenario(tmp_path, lambda r: r["subtasks"]["u_turn"]["vehicle"]["legs"][0].update(lanes=["W2X_1"]))
    with pytest.raises(ScenarioError, match=r"scenario\.yaml: subtasks\.u_turn\.vehicle\.legs\[0\]\.lanes: lane 'W2X_1' does not exist"):
        IntersectionEnv(scenario=f)


def test_missing_network_file(tmp_path):
    f = write_scenario(tmp_path, lambda r: r["network"].update(net_file="nowhere.net.xml"))
    with pytest.raises(ScenarioError, match=r"scenario\.yaml: network\.net_file: file not found"):
        load_scenario(f)


def test_bad_range_and_type(tmp_path):
    f = write_scenario(tmp_path, lambda r: r["subtasks"]["lane_change"]["vehicle"].update(speed_mps=[4, 2]))
    with pytest.raises(ScenarioError, match=r"subtasks\.lane_change\.vehicle\.speed_mps: range \[4.0, 2.0\] has lo > hi"):
        load_scenario(f)
    f = write_scenario(tmp_path, lambda r: r["host"]["start"].update(pos_m="far"))
    with pytest.raises(ScenarioError, match=r"host\.start\.pos_m: expected a number"):
        load_scenario(f)


def test_malformed_yaml_and_missing_file(tmp_path):
    f = tmp_path / "broken.yaml"
    f.write_text("network: [unclosed\n")
    with pytest.raises(ScenarioError, match="broken.yaml: not valid YAML"):
        load_scenario(f)
    with pytest.raises(ScenarioError, match="scenario file not found"):
        load_scenario(tmp_path / "absent.yaml")


def test_unknown_subtask_in_presence():
    with pytest.raises(ScenarioError, match=r"presence: unknown subtask\(s\) \['merge'\]"):
        IntersectionEnv(presence={"merge": 1.0})


def test_bad_trigger_kind_field_and_range(tmp_path):
    def trig(r):
        return r["subtasks"]["left_turn"]["vehicle"]["trigger"]

    f = write_scenario(tmp_path, lambda r: trig(r).update(kind="when_ready"))
    with pytest.raises(ScenarioError, match=r"scenario\.yaml: subtasks\.left_turn\.vehicle\.trigger\.kind: unknown "
                                            r"trigger kind 'when_ready'; known: \['position', 'time_to_arrival', 'time_gap'\]"):
        load_scenario(f)
    f = write_scenario(tmp_path, lambda r: trig(r).pop("min_distance_m"))
    with pytest.raises(ScenarioError, match=r"vehicle\.trigger: missing field\(s\) \['min_distance_m'\]"):
        load_scenario(f)
    f = write_scenario(tmp_path, lambda r: trig(r).update(gap_s=[1, 2]))  # a time_gap field on a time_to_arrival trigger
    with pytest.raises(ScenarioError, match=r"vehicle\.trigger: unknown key\(s\) \['gap_s'\]"):
        load_scenario(f)
    f = write_scenario(tmp_path, lambda r: trig(r).update(offset_s=[1.0, -1.0]))
    with pytest.raises(ScenarioError, match=r"vehicle\.trigger\.offset_s: range \[1.0, -1.0\] has lo > hi"):
        load_scenario(f)
    f = write_scenario(tmp_path, lambda r: r["subtasks"]["lane_change"]["vehicle"]["trigger"].update(speed_floor_mps=0))
    with pytest.raises(ScenarioError, match=r"lane_change\.vehicle\.trigger\.speed_floor_mps: 0 is outside"):
        load_scenario(f)


def test_time_to_arrival_needs_a_path_that_meets_the_route(tmp_path):
    def away(r):  # the left-turn vehicle on a path that never meets the host's route: north arm, northbound
        r["subtasks"]["left_turn"]["vehicle"]["legs"] = [{"lanes": ["C2N_1"], "from_m": 0, "to_m": 150}]

    f = write_scenario(tmp_path, away)
    with pytest.raises(ScenarioError, match=r"subtasks\.left_turn\.vehicle\.trigger: kind time_to_arrival needs a "
                                            r"conflict point"):
        IntersectionEnv(scenario=f)


def test_v0_position_trigger_shorthand_still_reads(tmp_path):
    from hmp.env import SCENARIOS
    from hmp.env.scenario import PositionTrigger

    sc = load_scenario(SCENARIOS["hmp/Intersection-v0"])
    trig = {s.name: s.vehicle.trigger for s in sc.subtasks}
    assert trig["lane_change"] is None and isinstance(trig["left_turn"], PositionTrigger)
    assert trig["left_turn"].at.lane == "S2C_1" and trig["left_turn"].at.pos_m == 150.0


def _bg(raw, density="dense", **flow):
    raw["background"]["densities"][density][0].update(flow)


@pytest.mark.parametrize("mutate, field, message", [
    (lambda r: r["background"]["vtypes"]["krauss"].update(car_follow_model="Gipps"),
     r"background\.vtypes\.krauss\.car_follow_model", r"'Gipps': choose one of \['Krauss', 'IDM'\]"),
    (lambda r: _bg(r, probability_per_s=0.1), r"background\.densities\.dense\[0\]", "exactly one rate"),
    (lambda r: _bg(r, vtype="truck"), r"background\.densities\.dense\[0\]\.vtype", "unknown vtype 'truck'"),
    (lambda r: _bg(r, vehs_per_hour=-5), r"background\.densities\.dense\[0\]\.vehs_per_hour", "outside"),
    (lambda r: r["background"]["densities"].update(none=r["background"]["densities"]["light"]),
     r"background\.densities\.none", "takes no flows"),
    (lambda r: r["background"].update(warmup=10), r"background", r"unknown key\(s\) \['warmup'\]"),
])
def test_bad_background_section(tmp_path, mutate, field, message):
    f = write_scenario(tmp_path, mutate)
    with pytest.raises(ScenarioError, match=rf"scenario\.yaml: {field}: .*{message}"):
        load_scenario(f)


def test_background_routes_are_checked_against_the_network(tmp_path):
    f = write_scenario(tmp_path, lambda r: _bg(r, route=["N2C", "C2X"]))
    with pytest.raises(ScenarioError, match=r"background\.densities\.dense\[0\]\.route: edge 'C2X' does not exist"):
        IntersectionEnv(scenario=f)
    f = write_scenario(tmp_path, lambda r: _bg(r, route=["N2C", "C2N"]))  # a U-turn: no connection in the network
    with pytest.raises(ScenarioError, match=r"\.route: no connection from edge 'N2C' to 'C2N'"):
        IntersectionEnv(scenario=f)


def test_unknown_density_names_the_ones_there_are():
    with pytest.raises(ScenarioError, match=r"no density 'rush_hour'; this scenario has \['dense', 'light', 'none'\]"):
        IntersectionEnv(background="rush_hour")
