"""A digest of seeded env steps: observations, rewards, terminated/truncated and every info item (key, type
and value, through ``repr``), so that a change to the env step's Python (issue 42) can be shown to leave
every step identical.

    PYTHONPATH=<checkout> .venv/bin/python experiments/env_digest/env_digest.py [STEPS]

prints one JSON line per background density (none, light, dense): ``{"background", "steps", "episodes",
"sha256"}``. ``digests.json`` beside this file holds the lines printed by main's code at d5f6217 (the
command is in its ``recorded_with``); ``tests/env/test_env_digest.py`` checks the checkout against them.
The actions are seeded uniform draws in [-0.5, 1] (the host meets the subtasks), passed in the forms callers use (a float32 array of
shape (1,), a Python float, a list), and every episode is reset with its own seed.
"""

from __future__ import annotations

import hashlib
import json
import sys

import numpy as np

from hmp.env import IntersectionEnv

DENSITIES = ("none", "light", "dense")
STEPS = 20_000


def _feed(h, obs, reward=None, term=None, trunc=None, info=None) -> None:
    h.update(np.asarray(obs).dtype.str.encode() + np.asarray(obs).tobytes())
    h.update(repr((reward, type(reward).__name__, term, trunc)).encode())
    if info is not None:
        h.update(repr(sorted((k, type(v).__name__, repr(v)) for k, v in info.items())).encode())


def env_digest(background: str, steps: int = STEPS, seed: int = 0) -> dict:
    """The digest of ``steps`` seeded steps of v1 with every subtask present w.p. 0.5 (resets included)."""
    env = IntersectionEnv(presence=0.5, background=background)
    rng = np.random.default_rng(seed)
    h = hashlib.sha256()
    episode = 0
    try:
        obs, info = env.reset(seed=seed * 100_000 + episode)
        _feed(h, obs, info=info)
        for t in range(steps):
            a = rng.uniform(-0.5, 1.0)  # mostly forward: episodes reach the subtasks, collide, arrive
            action = (np.array([a], dtype=np.float32), float(a), [a])[t % 3]
            obs, r, term, trunc, info = env.step(action)
            _feed(h, obs, r, term, trunc, info)
            if term or trunc:
                episode += 1
                obs, info = env.reset(seed=seed * 100_000 + episode)
                _feed(h, obs, info=info)
    finally:
        env.close()
    return {"background": background, "steps": steps, "episodes": episode, "sha256": h.hexdigest()}


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else STEPS
    for d in DENSITIES:
        print(json.dumps(env_digest(d, n)), flush=True)
