"""The imitation bound (hmp.baselines.imitation, issue 40): DAgger labels what the network visits, an
interrupted fit resumes to the same weights, and a run of it drives only the evaluation epochs."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import torch

from hmp.baselines import CausalImitation, ImitationConfig
from hmp.experiments import load_profile, run_one
from hmp.experiments.policy_artefact import load_policy

SMALL = ImitationConfig(rounds=3, episodes_per_round=2, gradient_steps_per_round=30, batch_size=64)
TEST = {"lane_change": 0.5, "left_turn": 0.5, "u_turn": 0.5}


def _agent(env, config=SMALL, seed=0):
    return CausalImitation(env.observation_space.low, env.observation_space.high, config, seed=seed)


def test_dagger_aggregates_rule_then_network_rounds_and_resumes_to_the_same_weights(make_env, tmp_path):
    env = make_env(presence=0.0)
    whole = _agent(env)
    state = whole.fit(env, tmp_path / "a", TEST)
    assert [r["driver"] for r in state["rounds"]] == ["rule", "network", "network"] and state["done"]
    sizes = [r["samples"] for r in state["rounds"]]
    assert sizes == sorted(sizes) and sizes[0] > 0  # aggregated, never replaced
    # the same fit, interrupted after its first round and resumed by a fresh agent
    first = _agent(env, ImitationConfig(**{**SMALL.__dict__, "rounds": 1}))
    first.fit(env, tmp_path / "b", TEST)
    fit = json.loads((tmp_path / "b" / "imitation" / "fit.json").read_text())
    (tmp_path / "b" / "imitation" / "fit.json").write_text(json.dumps({**fit, "done": False}))
    resumed = _agent(env)
    again = resumed.fit(env, tmp_path / "b", TEST)
    assert [r["samples"] for r in again["rounds"]] == sizes
    for (n, a), b in zip(whole.ddpg.actor.state_dict().items(), resumed.ddpg.actor.state_dict().values()):
        assert torch.equal(a, b), n
    # a finished fit is loaded, not refitted
    other = _agent(env)
    assert other.fit(env, tmp_path / "a", TEST)["rounds"] == state["rounds"]
    assert torch.equal(other.ddpg.actor.net[0].weight, whole.ddpg.actor.net[0].weight)


def test_the_fit_moves_the_actor_towards_the_rule(make_env, tmp_path):
    """The regression works: on the rule's own round-0 states, the fitted actor's error is well below the
    untrained actor's."""
    env = make_env(presence=0.0)
    agent = _agent(env, ImitationConfig(rounds=1, episodes_per_round=2, gradient_steps_per_round=300, batch_size=64))
    data_before = _agent(env)
    agent.fit(env, tmp_path, TEST)
    from hmp.files import load_arrays

    d = load_arrays(tmp_path / "imitation" / "data.npz")
    err = lambda a: float(np.mean((a.ddpg.act_batch(d["obs"]) - d["act"]) ** 2))  # noqa: E731
    assert err(agent) < 0.3 * err(data_before)


def test_an_imitation_run_fits_then_drives_the_evaluation_epochs_and_exports_its_actor(tmp_path):
    tiny = load_profile("tiny")
    run = run_one("imitation", 0, tiny, tmp_path / "im")
    m = pd.read_csv(run / "metrics.csv")
    assert set(m["stage"]) == {"eval"} and (run / "DONE").is_file()
    fit = json.loads((run / "imitation" / "fit.json").read_text())
    assert fit["done"] and len(fit["rounds"]) == tiny.agent_config("imitation").rounds
    policy = load_policy(run / "policy")
    assert policy.manifest["kind"] == "imitation"
    obs = np.zeros(8, np.float32) + 1.0
    from hmp.baselines.common import load_torch

    saved = load_torch(run / "imitation" / "model.pt")["actor"]
    fresh = CausalImitation(policy.agent.obs_low, policy.agent.obs_high, tiny.agent_config("imitation"))
    fresh.ddpg.actor.load_state_dict(saved)
    fresh.ddpg.actor.eval()
    assert np.array_equal(policy.act(obs), fresh.act(obs, explore=False))


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match="ImitationConfig.rounds must be >= 1"):
        ImitationConfig(rounds=0)
