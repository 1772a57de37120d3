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
