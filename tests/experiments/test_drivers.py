"""Who drove the recorded MP episodes (hmp.analysis.drivers), on hand-made episode files."""

import json

import numpy as np

from hmp.analysis.drivers import driver_shares, drivers_markdown
from hmp.replay.episode import POSE_FIELDS, EpisodeRecord


def episode(mp, nearest, goal_last=True):
    n = len(mp)
    return EpisodeRecord(
        scenario_file="s.yaml", net_file="n.net.xml", sumocfg="c.sumocfg", net_sha256="0" * 64, seed=0,
        method="mps", step_length_s=0.1, episode_spec={}, vehicle_ids=["host"], vehicle_roles=["host"],
        poses=np.zeros((n + 1, 1, len(POSE_FIELDS))), actions=np.zeros((n, 1)), rewards=np.zeros(n),
        mp=np.asarray(mp, dtype=np.int64),
        info={"nearest": np.asarray(nearest, dtype=str), "goal": np.arange(n) == (n - 1 if goal_last else -1),
              "collision": np.zeros(n, bool) if goal_last else np.arange(n) == n - 1})


def test_driver_shares_count_fallback_steps_and_those_with_a_vehicle(tmp_path):
    for method, seed in (("mps", 0), ("ddpg", 0)):
        run = tmp_path / method / f"seed{seed}"
        (run / "episodes").mkdir(parents=True)
        (run / "config.json").write_text(json.dumps({"method": method, "seed": seed}))
    eps = tmp_path / "mps" / "seed0" / "episodes"
    # 10 steps: MP 0 for 4 (empty road), fallback for 6, of which 5 with the lane-change vehicle nearest
    a, b = "mps_seed0_epoch02600", "mps_seed0_epoch02601"  # evaluation episodes, as the runner names them
    episode([0, 0, 0, 0, -1, -1, -1, -1, -1, -1], [""] * 5 + ["lane_change"] * 5).save(eps / f"{a}.npz")
    episode([-1, -1, 2, 2], ["u_turn"] * 4, goal_last=False).save(eps / f"{b}.npz")
    episode([-1] * 3, [""] * 3).save(eps / "mps_probe_test_left_turn_00.npz")  # a probe episode: not counted
    d = driver_shares([tmp_path / "mps" / "seed0", tmp_path / "ddpg" / "seed0"])  # ddpg runs are skipped
    assert list(d["episode"]) == [a, b] and list(d["outcome"]) == ["goal", "collision"]
    assert list(d["fallback_steps"]) == [6, 2] and list(d["vehicle_steps"]) == [5, 4]
    assert list(d["fallback_vehicle_steps"]) == [5, 2]
    assert list(d["last_driver"]) == ["fallback", "MP 2"]
    md = drivers_markdown(d)
    assert f"| {a} | goal | 10 | 60% | 5 | 100% | fallback |" in md
    assert "Collisions: 1 of 2 episodes; the fallback drove the colliding step in 0 of them." in md
    assert "the fallback drove 57% of 14 steps, and 78% of the 9 steps with a real vehicle nearest" in md


def test_zone_usage_splits_each_zone_by_driver_and_names_an_mps_stage(tmp_path):
    from hmp.analysis.drivers import zone_bounds, zone_usage, zone_usage_markdown

    scenario = "experiments/scenarios/intersection-v1.yaml"
    bounds = zone_bounds(scenario)
    assert [z for z, _ in bounds] == ["lane_change", "left_turn", "u_turn"]  # route order
    ends = [e for _, e in bounds]
    assert ends == sorted(ends) and ends[0] > 0
    # three steps inside the first zone (MP 0, MP 0, fallback), two inside the second (MP 3), one past the last
    progress = [ends[0] - 2, ends[0] - 1, ends[0] - 0.5, ends[0] + 0.5, ends[1] - 0.1, ends[2] + 1]
    ep = episode([0, 0, -1, 3, 3, 3], [""] * 6)
    ep.scenario_file = scenario
    ep.info["progress_m"] = np.asarray(progress)
    run = tmp_path / "mps" / "seed4"
    (run / "episodes").mkdir(parents=True)
    (run / "config.json").write_text(json.dumps({"method": "mps", "seed": 4}))
    ep.save(run / "episodes" / "mps_seed4_epoch02700.npz")
    z = zone_usage([run])
    got = {(r.zone, r.driver): (r.steps, round(r.share, 3)) for r in z.itertuples()}
    assert got == {("lane_change", "MP 0"): (2, 0.667), ("lane_change", "fallback"): (1, 0.333),
                   ("left_turn", "MP 3"): (2, 1.0), ("after_zones", "MP 3"): (1, 1.0)}
    md = zone_usage_markdown(z, {4: {0: {"kind": "chain", "stage": "stage1_lane_change"}}})
    assert "| 4 | lane_change | 3 | MP 0 (chain, stage1_lane_change) 67%, fallback 33% |" in md


def test_library_summary_counts_mps_by_stage_and_finds_when_the_cap_was_reached(tmp_path):
    from hmp.analysis.drivers import library_markdown, library_summary, mp_libraries

    def run(seed, cap, mps, added_epochs):
        d = tmp_path / "mps" / f"seed{seed}"
        d.mkdir(parents=True)
        (d / "config.json").write_text(json.dumps({"method": "mps", "seed": seed,
                                                   "agent_config": {"manager": {"max_mps": cap}}}))
        (d / "mp_library.json").write_text(json.dumps({
            "mps": [{"id": i, "stage": st, "kind": k} for i, (st, k) in enumerate(mps)],
            "events": [{"event": "started", "epoch": 0}]
                      + [{"event": "added", "mp": i, "epoch": e} for i, e in enumerate(added_epochs)]}))
        return d

    full = run(0, 3, [("s0", "chain"), ("s1", "novelty"), ("s1", "novelty")], [5, 40, 77])
    room = run(1, 4, [("s0", "chain"), ("s2", "novelty")], [6, 90])
    ddpg = tmp_path / "ddpg" / "seed0"
    ddpg.mkdir(parents=True)
    (ddpg / "config.json").write_text(json.dumps({"method": "ddpg", "seed": 0}))
    lib = library_summary(mp_libraries([room, ddpg, full])).set_index("seed")
    assert list(lib.index) == [0, 1]  # MP runs only, by seed
    assert lib.loc[0, "n_mps"] == 3 and lib.loc[0, "full_at_epoch"] == 77  # the third add fills a cap of 3
    assert np.isnan(lib.loc[1, "full_at_epoch"]) and lib.loc[1, "max_mps"] == 4
    assert lib.loc[0, "by_stage"] == "s0: 1 chain, s1: 2 novelty"
    md = library_markdown(lib.reset_index())
    assert "| 0 | 3 | 3 | 77 | s0: 1 chain, s1: 2 novelty |" in md and "| 1 | 2 | 4 | never |" in md
