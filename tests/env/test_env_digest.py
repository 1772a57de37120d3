"""The env step (observations, rewards, terminated/truncated, info) is unchanged, bit for bit, from the code
of main at d5f6217 (issue 42): 20,000 seeded steps per background density against digests recorded then
(experiments/env_digest/digests.json, with the command that recorded them).

The suite runs 2,000 steps per density (about 3 s of CPU); ``HMP_ENV_DIGEST_FULL=1`` adds the 20,000-step
digests (about 30 s of CPU), which a change to the env step's Python should pass before it merges."""

from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parents[2] / "experiments" / "env_digest"
RECORDED = json.loads((HERE / "digests.json").read_text())["digests"]


def _module():
    spec = importlib.util.spec_from_file_location("env_digest", HERE / "env_digest.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


FULL = os.environ.get("HMP_ENV_DIGEST_FULL") == "1"


@pytest.mark.parametrize("steps", [2_000, pytest.param(20_000, marks=pytest.mark.skipif(
    not FULL, reason="20,000 steps a density: set HMP_ENV_DIGEST_FULL=1"))])
@pytest.mark.parametrize("background", ["none", "light", "dense"])
def test_env_steps_match_the_recorded_digest(background, steps):
    got = _module().env_digest(background, steps)
    want = RECORDED[str(steps)][background]
    assert (got["episodes"], got["sha256"]) == (want["episodes"], want["sha256"])


def test_digest_sees_a_one_ulp_change_of_one_observation(monkeypatch):
    """The digest can fail: one observation moved by one float32 ulp, at one step, changes it."""
    from hmp.env import IntersectionEnv

    mod = _module()
    real, calls = IntersectionEnv._observe, {"n": 0}

    def observe(self):
        obs = real(self)
        calls["n"] += 1
        if calls["n"] == 500:
            obs[3] = np.nextafter(obs[3], np.float32(np.inf))
        return obs

    monkeypatch.setattr(IntersectionEnv, "_observe", observe)
    got = mod.env_digest("none", 2_000)
    assert got["sha256"] != RECORDED["2000"]["none"]["sha256"]
    monkeypatch.setattr(IntersectionEnv, "_observe", real)
    assert mod.env_digest("none", 2_000)["sha256"] == RECORDED["2000"]["none"]["sha256"]
