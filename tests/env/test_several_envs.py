"""The everyday patterns of outside learners, several envs in one process (issue 31), each on a tiny
budget: ``gym.make_vec(..., vectorization_mode="sync")``, SB3's ``make_vec_env(..., n_envs=4)``, SB3's
``EvalCallback`` with its own evaluation env, and two ``gym.make`` envs alive at once. The first env of the
process takes libsumo, the others TraCI (one warning), and every env runs the episodes of its seed."""

from __future__ import annotations

import csv

import gymnasium as gym
import numpy as np
import pytest

import hmp  # noqa: F401  (registers the ids)
from hmp.env import EnvConfig, IntersectionEnv
from hmp.sumo import SumoSession, backend

ENV_ID = "hmp/Intersection-v1"


@pytest.fixture
def fresh_process_state(monkeypatch):
    """libsumo free and the one-time warning not yet given, as in a fresh process."""
    assert SumoSession._live is None, "a test before this one left a libsumo session open"
    monkeypatch.setattr(backend, "_warned", False)


def _backends(envs) -> list[str]:
    return [e.unwrapped.bridge.session.active_backend for e in envs]


def _fallback_warnings(record) -> int:
    return sum("runs SUMO through TraCI" in str(w.message) for w in record)


def test_make_vec_sync_with_4_envs(fresh_process_state):
    cfg = EnvConfig(max_steps=30)
    envs = gym.make_vec(ENV_ID, num_envs=4, vectorization_mode="sync", presence=1.0, config=cfg)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (45, 4, 1)).astype(np.float32)
    try:
        with pytest.warns(RuntimeWarning) as record:
            obs, _ = envs.reset(seed=10)
        assert _fallback_warnings(record) == 1
        assert _backends(envs.envs) == ["libsumo", "traci", "traci", "traci"]
        seen, ends = [obs], 0
        for a in actions:  # past max_steps: every env autoresets once
            obs, rewards, term, trunc, _ = envs.step(a)
            assert obs.shape == (4, 8) and np.all(np.isfinite(obs)) and rewards.shape == (4,)
            seen.append(obs)
            ends += int(np.sum(term | trunc))
        assert ends >= 4
    finally:
        envs.close()
    single = IntersectionEnv(presence=1.0, config=cfg, sumo_backend="traci")  # env 2 is the env of seed 12
    try:
        obs, _ = single.reset(seed=12)
        assert obs.tobytes() == seen[0][2].tobytes()
        for k, a in enumerate(actions):
            obs, _, term, trunc, _ = single.step(a[2])
            assert obs.tobytes() == seen[k + 1][2].tobytes(), k
            if term or trunc:
                break
    finally:
        single.close()


def test_sb3_make_vec_env_with_4_envs(fresh_process_state, tmp_path):
    from stable_baselines3 import DDPG
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.logger import configure

    vec = make_vec_env(ENV_ID, n_envs=4, seed=0,
                       env_kwargs={"presence": 0.0, "normalize_obs": True, "config": EnvConfig(max_steps=40)})
    try:
        with pytest.warns(RuntimeWarning) as record:
            model = DDPG("MlpPolicy", vec, learning_starts=100, batch_size=32, seed=0, device="cpu",
                         policy_kwargs={"net_arch": [32, 32]}, verbose=0)
            model.set_logger(configure(str(tmp_path), []))
            model.learn(total_timesteps=200)
        assert _fallback_warnings(record) == 1
        assert _backends(vec.envs) == ["libsumo", "traci", "traci", "traci"]
        assert model.num_timesteps == 200 and model.replay_buffer.size() == 50  # 50 steps x 4 envs
        assert np.all(np.abs(model.replay_buffer.observations[:50]) <= 1.0)
    finally:
        vec.close()


def _greedy_success(model, env) -> float:
    """Whether the greedy policy reaches the goal on the empty road (every episode there is the same)."""
    obs, _ = env.reset(seed=123)
    while True:
        obs, _, term, trunc, info = env.step(model.predict(obs, deterministic=True)[0])
        if term or trunc:
            return float(info["is_success"])


