"""A decider plugs in with one class and one registry line (issue 43): a uniform random choice over the
available MPs, which hmp has never seen, runs through the toy agent, the runner, a checkpoint and a resume,
and the policy export, with no other change anywhere."""

import numpy as np
import pandas as pd
import pytest

from hmp.agent_interface import run_episode
from hmp.hrl import HierarchicalAgent, HierarchicalConfig
from hmp.hrl.deciders import DECIDERS, Decider
from hmp.hrl.quick import toy_config
from hmp.options import PointMassRoadEnv


class UniformDecider(Decider):
    """Where an MP is available, one of them uniformly at random (the agent's exploration RNG); it learns
    nothing and saves nothing. ``explore=False`` changes nothing: the draw is its choice."""

    kind = "uniform"

    def choose(self, view, obs, avail, explore):
        mps = np.flatnonzero(avail)
        return int(view.rng.choice(mps)) if len(mps) else None


@pytest.fixture
def uniform(monkeypatch):
    monkeypatch.setitem(DECIDERS, "uniform", UniformDecider)  # the registry line


def _toy(seed: int = 1) -> HierarchicalAgent:
    import dataclasses

    return HierarchicalAgent.from_env(PointMassRoadEnv(), dataclasses.replace(toy_config(), decision="uniform"), seed)


def test_the_toy_agent_drives_by_a_new_decider_and_resumes_from_its_checkpoint(uniform, tmp_path):
    agent = _toy()
    assert isinstance(agent.decider, UniformDecider) and agent.ddqn is None
    for ep in range(25):
        run_episode(PointMassRoadEnv(), agent, seed=100 + ep)
    assert agent.manager.n_mps >= 1, "the toy chain made no MP"
    agent.save_checkpoint(tmp_path / "ckpt")
    resumed = HierarchicalAgent.load(tmp_path / "ckpt")
    assert isinstance(resumed.decider, UniformDecider) and resumed.config.decision == {"kind": "uniform"}
    used = []
    for a in (agent, resumed):
        episodes = [run_episode(PointMassRoadEnv(), a, seed=200 + ep) for ep in range(3)]
        used.append([(e["mps_used"], e["decisions"], e["return"]) for e in episodes])
    assert used[0] == used[1] and any(u for u, _, _ in used[0])  # MPs chosen, and the same after the resume


def test_the_runner_checkpoint_resume_and_policy_export_take_a_new_decider(uniform, tmp_path):
    from hmp.experiments import load_profile, run_one
    import shutil

    from hmp.experiments.policy_artefact import export_run, load_policy, run_config, verify
    from hmp.experiments.rundir import eval_env

    profile = tmp_path / "uniform.yaml"
    profile.write_text("extends: tiny\nseeds: 1\nagents: {mps: {decision: {kind: uniform}}}\n")
    tiny = load_profile(str(profile))
    assert tiny.agent_config("mps").decision == {"kind": "uniform"}
    whole = run_one("mps", 0, tiny, tmp_path / "whole")
    part = tmp_path / "part"
    run_one("mps", 0, tiny, part, stop_after=5)
    run_one("mps", 0, tiny, part, resume=True)
    pd.testing.assert_frame_equal(pd.read_csv(whole / "metrics.csv"), pd.read_csv(part / "metrics.csv"))
    own = verify(part / "policy")
    shutil.rmtree(part / "policy")
    assert export_run(part)["files"] == own["files"]  # the export from its checkpoint: the run's own files
    policy = load_policy(part / "policy")
    assert isinstance(policy.agent.decider, UniformDecider) and policy.agent.ddqn is None
    env = eval_env(run_config(part))
    obs, _ = env.reset(seed=0)
    assert policy.act(obs).shape == (1,)
    env.close()
