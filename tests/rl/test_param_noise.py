"""Adaptive parameter noise (hmp.rl.exploration.ParamNoise, flat DDPG's ``param_noise``, issue 41): the
output layer alone carries the episode's noise, its scale follows the target distance, epsilon's draws stay
DDPG's, and a checkpoint resumes the same perturbations."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hmp.baselines import FlatDDPG, FlatDDPGConfig
from hmp.rl import DDPG, DDPGConfig
from hmp.rl.exploration import EZGreedyConfig, ParamNoise, ParamNoiseConfig

SMALL = DDPGConfig(actor_hidden=(16, 8), critic_hidden=(16, 8), learning_starts=32, batch_size=16)
LOW, HIGH = -np.ones(3, np.float32), np.ones(3, np.float32)


@pytest.mark.parametrize("field, value", [("initial_std", 0.0), ("target_distance", -1.0), ("adaptation", 1.0),
                                          ("adapt_every_steps", 0), ("batch_size", 0)])
def test_a_bad_setting_names_its_field(field, value):
    with pytest.raises(ValueError, match=f"ParamNoiseConfig.{field}"):
        ParamNoiseConfig(enabled=True, **{field: value})


def test_two_explorations_at_once_are_refused():
    with pytest.raises(ValueError, match="ez and param_noise"):
        FlatDDPGConfig(ez=EZGreedyConfig(enabled=True), param_noise=ParamNoiseConfig(enabled=True))


def test_only_the_output_layer_moves_by_the_generators_draws():
    ddpg = DDPG(3, 1, SMALL, seed=0)
    noise = ParamNoise(ParamNoiseConfig(enabled=True, initial_std=0.5), seed=7)
    before = {k: v.clone() for k, v in ddpg.actor.state_dict().items()}
    p = noise.perturb(ddpg.actor)
    for k, v in ddpg.actor.state_dict().items():  # the actor itself is untouched
        assert torch.equal(v, before[k]), k
    draws = np.random.default_rng(7)
    w_noise = draws.normal(0.0, 0.5, (1, 8)).astype(np.float32)
    b_noise = draws.normal(0.0, 0.5, (1,)).astype(np.float32)
    changed = {k for k, v in p.state_dict().items() if not torch.equal(v, before[k])}
    out = max(k for k in before if k.endswith(".weight") and before[k].dim() == 2)  # the last Linear
    assert changed == {out, out.replace("weight", "bias")}
    torch.testing.assert_close(p.state_dict()[out] - before[out], torch.from_numpy(w_noise))
    torch.testing.assert_close(p.state_dict()[out.replace("weight", "bias")] - before[out.replace("weight", "bias")],
                               torch.from_numpy(b_noise))


@pytest.mark.parametrize("target, factor", [(10.0, 1.01), (1e-9, 1 / 1.01)])
def test_the_scale_grows_below_the_target_and_shrinks_above_it(target, factor):
    ddpg = DDPG(3, 1, SMALL, seed=0)
    noise = ParamNoise(ParamNoiseConfig(enabled=True, target_distance=target), seed=1)
    d = noise.adapt(ddpg, np.random.default_rng(2).uniform(-1, 1, (32, 3)))
    assert d > 0 and noise.std == pytest.approx(0.1 * factor)


def _agent(param_noise: bool, seed: int = 0) -> FlatDDPG:
    cfg = FlatDDPGConfig(ddpg=SMALL, param_noise=ParamNoiseConfig(enabled=param_noise, adapt_every_steps=5, batch_size=8))
    return FlatDDPG(LOW, HIGH, cfg, seed=seed)


def _episode(agent: FlatDDPG, rng: np.random.Generator, steps: int = 12) -> list[np.ndarray]:
    acts = []
    for _ in range(steps):
        obs = rng.uniform(-1, 1, 3).astype(np.float32)
        a = agent.act(obs, explore=True)
        acts.append(a)
        agent.observe(obs, a, float(rng.normal()), rng.uniform(-1, 1, 3).astype(np.float32), False, False, {})
    agent.end_episode()
    return acts


def test_one_perturbation_an_episode_and_epsilons_uniform_draws_stay_ddpgs():
    on, off = _agent(True), _agent(False)
    obs = np.zeros(3, np.float32)
    # at epsilon 1 (the schedule's start) both draw the same uniform actions from DDPG's generator
    assert np.array_equal(on.act(obs, explore=True), off.act(obs, explore=True))
    on.epsilon = off.epsilon = lambda steps: 0.0  # now every action is the (perturbed) actor's
    first = on.act(obs, explore=True)
    perturbed = on.param_noise.actor
    assert np.array_equal(on.act(obs, explore=True), first) and on.param_noise.actor is perturbed  # the same all episode
    assert not np.array_equal(first, off.act(obs, explore=True))  # not the actor's own action
    assert np.array_equal(on.act(obs, explore=False), off.act(obs, explore=False))  # greedy: the actor itself
    on.end_episode()
    assert on.param_noise.actor is None
    assert not np.array_equal(on.act(obs, explore=True), first)  # a new episode, a new perturbation


def test_a_checkpoint_resumes_the_scale_and_the_perturbations(tmp_path):
    agent = _agent(True)
    agent.epsilon = lambda steps: 0.0  # every action the perturbed actor's
    rng = np.random.default_rng(3)
    for _ in range(6):
        _episode(agent, rng)
    assert agent.param_noise.std != 0.1  # adapted
    agent.save(tmp_path)
    resumed = FlatDDPG.load(tmp_path)
    resumed.epsilon = agent.epsilon
    assert resumed.param_noise.std == agent.param_noise.std
    a, b = _episode(agent, np.random.default_rng(4)), _episode(resumed, np.random.default_rng(4))
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
