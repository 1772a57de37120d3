"""The base-learner setting (hmp.rl.learners, issue 43): a tagged mapping that builds DDPG or TD3, reads every
saved spelling, and the exploration every driver of the MP agent shares."""

import dataclasses

import numpy as np
import pytest

from hmp.config import config_replace
from hmp.rl import DDPG, TD3, DDPGConfig, TD3Config
from hmp.rl.exploration import epsilon_greedy
from hmp.rl.learners import Learner, learner_setting, make_learner


def test_a_mapping_without_kind_is_ddpg_with_those_settings():
    """Every saved config before issue 43 (a DDPGConfig's fields) reads as DDPG's setting."""
    s = Learner({"actor_lr": 5e-4, "critic_hidden": [64, 64]})
    assert s.kind == "ddpg" and s.settings == DDPGConfig(actor_lr=5e-4, critic_hidden=(64, 64))
    assert Learner() == Learner("ddpg") == Learner(DDPGConfig()) == {"kind": "ddpg", **Learner({})}
    assert Learner(TD3Config(policy_delay=3)).settings == TD3Config(policy_delay=3)


def test_a_kind_builds_its_class_with_its_settings():
    s = Learner({"kind": "td3", "policy_delay": 3, "actor_hidden": [16, 16], "critic_hidden": [16, 16]})
    learner = make_learner(s, 8, 1, None, None, seed=4)
    assert type(learner) is TD3 and learner.config.policy_delay == 3 and learner.seed == 4
    assert learner_setting(learner) == s
    assert type(make_learner(Learner(), 8, 1, None, None, seed=0)) is DDPG


@pytest.mark.parametrize("value, message", [
    ({"kind": "sac"}, "learner.kind must be one of ['ddpg', 'td3'], got 'sac'"),
    ({"kind": "td3", "epsilon": 0.1}, "learner (td3): unknown key(s) ['epsilon']"),
    ({"policy_delay": 2}, "learner (ddpg): unknown key(s) ['policy_delay']"),
])
def test_an_unknown_kind_or_key_is_one_error_naming_it(value, message):
    with pytest.raises(ValueError) as exc:
        Learner(value)
    assert str(exc.value).startswith(message)


def test_a_profile_override_changes_only_what_it_names_or_switches_the_kind():
    @dataclasses.dataclass(frozen=True)
    class Holder:
        fallback: Learner = dataclasses.field(default_factory=lambda: Learner({"actor_lr": 5e-4}))

    kept = config_replace(Holder(), {"fallback": {"critic_layer_norm": True}})
    assert kept.fallback.settings == DDPGConfig(actor_lr=5e-4, critic_layer_norm=True)
    switched = config_replace(Holder(), {"fallback": {"kind": "td3", "policy_delay": 4}})
    assert switched.fallback.settings == TD3Config(policy_delay=4)  # another kind starts from its defaults
    with pytest.raises(TypeError):
        kept.fallback["kind"] = "td3"


def test_epsilon_greedy_draws_as_ddpg_act_did():
    """Known answer: epsilon 1 is one random() then act_dim uniforms of the same generator; epsilon 0 is the
    actor's action with no draw; DDPG.act is this function."""
    ddpg = DDPG(8, 1, DDPGConfig(actor_hidden=(16, 16), critic_hidden=(16, 16)), seed=0)
    obs = np.linspace(-1, 1, 8).astype(np.float32)
    rng, ref = np.random.default_rng(7), np.random.default_rng(7)
    ref.random()
    assert np.array_equal(epsilon_greedy(ddpg, obs, 1.0, rng), ref.uniform(-1.0, 1.0, size=1).astype(np.float32))
    before = rng.bit_generator.state
    assert np.array_equal(epsilon_greedy(ddpg, obs, 0.0, rng), ddpg.act_batch(obs)[0])
    assert rng.bit_generator.state == before
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    assert all(np.array_equal(ddpg.act(obs, 0.5, a), epsilon_greedy(ddpg, obs, 0.5, b)) for _ in range(50))
    td3 = TD3(8, 1, TD3Config(actor_hidden=(16, 16), critic_hidden=(16, 16)), seed=0)
    assert np.array_equal(epsilon_greedy(td3, obs, 0.0, rng), td3.act_batch(obs)[0])
