"""An episode depends on its seed only, never on what ran before it in the process (DESIGN §8).

The speed profile of a scripted vehicle was once cached per (path, speed rounded to 1 mm/s) and computed at
the speed of the first episode that filled the key, so a later episode whose speed rounded the same got a
profile up to 0.5 mm/s off, and its trajectory depended on the episodes before it. These tests pick such
a colliding episode on purpose. With SUMO's own background traffic on, the same holds for every vehicle."""

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

HISTORY = 300  # episodes run before the one compared


def _trajectory(env, seed: int) -> np.ndarray:
    """A host holding 5 m/s, every subtask present and moving: every observation of the episode."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    while True:
        obs, _, term, trunc, _ = env.step([float(np.clip((5.0 - obs[3]) / 0.5, -1, 1))])
        out.append(obs)
        if term or trunc:
            return np.array(out)


def _speeds(env) -> dict[str, float]:
    return {n: d["speed_mps"] for n, d in env.episode_spec["subtasks"].items()}


@pytest.mark.long
@pytest.mark.parametrize("background", ["none", "dense"])
def test_an_episode_after_hundreds_of_others_equals_it_in_a_fresh_process(make_env, tmp_path, background):
    env = make_env(presence=1.0, move_probability=1.0, background=background)
    seen: dict[tuple[str, float], float] = {}
    for seed in range(HISTORY):
        env.reset(seed=seed)
        env.step([1.0])
        for n, v in _speeds(env).items():
            seen.setdefault((n, round(v, 3)), v)
    # an episode whose drawn speed rounds like an earlier episode's but is not equal to it
    target = next(s for s in range(10_000, 20_000) if (env.reset(seed=s) or True) and any(
        (n, round(v, 3)) in seen and seen[(n, round(v, 3))] != v for n, v in _speeds(env).items()))
    after_history = _trajectory(env, target)
    env.close()
    out = tmp_path / "fresh.npy"
    code = textwrap.dedent(f"""
        import numpy as np, sys
        sys.path.insert(0, {json.dumps(str(__import__('pathlib').Path(__file__).parent))})
        from test_history import _trajectory
        from hmp.env import IntersectionEnv
        env = IntersectionEnv(presence=1.0, move_probability=1.0, background={background!r})
        np.save({json.dumps(str(out))}, _trajectory(env, {target}))
        env.close()
    """)
    subprocess.run([sys.executable, "-c", code], check=True)
    fresh = np.load(out)
    assert fresh.shape == after_history.shape and np.array_equal(fresh, after_history)
