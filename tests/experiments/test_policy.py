"""Trained agents as artefacts (hmp.experiments.policy_artefact) and their robustness evaluation under SUMO's own
traffic (hmp.experiments.robustness_eval): a finished run writes its policy before DONE, the policy acts as the
trained agent did, an export from the latest checkpoint gives the same files, and under `none` the
robustness evaluation reproduces the run's own evaluation rows while `dense` leaves metrics.csv alone."""

import hashlib
import numpy as np
import pandas as pd
import pytest
import yaml

from hmp.experiments import load_profile, run_one
from hmp.experiments.methods import make_agent_class
from hmp.experiments.policy_artefact import ActingPolicy, PolicyError, export_run, load_policy, verify
from hmp.experiments.rundir import Checkpoints
from hmp.experiments.rundir import load_checkpoint

from typer.testing import CliRunner

from hmp.cli import app

from cli_helpers import one_error_line

cli = CliRunner()
METHODS = ("mps", "ddpg", "qlearning", "td3", "sac", "blind", "privileged", "causal", "imitation")
ALL = {"lane_change": 1.0, "left_turn": 1.0, "u_turn": 1.0}
PROFILE = {
    "extends": "full", "seeds": 1, "checkpoint_every": 1000, "record_eval_episodes": 1, "max_steps": 60,
    "probe_episodes": 0, "record_probe_episodes": 0,
    "agents": {"imitation": {"rounds": 1, "episodes_per_round": 1, "gradient_steps_per_round": 5, "batch_size": 16}},
    "stages": [{"name": "stage0_empty", "epochs": 2, "learn": True, "presence": {k: 0.0 for k in ALL}},
               {"name": "stage1_lane_change", "epochs": 1, "learn": True, "presence": {**{k: 0.0 for k in ALL}, "lane_change": 1.0}},
               {"name": "test", "epochs": 2, "learn": True, "presence": ALL},
               {"name": "eval", "epochs": 3, "learn": False, "presence": ALL}]}


# one worker under pytest-xdist (make test): the module-scoped fixture `runs` is built once, not on each
pytestmark = pytest.mark.xdist_group("test_policy")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("policy_runs")
    (d / "profile.yaml").write_text(yaml.safe_dump(PROFILE))
    prof = load_profile(str(d / "profile.yaml"))
    return {m: run_one(m, 0, prof, d / "runs" / m / "seed0") for m in METHODS}


def _sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("method", METHODS)
def test_a_finished_run_writes_its_policy_without_memories_or_optimisers(runs, method):
    run = runs[method]
    m = verify(run / "policy")
    assert (run / "DONE").is_file() and m["method"] == method and m["run_finished"] and m["next_epoch"] == 8
    assert m["checkpoint"] == "ckpt-000008" and m["env"] == "hmp/Intersection-v1"
    names = set(m["files"])
    assert names == {"mps": {"mp_policy.json", "actors.pt", "classifiers.npz"}, "ddpg": {"actor.pt"},
                     "td3": {"actor.pt"}, "sac": {"actor.pt"}, "qlearning": {"q_table.npz"}, "blind": {"reference.json"},
                     "privileged": {"reference.json"}, "causal": {"reference.json"},
                     "imitation": {"actor.pt"}}[method]
    if method in ("mps", "ddpg", "td3", "sac", "imitation"):  # the online actors only: no critic, no target, no optimiser state
        from hmp.rl import DDPG, SAC, TD3
        from hmp.rl.weights import load_weights

        w = load_weights(run / "policy" / ("actors.pt" if method == "mps" else "actor.pt"))
        assert set(w) == ({"fallback"} if method == "mps" else {"actor"})  # this short run made no MP
        actor = {"td3": TD3, "sac": SAC}.get(method, DDPG)(8, 1).actor.state_dict()
        sd = next(iter(w.values()))
        assert set(sd) == set(actor)
        floats = sum(t.numel() for t in sd.values() if t.is_floating_point())
        assert 4 * floats < m["files"]["actors.pt" if method == "mps" else "actor.pt"]["bytes"] < 4 * floats + 20_000
    assert not any(n.endswith("buffer.npz") for n in names) and m["bytes"] < 5e6


@pytest.mark.parametrize("method", METHODS)
def test_the_policy_acts_as_the_trained_agent_and_refuses_to_learn(runs, method, make_env):
    run = runs[method]
    env = make_env(presence=1.0, move_probability=1.0)
    policy = load_policy(run / "policy", env)
    trained, _ = load_checkpoint(make_agent_class(method), Checkpoints(run).latest())
    trained = trained.bind(env) if hasattr(trained, "bind") else trained
    n = 0
    for seed in (3, 4):
        obs, _ = env.reset(seed=seed)
        for _ in range(150):
            a = trained.act(obs, explore=False)
            assert np.array_equal(a, policy.act(obs))
            assert trained.metrics().get("current_mp") == policy.metrics().get("current_mp")
            obs, _, term, trunc, _ = env.step(a)
            n += 1
            if term or trunc:
                break
        assert trained.end_episode().get("mps_used") == policy.end_episode().get("mps_used")
    assert n > 100
    with pytest.raises(ValueError, match="greedily"):
        policy.act(obs, explore=True)
    with pytest.raises(RuntimeError, match="cannot learn"):
        policy.observe(obs, a, 0.0, obs, False, False, {})
    again = ActingPolicy.load(run / "policy")  # the agent interface's load: the same artefact
    assert again.name == method and again.manifest == policy.manifest


