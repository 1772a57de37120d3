"""Stable-Baselines3 as an outside consumer of the env: its checker is silent on the env as it is and as
``gym.make(..., normalize_obs=True)`` gives it, and its DDPG trains (the full SB3 TD3 run that reaches the
goal is ``examples/sb3_td3.py``, not a test)."""

import warnings

import gymnasium as gym
import numpy as np
import torch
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
    obs0 = env.reset(seed=0)[0]
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    action0, _ = model.predict(obs0, deterministic=True)
    model.learn(total_timesteps=500)
    # it trained on this env's transitions: 500 of them in its memory, one gradient step for each past the
    # first 100, and the memory is what the env gives from the seed SB3 reset it with (0) and the actions
    # SB3 stepped it with, step for step (an auto-reset would be unseeded: the env's own generator goes on)
    buf = model.replay_buffer
    assert model.num_timesteps == 500 and buf.pos == 500 and model._n_updates == 400
    obs = env.reset(seed=0)[0]
    for i in range(500):
        assert np.array_equal(buf.observations[i, 0], obs), i
        a = model.policy.unscale_action(buf.actions[i])[0]  # what SB3 passed to env.step (its memory is scaled)
        obs, r, term, trunc, _ = env.step(a)
        assert buf.rewards[i, 0] == np.float32(r) and buf.dones[i, 0] == (term or trunc), i
        assert buf.timeouts[i, 0] == (trunc and not term), i
        if not (term or trunc):
            assert np.array_equal(buf.next_observations[i, 0], obs), i
        else:
            obs = env.reset()[0]
    after = model.policy.state_dict()
    assert all(torch.isfinite(v).all() for v in after.values() if v.is_floating_point())
    for net in ("actor.", "critic."):  # both networks moved from their initial weights
        assert any(not torch.equal(v, after[k]) for k, v in before.items() if k.startswith(net)), net
    action, _ = model.predict(obs0, deterministic=True)
    assert action.shape == (1,) and np.all(np.abs(action) <= 1.0) and not np.array_equal(action, action0)
    env.close()
    scaled = gym.make("hmp/Intersection-v1", presence=1.0, normalize_obs=True)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_on_seeds(check_env, scaled, warn=True)
    finally:
        scaled.close()
