"""The pilot scripts' MP-agent variants are valid HierarchicalConfig overrides (a misspelt key would only
show up after a pilot's first stage has run for minutes)."""

import importlib.util
from pathlib import Path

import pytest

from hmp.config import config_replace
from hmp.hrl import HierarchicalConfig

PILOT = Path(__file__).resolve().parents[2] / "experiments" / "pilots" / "mp_pilot.py"


def _script(name: str):
    """A pilot script of ``experiments/pilots`` as a module (they are scripts, not a package)."""
    spec = importlib.util.spec_from_file_location(name, PILOT.parent / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _variants() -> dict:
    return _script("mp_pilot").VARIANTS


@pytest.mark.parametrize("name", sorted(_variants()))
def test_each_variant_builds_a_config(name):
    overrides = _variants()[name]
    cfg = config_replace(HierarchicalConfig(), overrides, "variant")
    assert isinstance(cfg, HierarchicalConfig)
    if overrides:
        assert cfg != HierarchicalConfig()  # a variant changes something
    if "share_transitions" in overrides:
        assert cfg.share_transitions is overrides["share_transitions"]


def test_the_mps_shared_critic_profile_runs_the_best_pilot_variant():
    from hmp.experiments import load_profile

    assert load_profile("mps-shared-critic").agents["mps"] == _variants()["rest-grow-shared-critic-4"]


def test_a_misspelt_key_is_caught():
    with pytest.raises(ValueError, match="share_transition"):
        config_replace(HierarchicalConfig(), {"share_transition": False}, "variant")


def test_fallback_only_masks_every_mp_of_a_committed_run():
    mod = _script("fallback_only")
    run = PILOT.parents[2] / "experiments" / "results" / "runs" / "mps" / "seed0"
    d = mod.drive(run, episodes=1)
    assert len(d) == 8 and set(d["mode"]) == {"as_trained", "fallback_only"}
    assert (d[d["mode"] == "fallback_only"]["mp_steps"] == 0).all()
    assert (d["mp_outside_own_steps"] <= d["mp_steps"]).all()  # counted among the MP's steps only
    as_trained = d[d["mode"] == "as_trained"].set_index("task")
    assert as_trained.loc["empty", "mp_steps"] > 0.9 * as_trained.loc["empty", "steps"]  # the chain drives the empty road
    assert d["run"].iloc[0] == "experiments/results/runs/mps/seed0"  # no path of this machine


def test_compare_reads_a_committed_pilot_summary_and_refuses_a_broken_one(tmp_path, capsys):
    cmp = _script("compare")
    got = cmp.parse(cmp.pilot_file("rsc4-try-new", 0).read_text())
    assert (got["test_first100"], got["test_last100"], got["n_mps"]) == (70, 68, 12)
    assert [got[f"probe_{p}"] for p in cmp.PROBES] == [97.0, 100.0, 10.0]
    assert (got["mp_steps"], got["mp_vehicle_steps"]) == (79, 73)
    assert cmp.main(["rsc4-try-new", "ddpg", "--seeds", "0", "1"]) == 0
    out = capsys.readouterr().out
    assert "70 / 68" in out and "ddpg" in out
    (tmp_path / "mp_pilot_broken.txt").write_text("mps variant broken, seed 0\nwall 1.0 min\n")
    assert cmp.main(["broken", "--dir", str(tmp_path)]) == 2
    assert "mp_pilot_broken.txt: no 'test: first 100 goal' line" in capsys.readouterr().err
    assert cmp.main(["absent", "--dir", str(tmp_path)]) == 2