def test_sb3_eval_callback_with_its_own_env_reports_a_success_rate(fresh_process_state, tmp_path):
    from stable_baselines3 import TD3
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.monitor import Monitor

    cfg = EnvConfig(max_steps=60)
    train = gym.make(ENV_ID, presence=0.0, normalize_obs=True, config=cfg)
    evaluation = Monitor(gym.make(ENV_ID, presence=0.0, normalize_obs=True, config=cfg))
    check = gym.make(ENV_ID, presence=0.0, normalize_obs=True, config=cfg, sumo_backend="traci")
    truth = []

    class Truth(BaseCallback):  # after each evaluation: what the policy evaluated does, driven here
        def _on_step(self) -> bool:
            truth.append(_greedy_success(self.model, check))
            return True

    try:
        callback = EvalCallback(evaluation, n_eval_episodes=2, eval_freq=100, deterministic=True, verbose=0,
                                log_path=str(tmp_path), callback_after_eval=Truth())  # log_path: keep the lists
        model = TD3("MlpPolicy", train, learning_starts=50, batch_size=32, seed=0, device="cpu",
                    policy_kwargs={"net_arch": [32, 32]}, verbose=0)
        model.set_logger(configure(str(tmp_path), ["csv"]))
        with pytest.warns(RuntimeWarning) as record:
            model.learn(total_timesteps=200, callback=callback)
        assert _fallback_warnings(record) == 1
        assert _backends([train, evaluation, check]) == ["libsumo", "traci", "traci"]
        assert [len(s) for s in callback.evaluations_successes] == [2, 2]  # two evaluations of 2 episodes
        with open(tmp_path / "progress.csv") as f:
            rates = [float(r["eval/success_rate"]) for r in csv.DictReader(f) if r.get("eval/success_rate")]
        assert rates == [float(np.mean(s)) for s in callback.evaluations_successes] == truth
    finally:
        for e in (train, evaluation, check):
            e.close()


def test_two_gym_make_envs_alive_at_once(fresh_process_state):
    first = gym.make(ENV_ID, presence=1.0)
    second = gym.make(ENV_ID, presence=1.0)
    try:
        o1, i1 = first.reset(seed=7)
        with pytest.warns(RuntimeWarning) as record:
            o2, i2 = second.reset(seed=7)
        assert _fallback_warnings(record) == 1 and _backends([first, second]) == ["libsumo", "traci"]
        assert o1.tobytes() == o2.tobytes() and i1 == i2
        rng = np.random.default_rng(1)
        for _ in range(150):
            a = rng.uniform(-1.0, 1.0, 1).astype(np.float32)
            r1, r2 = first.step(a), second.step(a)
            assert r1[0].tobytes() == r2[0].tobytes() and r1[1:] == r2[1:]
            if r1[2] or r1[3]:
                break
        first.close()  # the second one goes on alone
        o2, _ = second.reset(seed=8)
        assert second.step([0.0])[0].shape == (8,)
    finally:
        first.close()
        second.close()


def test_the_readme_sb3_snippet_runs(fresh_process_state, monkeypatch, tmp_path):
    """The README's "Use with Stable-Baselines3" code, as printed there, on a tiny budget."""
    from hmp.paths import REPO_ROOT

    text = (REPO_ROOT / "README.md").read_text()
    section = text[text.index("## Use with Stable-Baselines3"):]
    code = section[section.index("```python\n") + len("```python\n"):section.index("```\n")]
    budget = {"50_000": "100", "n_eval_episodes=20": "n_eval_episodes=1", "eval_freq=10_000": "eval_freq=100"}
    for big, small in budget.items():
        assert big in code, big
        code = code.replace(big, small)
    monkeypatch.chdir(tmp_path)  # SB3 writes nothing here without a log folder, but just in case
    scope: dict = {}
    with pytest.warns(RuntimeWarning) as record:
        exec(compile(code, "README.md", "exec"), scope)  # noqa: S102 (the README's own code)
    try:
        assert _fallback_warnings(record) == 1  # make_vec_env's envs: libsumo is the first env's
        assert _backends([scope["env"], scope["eval_env"], *scope["vec"].envs]) == ["libsumo"] + ["traci"] * 5
    finally:
        for e in (scope["env"], scope["eval_env"], scope["vec"]):
            e.close()
