import json
import math

import numpy as np
import pytest

from hmp.hrl import HierarchicalAgent, MPLibrary
from hmp.options import PointMassRoadEnv, TerminationKind


def probe_states(n=40, seed=0):
    rng = np.random.default_rng(seed)
    S = np.zeros((n, 8), np.float32)
    S[:, 0] = rng.uniform(0, 30, n)
    S[:, 3] = rng.uniform(0, 7, n)
    S[:, 4] = S[:, 0] + 100
    S[:, 7] = S[:, 3]
    S[n // 2:, 4] = 18.0  # half with a crossing vehicle
    S[n // 2:, 5] = rng.uniform(-20, 0, n - n // 2)
    S[n // 2:, 6] = math.pi / 2
    S[n // 2:, 7] = 4.0
    return S


def test_library_save_load_gives_identical_actions_and_sets(plain_agent_dir, tmp_path):
    lib = MPLibrary.load(plain_agent_dir / "library")
    assert len(lib) >= 2
    lib.save(tmp_path / "again")
    lib2 = MPLibrary.load(tmp_path / "again")
    S = probe_states()
    for i in range(len(lib)):
        a1 = np.stack([lib.act(i, s) for s in S])
        a2 = np.stack([lib2.act(i, s) for s in S])
        np.testing.assert_array_equal(a1, a2)
        np.testing.assert_array_equal(lib[i].classifier.predict(S), lib2[i].classifier.predict(S))
    for s in S:
        np.testing.assert_array_equal(lib.availability(s), lib2.availability(s))
    # explicit chain structure survives: parents are Option objects again
    for o in lib2:
        if o.termination is TerminationKind.PARENT:
            assert o.parent is lib2.by_id(o.parent.id)


def test_library_metadata_and_describe(plain_agent_dir):
    meta = json.loads((plain_agent_dir / "library" / "library.json").read_text())
    assert meta["format"] == "hmp.mplibrary/1"
    first = meta["options"][0]
    assert first["termination"] == "goal" and first["created"]["kind"] == "chain"
    assert {"epoch", "step", "reason", "stage", "wall_time"} <= set(first["created"])
    lib = MPLibrary.load(plain_agent_dir / "library")
    rows = lib.describe()
    assert [r["index"] for r in rows] == list(range(len(lib)))
    assert rows[0]["termination"] == "goal" and rows[1]["termination"] == f"I({lib[0].name})"
    assert all(r["reason"] for r in rows)
    assert "| index |" in lib.table()


def test_agent_save_load_acts_identically(plain_agent_dir, tmp_path):
    a1 = HierarchicalAgent.load(plain_agent_dir)
    a1.save(tmp_path / "copy")
    a2 = HierarchicalAgent.load(tmp_path / "copy")
    env = PointMassRoadEnv(crossing_presence=0.5)
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        for _ in range(300):
            act1, act2 = a1.act(obs, explore=False), a2.act(obs, explore=False)
            np.testing.assert_array_equal(act1, act2)
            assert a1.metrics()["current_mp"] == a2.metrics()["current_mp"]
            obs, _, term, trunc, _ = env.step(act1)
            if term or trunc:
                break
        assert a1.end_episode()["mps_used"] == a2.end_episode()["mps_used"]
    assert a2.manager.chain.complete and a2.ddqn.n_actions == len(a2.library)


def test_library_membership_is_each_sets_own_and_follows_a_refit(plain_agent_dir):
    """``inside`` (one pass over all initiation sets) equals asking each set, before and after a refit."""
    lib = MPLibrary.load(plain_agent_dir / "library")
    S = probe_states(60, seed=4)

    def each(s):
        return [o.classifier.contains(s) for o in lib]

    assert all(lib.inside(s).tolist() == each(s) for s in S)
    assert any(lib.inside(s).any() for s in S)
    before = [lib.inside(s).tolist() for s in S]
    lib[0].classifier.fit(probe_states(50, seed=9)[:25] + np.float32(40.0))  # moves set 0 elsewhere
    after = [lib.inside(s).tolist() for s in S]
    assert after == [each(s) for s in S] and after != before


def test_bench_membership_times_both_paths_on_a_committed_run_and_refuses_other_runs(tmp_path):
    from typer.testing import CliRunner

    from cli_helpers import one_error_line
    from hmp.experiments.learner_benchmarks import mp_membership
    from hmp.cli import app
    from hmp.paths import REPO_ROOT

    runs = REPO_ROOT / "experiments" / "results" / "runs"
    r = mp_membership(runs / "mps" / "seed1", episodes=1, rounds=1)
    assert r["same"] and r["mps"] == 20 and r["states"] > 50
    assert len(r["per_mp_us"]) == len(r["stacked_us"]) == 1  # one timing of each path per round
    cli = CliRunner()
    one_error_line(cli.invoke(app, ["bench", "membership", str(runs / "ddpg" / "seed1"), "--episodes", "1"]),
                   "not an MP run")
    one_error_line(cli.invoke(app, ["bench", "membership", str(tmp_path)]), "not a run directory")


def test_a_saved_mp_of_a_variant_that_left_the_core_is_refused(plain_agent_dir, tmp_path):
    """An MP saved with a "situation" termination, its own K or an optimistic set (pilot variants that
    left the core in issue 29) is refused with one line naming the commit that runs it; the plain
    library, whose entries record those as unused, loads."""
    from hmp.config import RETIRED_VARIANTS_COMMIT

    agent = HierarchicalAgent.load(plain_agent_dir)
    agent.library.save(tmp_path / "lib")
    meta = json.loads((tmp_path / "lib" / "library.json").read_text())
    assert len(MPLibrary.load(tmp_path / "lib")) == len(agent.library)
    for change in ({"termination": "situation"}, {"k_steps": 400}, {"optimistic": {"mode": "svc"}}):
        bad = json.loads(json.dumps(meta))
        bad["options"][0].update(change)
        (tmp_path / "lib" / "library.json").write_text(json.dumps(bad))
        with pytest.raises(ValueError, match=rf"left hmp's core .*commit {RETIRED_VARIANTS_COMMIT}"):
            MPLibrary.load(tmp_path / "lib")
