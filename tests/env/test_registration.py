"""``import hmp`` registers the Gymnasium ids cheaply; ``normalize_obs=True`` gives hmp's own agents'
input scaling to outside learners; ``info["is_success"]`` is the goal flag SB3 reads."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

from hmp.registration import ENTRY_POINT, ENVS
from checker_helpers import check_on_seeds


def test_import_hmp_registers_every_id_without_torch_or_sumo():
    code = ("import sys, gymnasium as gym, hmp\n"
            "heavy = sorted(m for m in ('torch', 'libsumo', 'traci', 'sumolib', 'hmp.env') if m in sys.modules)\n"
            "print(heavy, [gym.spec(i).entry_point for i in hmp.registration.ENVS])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == f"[] {[ENTRY_POINT] * len(ENVS)}"
    assert {"hmp/Intersection-v0", "hmp/Intersection-v1"} <= set(ENVS)


@pytest.fixture
def made():
    """``gym.make`` envs, closed afterwards (one libsumo simulation per process)."""
    envs = []

    def _make(*args, **kwargs):
        for e in envs:
            e.close()
        envs.append(gym.make(*args, **kwargs))
        return envs[-1]

    yield _make
    for e in envs:
        e.close()


def test_normalize_obs_is_the_scaling_hmps_agents_use(made):
    from hmp.rl import BoxScaler

    env = made("hmp/Intersection-v1", presence=1.0, move_probability=1.0, normalize_obs=True)
    raw_space = env.unwrapped.observation_space
    assert env.observation_space == gym.spaces.Box(-1.0, 1.0, (8,), np.float32)
    agents = BoxScaler(raw_space.low, raw_space.high)  # what FlatDDPG/HierarchicalAgent build from the env
    obs, _ = env.reset(seed=5)
    for _ in range(60):
        raw = env.unwrapped._observe()
        assert obs.dtype == np.float32 and env.observation_space.contains(obs), obs
        assert np.array_equal(obs, agents(raw)) and np.array_equal(obs, agents(torch.from_numpy(raw)).numpy())
        obs, *_ = env.step([1.0])


def test_the_wrapped_env_passes_gymnasiums_checker(made):
    from hmp.env import ScaleObservation

    env = made("hmp/Intersection-v1", presence=1.0, normalize_obs=True)
    wrapped = env.env.env  # under gym.make's OrderEnforcing and PassiveEnvChecker
    assert isinstance(wrapped, ScaleObservation)
    with warnings.catch_warnings():
        warnings.filterwarnings("error")  # anything the checker says fails the test, but that this is a wrapper
        warnings.filterwarnings("ignore", message=".*different from the unwrapped version")
        check_on_seeds(check_env, wrapped, skip_render_check=True)
    plain = made("hmp/Intersection-v1", presence=0.0)
    assert not isinstance(plain.env.env, ScaleObservation) and plain.observation_space.high.max() > 100


def test_is_success_is_the_goal_flag(made):
    env = made("hmp/Intersection-v1", presence=0.0)
    obs, info = env.reset(seed=0)
    flags = []
    while True:
        obs, r, term, trunc, info = env.step([np.clip((5.0 - obs[3]) / 0.5, -1.0, 1.0)])
        flags.append((info["is_success"], info["goal"]))
        if term or trunc:
            break
    assert all(s is g for s, g in flags) and flags[-1] == (True, True) and not any(s for s, _ in flags[:-1])
