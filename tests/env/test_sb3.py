"""Stable-Baselines3 as an outside consumer of the env: its checker is silent on the env as it is and as
``gym.make(..., normalize_obs=True)`` gives it, and its DDPG trains (the full SB3 TD3 run that reaches the
goal is ``examples/sb3_td3.py``, not a test)."""

import warnings

import gymnasium as gym
import numpy as np
from checker_helpers import check_on_seeds


def test_sb3_checker_and_ddpg_train_500_steps(make_env, tmp_path):
    from stable_baselines3 import DDPG
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.env_checker import check_env

    env = make_env(presence=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test
        check_on_seeds(check_env, env, warn=True)
    model = DDPG("MlpPolicy", env, learning_starts=100, batch_size=64, seed=0, device="cpu",
                 policy_kwargs={"net_arch": [400, 300]}, verbose=0)
    model.set_logger(configure(str(tmp_path), []))  # SB3's default logger leaves an SB3-<date> folder in /tmp
    model.learn(total_timesteps=500)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert action.shape == (1,) and np.all(np.abs(action) <= 1.0)
    env.close()
    scaled = gym.make("hmp/Intersection-v1", presence=1.0, normalize_obs=True)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_on_seeds(check_env, scaled, warn=True)
    finally:
        scaled.close()
