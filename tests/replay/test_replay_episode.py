"""Episode file: round trip, atomic write, clear errors on bad files; recorder and wrapper; FCD export."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from hmp.replay import EpisodeFileError, EpisodeRecord, RecordEpisode, write_fcd
from hmp.replay.episode import POSE_FIELDS

from replay_helpers import STEPS


def test_record_holds_the_episode(recorded):
    r = recorded
    assert r.n_steps == STEPS and r.n_frames == STEPS + 1
    assert r.vehicle_ids[0] == "host" and set(r.vehicle_roles) == {"host", "lane_change", "left_turn", "u_turn"}
    assert r.poses.shape == (STEPS + 1, 4, len(POSE_FIELDS)) and not np.isnan(r.poses).any()
    assert r.actions.shape == (STEPS, 1) and r.rewards.shape == (STEPS,)
    assert r.mp.tolist() == [k // 20 for k in range(STEPS)] and r.hierarchical
    assert r.seed == 0 and r.method == "test-method" and r.extra == {"note": "pytest"}
    assert (r.vehicle_length_m, r.vehicle_width_m) == (4.5, 1.8)
    assert len(r.net_sha256) == 64 and r.net_file.endswith(".net.xml") and r.sumocfg.endswith(".sumocfg")
    assert r.episode_spec["subtasks"]["lane_change"]["moved"] is True
    for key in ("r_vel", "r_living", "r_col", "r_goal", "collision", "goal", "progress_m", "speed_mps",
                "subtask_lane_change_present", "subtask_u_turn_moved", "subtask_left_turn_passed"):
        assert key in r.info and r.info[key].shape == (STEPS,)
    assert r.info["collision"].dtype == bool and r.info["r_vel"].dtype == np.float64
    assert not r.info["terminated"].any() and not r.info["truncated"].any() and r.outcome() == "unfinished"
    np.testing.assert_allclose(r.rewards, r.info["r_vel"] + r.info["r_living"] + r.info["r_col"] + r.info["r_goal"])
    # a subtask vehicle really moves (v1: it sets off once the host's time gap to it is short), and the host drives
    lc = r.pose("lane_change", ("x_m", "y_m"))
    assert np.hypot(*(lc[-1] - lc[0])) > 3.0
    assert r.pose("host", "v_mps")[-1] > 4.0
    # the SUMO pose is the front bumper: 4.5 m vehicles, centre to front along the heading
    c, f = r.pose("host", ("x_m", "y_m")), r.front_xy("host")
    assert np.allclose(np.hypot(*(f - c).T), np.hypot(*(f - c).T)[0]) and 1.0 < np.hypot(*(f - c)[0]) < 3.0
    yaw = r.pose("host", "yaw_rad")
    np.testing.assert_allclose(r.pose("host", "angle_deg"), 90.0 - np.degrees(yaw))


def test_save_load_round_trip(recorded, tmp_path):
    path = recorded.save(tmp_path / "sub" / "ep.npz")
    back = EpisodeRecord.load(path)
    assert back == recorded
    assert back.poses.dtype == np.float64 and back.mp.dtype == np.int64
    assert [p.name for p in path.parent.iterdir()] == ["ep.npz"]  # no temporary file left behind
    recorded.save(path)  # overwriting is fine (os.replace)
    assert EpisodeRecord.load(path) == recorded


def test_string_mp_ids_and_missing_vehicles_round_trip(recorded, tmp_path):
    import dataclasses

    poses = recorded.poses.copy()
    poses[10:20, 3] = np.nan  # the u_turn vehicle is absent for a while
    mp = np.array(["" if k < 5 else f"mp{k // 20}" for k in range(STEPS)])
    rec = dataclasses.replace(recorded, poses=poses, mp=mp, seed=None)
    back = EpisodeRecord.load(rec.save(tmp_path / "s.npz"))
    assert back == rec and back.mp.dtype.kind == "U" and back.seed is None and back != recorded


def _bad(tmp_path, name, data: bytes):
    p = tmp_path / name
    p.write_bytes(data)
    return p


def test_load_errors_are_one_clear_line(episode_file, tmp_path):
    raw = episode_file.read_bytes()
    cases = {
        tmp_path / "missing.npz": "not found",
        _bad(tmp_path, "garbage.npz", b"this is not an episode\n" * 10): "not an hmp episode file",
        _bad(tmp_path, "empty.npz", b""): "",
        _bad(tmp_path, "truncated.npz", raw[: len(raw) // 2]): "",
        _bad(tmp_path, "flipped.npz", raw[:200] + bytes(b ^ 0xFF for b in raw[200:400]) + raw[400:]): "",
    }
    np.save(tmp_path / "plain.npy", np.zeros(3))
    cases[tmp_path / "plain.npy"] = "expected an .npz archive"
    # a well-formed archive of the wrong version, and one that is missing an array
    with np.load(episode_file) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"][()]))
    np.savez(tmp_path / "v99.npz", **{**arrays, "meta": np.array(json.dumps({**meta, "version": 99}))})
    cases[tmp_path / "v99.npz"] = "version 99 is not supported"
    np.savez(tmp_path / "nopose.npz", **{k: v for k, v in arrays.items() if k != "poses"})
    cases[tmp_path / "nopose.npz"] = "missing poses"
    np.savez(tmp_path / "other.npz", a=np.zeros(2))
    cases[tmp_path / "other.npz"] = "no 'meta' entry"
    for path, expected in cases.items():
        with pytest.raises(EpisodeFileError) as err:
            EpisodeRecord.load(path)
        msg = str(err.value)
        assert "\n" not in msg and msg.startswith(str(path)) and expected in msg, msg


def test_truncated_member_is_reported(episode_file, tmp_path):
    """A zip whose central directory survives but whose data is damaged (bad CRC / zlib stream)."""
    src = zipfile.ZipFile(episode_file)
    out = tmp_path / "crc.npz"
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_STORED) as z:
        for info in src.infolist():
            data = src.read(info)
            z.writestr(info.filename, data[: len(data) // 2] if info.filename == "poses.npy" else data)
    with pytest.raises(EpisodeFileError, match="corrupt or truncated"):
        EpisodeRecord.load(out)


def test_wrapper_writes_one_file_per_episode(tmp_path):
    from hmp.env import EnvConfig, IntersectionEnv

    env = RecordEpisode(IntersectionEnv(presence=1.0, config=EnvConfig(max_steps=12)), tmp_path, method="flat", fcd=True)
    try:
        for seed in (3, 4):
            env.reset(seed=seed)
            done = False
            while not done:
                _, _, term, trunc, _ = env.step([0.5])
                done = term or trunc
        env.reset(seed=5)
        env.step([0.5])  # an episode cut short by close() is saved too
    finally:
        env.close()
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["flat-00000-seed3.fcd.xml", "flat-00000-seed3.npz", "flat-00001-seed4.fcd.xml",
                     "flat-00001-seed4.npz", "flat-00002-seed5.fcd.xml", "flat-00002-seed5.npz"]
    r = EpisodeRecord.load(tmp_path / "flat-00001-seed4.npz")
    assert r.n_steps == 12 and r.seed == 4 and r.method == "flat" and not r.hierarchical
    assert r.mp.tolist() == [-1] * 12 and bool(r.info["step"][-1] == 12)
    assert r.info["truncated"][-1] and r.outcome() in ("time-out", "collision", "goal")
    assert EpisodeRecord.load(tmp_path / "flat-00002-seed5.npz").n_steps == 1


def test_fcd_export_reads_back_with_sumolib(recorded, tmp_path):
    import sumolib

    path = write_fcd(recorded, tmp_path / "ep.fcd.xml")
    steps = list(sumolib.output.parse(str(path), "timestep"))
    assert len(steps) == recorded.n_frames
    for k, ts in enumerate(steps):
        assert math.isclose(float(ts.time), k * recorded.step_length_s, abs_tol=1e-6)
        vehicles = {v.id: v for v in ts.vehicle}
        assert set(vehicles) == set(recorded.vehicle_ids)
        for j, vid in enumerate(recorded.vehicle_ids):
            v = vehicles[vid]
            fx, fy = recorded.front_xy(vid)[k]
            assert abs(float(v.x) - fx) < 1e-3 and abs(float(v.y) - fy) < 1e-3
            assert 0.0 <= float(v.angle) < 360.0
            d = (float(v.angle) - recorded.pose(vid, "angle_deg")[k]) % 360.0
            assert min(d, 360.0 - d) < 1e-3
            assert abs(float(v.speed) - recorded.pose(vid, "v_mps")[k]) < 1e-3
            assert v.type == recorded.vehicle_roles[j]
    # lanes: the host starts on its route's first lane; parse_fast (SUMO's fast reader) agrees on positions
    first = {v.id: v for v in steps[0].vehicle}
    assert first["host"].lane == "S2C_1" and first["lane_change"].lane == "S2C_0"
    fast = list(sumolib.xml.parse_fast(str(path), "vehicle", ["id", "x", "y"]))
    assert len(fast) == recorded.n_frames * len(recorded.vehicle_ids)
    assert abs(float(fast[-1].x) - recorded.front_xy(fast[-1].id)[-1][0]) < 1e-3


def test_importing_replay_pulls_in_no_torch_and_no_libsumo():
    code = ("import sys, hmp.replay, hmp.replay.player, hmp.replay.recorder, hmp.replay.fcd, hmp.cli.replay_command\n"
            "from hmp.replay import EpisodeRecord, replay, write_fcd, RecordEpisode\n"
            "bad = [m for m in ('torch', 'libsumo') if m in sys.modules]\n"
            "print(bad); sys.exit(1 if bad else 0)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
