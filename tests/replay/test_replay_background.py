"""Episodes with SUMO's own background traffic: recorded with role "background", replayed where they were
(from the frame they entered to the one they left), grey, counted in the legend, typed in FCD XML."""

from __future__ import annotations

import numpy as np
import pytest

from replay_helpers import needs_gui


# one worker under pytest-xdist (make test): the module-scoped fixture `with_background` is built once, not on each
pytestmark = pytest.mark.xdist_group("test_replay_background")


@pytest.fixture(scope="module")
def with_background():
    from hmp.env import IntersectionEnv
    from hmp.replay import EpisodeRecorder

    env = IntersectionEnv(presence=1.0, move_probability=1.0, background="dense")
    try:
        rec = EpisodeRecorder()
        obs, _ = env.reset(seed=1)
        rec.start(env, 1, "blind")
        for _ in range(60):
            action = [float(np.clip((5.0 - obs[3]) / 0.5, -1, 1))]
            obs, r, term, trunc, info = env.step(action)
            rec.record(env, action, r, info, terminated=term, truncated=trunc)
            if term or trunc:
                break
        return rec.finish()
    finally:
        env.close()


def test_background_vehicles_are_recorded_with_their_role(with_background):
    rec = with_background
    bg = [j for j, role in enumerate(rec.vehicle_roles) if role == "background"]
    assert len(bg) >= 5 and all(rec.vehicle_ids[j].startswith("bg") for j in bg)
    assert rec.episode_spec["background"] == "dense"
    present = ~np.isnan(rec.poses[:, bg, 0])
    assert (~present).any(), "in 6 s of dense traffic some vehicle enters or leaves: NaN in its other frames"
    assert present[0].sum() >= 3  # the warm-up put traffic on the road before the episode's first frame


def test_fcd_types_background_vehicles(with_background, tmp_path):
    import sumolib

    from hmp.replay.fcd import write_fcd

    path = write_fcd(with_background, tmp_path / "ep.fcd.xml")
    types = {v.id: v.type for step in sumolib.output.parse(str(path), "timestep") for v in (step.vehicle or [])}
    bg = {vid for vid, role in zip(with_background.vehicle_ids, with_background.vehicle_roles) if role == "background"}
    assert bg and {types[v] for v in bg} == {"background"} and types["host"] == "host"


def test_legend_counts_background_vehicles_grey(with_background):
    from hmp.replay.player import BACKGROUND_COLOR, _vehicle_color, log_legend

    lines: list[str] = []
    log_legend(with_background, lines.append)
    n_bg = with_background.vehicle_roles.count("background")
    assert lines[-1] == f"background traffic (dense): {n_bg} SUMO-driven vehicle(s), grey"
    assert "bg" not in lines[0]  # the subtask vehicles are named one by one, the background ones counted
    assert _vehicle_color("background", with_background) == BACKGROUND_COLOR
    from hmp.sumo.background_traffic import BACKGROUND_COLOR as SUMO_GREY

    assert BACKGROUND_COLOR == SUMO_GREY  # sumo-gui draws them grey while they run, and so does the replay


@needs_gui
def test_replay_places_background_vehicles_where_they_were(with_background, tmp_path):
    from hmp.replay import replay

    rec = with_background
    res = replay(rec, screenshot_dir=tmp_path / "frames")
    for vid, role in zip(rec.vehicle_ids, rec.vehicle_roles):
        want = rec.front_xy(vid)[res.frames]
        got = res.positions[vid]
        there = ~np.isnan(want[:, 0])
        assert np.isnan(got[~there]).all(), vid  # not in the replay where it was not in the episode
        assert np.nanmax(np.abs(got[there] - want[there])) < 0.01, (vid, role)