@pytest.mark.parametrize("method", ("mps", "ddpg", "qlearning", "td3", "sac"))
def test_export_from_the_latest_checkpoint_gives_the_runs_own_files(runs, method, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(runs[method], run)
    own = verify(run / "policy")
    shutil.rmtree(run / "policy")
    again = export_run(run)
    assert again["files"] == own["files"] and again["agent"] == own["agent"]


def test_a_changed_or_missing_policy_file_is_one_clear_error(runs, tmp_path):
    import shutil

    d = tmp_path / "policy"
    shutil.copytree(runs["ddpg"] / "policy", d)
    with open(d / "actor.pt", "r+b") as f:
        f.seek(100)
        f.write(b"\x00\x01")
    with pytest.raises(PolicyError, match="changed since export"):
        load_policy(d)
    one_error_line(cli.invoke(app, ["policy", "show", str(d)]), "changed since export")
    (d / "actor.pt").unlink()
    with pytest.raises(PolicyError, match="missing"):
        verify(d)
    one_error_line(cli.invoke(app, ["eval", "--run", str(tmp_path), "--background", "dense"]), "not a run directory")
    one_error_line(cli.invoke(app, ["eval", "--run", str(runs["ddpg"]), "--background", "rush_hour"]), "no density 'rush_hour'")


def test_robustness_under_none_reproduces_the_evaluation_and_dense_leaves_the_run_alone(runs, tmp_path):
    import shutil

    from hmp.experiments.robustness_eval import evaluate_run

    for method in ("mps", "privileged"):
        run = tmp_path / method
        shutil.copytree(runs[method], run)
        before = {p.name: _sha(p) for p in run.iterdir() if p.is_file()}
        none = pd.read_csv(evaluate_run(run, "none"), keep_default_na=False)
        ev = pd.read_csv(run / "metrics.csv", keep_default_na=False)
        ev = ev[ev["stage"] == "eval"].reset_index(drop=True)
        pd.testing.assert_frame_equal(none[list(ev.columns)], ev)
        dense = pd.read_csv(evaluate_run(run, "dense", episodes=2), keep_default_na=False)
        assert len(dense) == 2 and set(dense["background"]) == {"dense"}
        assert list(dense["epoch"]) == list(ev["epoch"][:2])
        assert not dense[list(ev.columns)].drop(columns=["stage"]).equals(ev[:2].drop(columns=["stage"]))
        assert {p.name: _sha(p) for p in run.iterdir() if p.is_file()} == before  # metrics.csv, config, DONE
        assert sorted(p.name for p in (run / "robustness" / "episodes").iterdir()) == [
            f"{method}_seed0_dense_epoch00005.npz", f"{method}_seed0_none_epoch00005.npz"]
    one_error_line(cli.invoke(app, ["eval", "--run", str(run), "--background", "dense", "--episodes", "1"]),
                   "exists; use --force")
    r = cli.invoke(app, ["table", str(tmp_path), "--out", str(tmp_path / "tables")])
    assert r.exit_code == 0, r.output
    t = pd.read_csv(tmp_path / "tables" / "robustness.csv")
    assert set(t["background"]) == {"none", "dense"} and set(t["method"]) == {"mps", "privileged"}
    md = (tmp_path / "tables" / "robustness.md").read_text()
    assert "| MPs | none | 1 x 3 |" in md and "| MPs | dense | 1 x 2 |" in md


def test_mps_list_reads_a_policy_on_a_clone_without_checkpoints(runs, tmp_path):
    import shutil

    run = tmp_path / "clone"
    shutil.copytree(runs["mps"], run, ignore=shutil.ignore_patterns("checkpoints"))
    with_ckpt = cli.invoke(app, ["mps", "list", str(runs["mps"])])
    from_policy = cli.invoke(app, ["mps", "list", str(run)])
    assert with_ckpt.exit_code == 0 and from_policy.exit_code == 0, from_policy.output
    assert with_ckpt.stdout.splitlines()[1:] == from_policy.stdout.splitlines()[1:]
    one_error_line(cli.invoke(app, ["mps", "list", str(runs["ddpg"] / "policy")]), "not an MP agent's")


def test_a_finished_run_on_a_clone_evaluates_from_its_policy_and_never_restarts(runs, tmp_path):
    """A committed run has no checkpoints: `hmp eval --run` drives its policy and writes nothing inside the
    run (only into --out, if given; issue 44), `hmp test --run` says it has nothing to do (resuming from
    epoch 0 would have dropped every row of metrics.csv)."""
    import shutil

    from cli_helpers import snapshot

    run = tmp_path / "clone"
    shutil.copytree(runs["ddpg"], run, ignore=shutil.ignore_patterns("checkpoints"))
    kept = snapshot(run)
    r = cli.invoke(app, ["test", "--run", str(run)])
    assert r.exit_code == 0 and "already finished" in r.stdout and "nothing to do" in r.stdout, r.output
    assert snapshot(run) == kept
    r = cli.invoke(app, ["eval", "--run", str(run), "--out", str(tmp_path / "ev")])
    assert r.exit_code == 0, r.output
    assert "(background none): 3 evaluation episodes: goal" in r.stdout
    ev = pd.read_csv(run / "metrics.csv", keep_default_na=False)
    ev = ev[ev["stage"] == "eval"].reset_index(drop=True)
    none = pd.read_csv(tmp_path / "ev" / "none.csv", keep_default_na=False)
    pd.testing.assert_frame_equal(none[list(ev.columns)], ev)
    assert snapshot(run) == kept


def test_hmp_robustness_refuses_an_unknown_density_or_folder_in_one_line(runs, tmp_path):
    root = runs["ddpg"].parent.parent
    one_error_line(cli.invoke(app, ["robustness", str(root), "--background", "none,rush_hour"]), "no density 'rush_hour'")
    one_error_line(cli.invoke(app, ["robustness", str(tmp_path / "nowhere")]), "no such directory")
    assert not any(r.joinpath("robustness").exists() for r in runs.values())
