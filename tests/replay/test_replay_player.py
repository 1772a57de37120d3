"""Replay in sumo-gui through TraCI, headless (Xvfb): frames rendered, vehicles exactly where recorded."""

from __future__ import annotations

import numpy as np
import pytest

from hmp.replay import replay
from hmp.replay.player import ReplayError, frame_range, mp_legend

from replay_helpers import needs_gui


@needs_gui
def test_headless_replay_places_every_vehicle_where_it_was(recorded, tmp_path):
    shots = tmp_path / "frames"
    res = replay(recorded, screenshot_dir=shots)
    assert res.frames == list(range(recorded.n_frames))
    # every frame rendered, as a PNG, and the picture changes as the vehicles move
    import imageio.v2 as imageio

    assert [p.name for p in res.screenshots] == [f"frame_{k:05d}.png" for k in res.frames]
    assert sorted(p.name for p in shots.iterdir()) == [p.name for p in res.screenshots]
    first, last = imageio.imread(res.screenshots[0]), imageio.imread(res.screenshots[-1])
    assert first.ndim == 3 and first.shape[0] > 200 and first.shape[1] > 200
    assert first.shape == last.shape and np.any(first != last)
    assert len({p.read_bytes() for p in res.screenshots[::10]}) == len(res.screenshots[::10])
    # positions read back from SUMO after each step = the recorded front-bumper poses (1 cm)
    for vid in recorded.vehicle_ids:
        err = np.abs(res.positions[vid] - recorded.front_xy(vid)[res.frames])
        assert np.nanmax(err) < 0.01, (vid, np.nanmax(err))
        assert not np.isnan(res.positions[vid]).any()
        d = (res.angles[vid] - recorded.pose(vid, "angle_deg")[res.frames]) % 360.0
        assert np.max(np.minimum(d, 360.0 - d)) < 0.01
    assert res.sizes == {vid: (4.5, 1.8) for vid in recorded.vehicle_ids}  # length, width in SUMO


@needs_gui
def test_follow_camera_step_range_and_gif(recorded, tmp_path):
    res = replay(recorded, follow=True, start=30, end=35, screenshot_dir=tmp_path / "f", gif=tmp_path / "ep.gif")
    assert res.frames == [30, 31, 32, 33, 34, 35] and len(res.screenshots) == 6
    assert res.gif is not None and res.gif.stat().st_size > 0
    import imageio.v2 as imageio

    assert len(imageio.mimread(res.gif)) == 6
    err = np.abs(res.positions["host"] - recorded.front_xy("host")[30:36])
    assert err.max() < 0.01


def test_frame_range_and_legend(recorded):
    assert frame_range(recorded) == list(range(recorded.n_frames))
    assert frame_range(recorded, 45, 10_000) == list(range(45, recorded.n_frames))
    with pytest.raises(ReplayError, match="outside"):
        frame_range(recorded, recorded.n_frames)
    with pytest.raises(ReplayError, match="before --start"):
        frame_range(recorded, 10, 5)
    assert [(m, name) for m, name, _ in mp_legend(recorded)] == [("0", "red"), ("1", "orange"), ("2", "yellow")]


@needs_gui
def test_frame_k_picture_shows_frame_k(recorded, tmp_path):
    """sumo-gui writes a screenshot at the next step: the player must not be one frame off."""
    import dataclasses

    import imageio.v2 as imageio

    n = 4
    poses = recorded.poses[: n + 1, :1].copy()
    poses[:, 0, 4] = -40.0 + 20.0 * np.arange(n + 1)  # host front bumper jumps 20 m east per frame
    poses[:, 0, 5], poses[:, 0, 6] = 1.75, 90.0
    rec = dataclasses.replace(recorded, poses=poses, vehicle_ids=["host"], vehicle_roles=["host"],
                              actions=recorded.actions[:n], rewards=recorded.rewards[:n], mp=recorded.mp[:n] * 0 - 1,
                              info={})
    res = replay(rec, screenshot_dir=tmp_path)
    xs = []
    for p in res.screenshots:
        im = imageio.imread(p)[..., :3].astype(int)
        red = (im[..., 0] > 180) & (im[..., 1] < 80) & (im[..., 2] < 80)  # the red host
        xs.append(np.nonzero(red)[1].mean())
    steps = np.diff(xs)
    assert np.all(steps > 0) and np.ptp(steps) < 0.1 * steps.mean(), xs  # evenly spaced: one frame each
    # frame 0 is left of the centre by the same amount as frame n is right of it (view fits all frames)
    width = imageio.imread(res.screenshots[0]).shape[1]
    assert abs((xs[0] + xs[-1]) / 2 - width / 2) < 0.05 * width


def test_the_legend_names_the_fallback(recorded):
    """Steps with no MP in use (mp = -1: the fallback drives, red) were missing from the legend (issue 44)."""
    import copy

    from hmp.replay.player import host_legend

    rec = copy.deepcopy(recorded)
    assert "fallback" not in host_legend(rec)
    rec.mp[:10] = -1
    line = host_legend(rec)
    assert line.startswith("host colour = motion primitive in use: MP 0 red")
    assert line.endswith(f"fallback (mp = -1, no MP in use) red, 10 of {rec.n_steps} steps"), line
