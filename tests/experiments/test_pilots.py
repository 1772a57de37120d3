"""The pilot scripts' MP-agent variants are valid HierarchicalConfig overrides (a misspelt key would only
show up after a pilot's first stage has run for minutes)."""

import importlib.util
from pathlib import Path

import pytest

from hmp.config import config_replace
from hmp.hrl import HierarchicalConfig

PILOT = Path(__file__).resolve().parents[2] / "experiments" / "pilots" / "mp_pilot.py"


def _variants() -> dict:
    spec = importlib.util.spec_from_file_location("mp_pilot", PILOT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.VARIANTS


@pytest.mark.parametrize("name", sorted(_variants()))
def test_each_variant_builds_a_config(name):
    overrides = _variants()[name]
    cfg = config_replace(HierarchicalConfig(), overrides, "variant")
    assert isinstance(cfg, HierarchicalConfig)
    if overrides:
        assert cfg != HierarchicalConfig()  # a variant changes something
    if "share_transitions" in overrides:
        assert cfg.share_transitions is overrides["share_transitions"]


def test_a_misspelt_key_is_caught():
    with pytest.raises(ValueError, match="share_transition"):
        config_replace(HierarchicalConfig(), {"share_transition": False}, "variant")
