"""The ``direct`` profile (no curriculum): the test stage from epoch 0, then the evaluation, with the env
seeds of ``full``'s test and evaluation epochs; ``hmp reproduce`` runs it end to end, and the tables say
where retention and reuse do not apply instead of failing."""

import subprocess
import sys

import pandas as pd
import pytest

from hmp.experiments import load_profile, run_one

TINY_DIRECT = """extends: direct
seeds: 1
epoch_scale: 0.005            # 1000 -> 5, 200 -> 1 epoch(s), as tiny.yaml scales full
epoch_seed_offset: 8          # tiny's offline stages: 4 x 2 epochs
checkpoint_every: 3
record_eval_episodes: 1
max_steps: 200
probe_episodes: 1
probe_episodes_by_method: {}
"""


@pytest.fixture(scope="module")
def tiny_direct(tmp_path_factory):
    path = tmp_path_factory.mktemp("profile") / "tiny-direct.yaml"
    path.write_text(TINY_DIRECT)
    return path


def test_direct_is_full_without_its_offline_stages():
    full, direct = load_profile("full"), load_profile("direct")
    test, ev = (s for s in full.stages if s.name in ("test", "eval"))
    assert direct.stages == (test, ev) and direct.stage_start("test") == 0
    assert direct.epoch_seed_offset == full.stage_start("test") == 1600
    assert {"ddpg", "td3"} <= set(direct.methods) and direct.probe_episodes == full.probe_episodes


def test_its_epochs_reset_with_full_s_seeds(tmp_path, tiny_direct):
    """The blind driver is a fixed rule: the same evaluation episode gives the same row under either profile."""
    tiny = load_profile("tiny")
    staged = pd.read_csv(run_one("blind", 2, tiny, tmp_path / "staged") / "metrics.csv")
    direct = pd.read_csv(run_one("blind", 2, load_profile(str(tiny_direct)), tmp_path / "direct") / "metrics.csv")
    assert list(staged["epoch"]) == [13] and list(direct["epoch"]) == [5]
    pd.testing.assert_frame_equal(staged.drop(columns="epoch"), direct.drop(columns="epoch"))


@pytest.mark.long
def test_reproduce_direct_runs_and_the_tables_cope_without_offline_stages(tmp_path, tiny_direct):
    out = tmp_path / "results"
    r = subprocess.run([sys.executable, "-m", "hmp.cli", "reproduce", "--profile", str(tiny_direct), "--out", str(out),
                        "--jobs", "2", "--methods", "ddpg,td3"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    md = (out / "table2.md").read_text()
    assert "TD3 (reference learner) (1 seed)" in md and "DDPG (1 seed)" in md
    m = pd.read_csv(out / "runs" / "td3" / "seed0" / "metrics.csv")
    assert list(m["stage"]) == ["test"] * 5 + ["eval"] and m["epoch"].tolist() == list(range(6))
    probes = pd.read_csv(out / "runs" / "td3" / "seed0" / "probes.csv")
    assert set(probes["after_stage"]) == {"test"}  # the probes after the one learning stage
    assert "Forgetting does not apply" in (out / "retention.md").read_text()
    assert "Reuse does not apply" in (out / "reuse.md").read_text()
    assert (out / "fig5_test.png").is_file() and not (out / "fig4_offline.png").exists()
    episode = out / "runs" / "td3" / "seed0" / "episodes" / "td3_seed0_epoch00005.npz"  # the recorded evaluation
    fcd = tmp_path / "td3.fcd.xml"
    r = subprocess.run([sys.executable, "-m", "hmp.cli", "replay", str(episode), "--fcd", str(fcd)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "<fcd-export" in fcd.read_text()


@pytest.mark.long
def test_train_test_eval_of_td3_on_direct_from_the_command_line(tmp_path, tiny_direct):
    run = tmp_path / "td3"

    def hmp(*args):
        r = subprocess.run([sys.executable, "-m", "hmp.cli", *args], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        return r.stdout

    assert "no offline stages: nothing to train" in hmp("train", "--method", "td3", "--profile", str(tiny_direct),
                                                          "--out", str(run))
    hmp("test", "--run", str(run))
    assert set(pd.read_csv(run / "metrics.csv")["stage"]) == {"test"} and not (run / "DONE").exists()
    hmp("eval", "--run", str(run))
    m = pd.read_csv(run / "metrics.csv")
    assert list(m["stage"]) == ["test"] * 5 + ["eval"] and (run / "DONE").is_file()
    assert (run / "policy" / "actor.pt").is_file() and (run / "checkpoints" / "LATEST").is_file()
