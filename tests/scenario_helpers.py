"""A scenario file for a test (a module with a unique name: tests/ has no packages)."""

from __future__ import annotations

from pathlib import Path

import yaml


def write_scenario(tmp_path: Path, mutate) -> Path:
    """The default scenario with its network as absolute paths, changed by ``mutate(raw)``, written to
    ``tmp_path/scenario.yaml``."""
    from hmp.env import DEFAULT_SCENARIO

    raw = yaml.safe_load(DEFAULT_SCENARIO.read_text())
    raw["network"] = {k: str((DEFAULT_SCENARIO.parent / v).resolve()) for k, v in raw["network"].items()}
    mutate(raw)
    f = tmp_path / "scenario.yaml"
    f.write_text(yaml.safe_dump(raw))
    return f
