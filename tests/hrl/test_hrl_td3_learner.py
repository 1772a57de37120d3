"""The MP agent on another base learner (issue 43): ``manager.fallback: {kind: td3}`` makes the fallback and,
through it, every MP's policy a TD3; the agent saves, loads, resumes and exports it as it does DDPG."""

import dataclasses
import json

import numpy as np
import pytest

from hmp.agent_interface import run_episode
from hmp.hrl import HierarchicalAgent
from hmp.hrl.agent_config import HierarchicalConfig
from hmp.hrl.manager import ManagerConfig
from hmp.hrl.policy import load_mp_policy, save_mp_policy
from hmp.hrl.quick import toy_config
from hmp.options import PointMassRoadEnv
from hmp.rl import TD3, TD3Config
from hmp.rl.learners import Learner

pytestmark = pytest.mark.xdist_group("test_hrl_td3_learner")  # one worker trains the module's agent

SMALL_TD3 = {"kind": "td3", "actor_hidden": [32, 32], "critic_hidden": [32, 32], "actor_lr": 1e-3,
             "learning_starts": 200, "buffer_size": 20_000}


def td3_config() -> HierarchicalConfig:
    cfg = toy_config()
    return dataclasses.replace(cfg, manager=dataclasses.replace(cfg.manager, fallback=Learner(SMALL_TD3)))


@pytest.fixture(scope="module")
def td3_agent_dir(tmp_path_factory):
    """A toy agent on TD3 trained until its skill chain is complete, saved with its memories."""
    env = PointMassRoadEnv()
    agent = HierarchicalAgent.from_env(env, td3_config(), seed=1)
    for ep in range(30):
        run_episode(env, agent, seed=10_000 + ep)
        if agent.manager.chain.complete and agent.manager.chain.gathering is None:
            break
    assert agent.manager.chain.complete and len(agent.library) >= 2
    d = tmp_path_factory.mktemp("td3_agent")
    agent.save(d, include_buffers=True)
    return d


def greedy_actions(agent, seeds=(1, 2)):
    out = []
    for seed in seeds:
        env = PointMassRoadEnv(crossing_presence=0.5)
        obs, _ = env.reset(seed=seed)
        for _ in range(200):
            a = agent.act(obs, explore=False)
            out.append((float(a[0]), agent.metrics()["current_mp"]))
            obs, _, term, trunc, _ = env.step(a)
            if term or trunc:
                break
        agent.end_episode()
    return out


def test_every_driver_is_a_td3_that_learned_and_the_save_says_so(td3_agent_dir):
    agent = HierarchicalAgent.load(td3_agent_dir)
    fb = agent.manager.fallback
    assert type(fb) is TD3 and fb.n_updates > 0 and fb.config == TD3Config(**{k: tuple(v) if isinstance(v, list) else v
                                                                                for k, v in SMALL_TD3.items() if k != "kind"})
    assert [type(o.policy) for o in agent.library] == [TD3] * len(agent.library)
    assert all(o.policy.n_updates > 0 for o in agent.library)  # initialised, then trained by TD3's update
    entries = json.loads((td3_agent_dir / "library" / "library.json").read_text())["options"]
    assert {e["policy_init"]["config"]["kind"] for e in entries} == {"td3"}
    assert agent.config.manager.fallback.kind == "td3"


def test_a_loaded_copy_acts_and_learns_as_the_saved_one(td3_agent_dir, tmp_path):
    a1, a2 = HierarchicalAgent.load(td3_agent_dir), HierarchicalAgent.load(td3_agent_dir)
    assert greedy_actions(a1) == greedy_actions(a2)
    before = [p.n_updates for p in (a1.manager.fallback, *(o.policy for o in a1.library))]
    env = PointMassRoadEnv(crossing_presence=0.5)  # learning on: the same seed, the same updates
    for agent in (a1, a2):
        run_episode(env, agent, seed=77)
    p1, p2 = [a1.manager.fallback, *(o.policy for o in a1.library)], [a2.manager.fallback, *(o.policy for o in a2.library)]
    assert sum(p.n_updates for p in p1) > sum(before)  # it learned in that episode
    for x, y in zip(p1, p2):
        assert x.n_updates == y.n_updates
        sx, sy = x.state_dict(), y.state_dict()
        for net in ("actor", "critic", "critic2", "critic2_target"):
            assert all(np.array_equal(sx[net][k].numpy(), sy[net][k].numpy()) for k in sx[net])


def test_the_policy_artefact_rebuilds_td3_actors_that_act_the_same(td3_agent_dir, tmp_path):
    agent = HierarchicalAgent.load(td3_agent_dir)
    save_mp_policy(agent, tmp_path / "policy")
    rebuilt = load_mp_policy(tmp_path / "policy")
    assert [type(o.policy) for o in rebuilt.library] == [TD3] * len(agent.library)
    assert greedy_actions(rebuilt) == greedy_actions(HierarchicalAgent.load(td3_agent_dir))


@pytest.mark.parametrize("variant, name", [({"cloning_margin": 0.1}, "cloning_margin"),
                                           ({"mp_critic": "fallback"}, "mp_critic 'fallback'"),
                                           ({"mp_fit": "awr"}, "mp_fit 'awr'")])
def test_a_ddpg_only_variant_on_td3_is_refused_naming_both(variant, name):
    with pytest.raises(ValueError) as exc:
        HierarchicalConfig(manager=ManagerConfig(fallback="td3"), **variant)
    assert str(exc.value) == f"HierarchicalConfig: {name} needs manager.fallback.kind 'ddpg', got 'td3'"
    HierarchicalConfig(**variant)  # on DDPG it is the variant it always was
