"""Replay fixtures: one short recorded episode per test session (its libsumo env is closed right after)."""

from __future__ import annotations

import pytest

from replay_helpers import STEPS  # 5 s: the lane_change vehicle sets off within them


@pytest.fixture(scope="session")
def recorded():
    """An ``EpisodeRecord`` of STEPS steps, all subtasks present and moving, with MP ids 0,1,2."""
    from hmp.env import IntersectionEnv
    from hmp.replay import EpisodeRecorder

    env = IntersectionEnv(presence=1.0, move_probability=1.0)
    try:
        rec = EpisodeRecorder()
        obs, _ = env.reset(seed=0)
        rec.start(env, 0, "test-method", note="pytest")
        for k in range(STEPS):
            action = [1.0 if obs[3] < 5.0 else 0.0]
            obs, r, term, trunc, info = env.step(action)
            rec.record(env, action, r, info, mp_id=k // 20, terminated=term, truncated=trunc)
            assert not (term or trunc), "the test episode should last STEPS steps"
        return rec.finish()
    finally:
        env.close()


@pytest.fixture(scope="session")
def episode_file(recorded, tmp_path_factory):
    return recorded.save(tmp_path_factory.mktemp("episode") / "ep.npz")
