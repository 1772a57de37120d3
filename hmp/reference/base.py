"""What the reference drivers share: the agent interface without learning, and a settings file."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hmp.agent_interface import Agent
from hmp.config import config_from_dict, config_to_dict
from hmp.files import load_json


def accel_to_action(accel_mps2: float, max_accel_mps2: float = 3.0, max_decel_mps2: float = 6.0) -> np.ndarray:
    """The env's throttle/brake action for an acceleration (the inverse of its +3 / -6 m/s^2 map)."""
    a = accel_mps2 / max_accel_mps2 if accel_mps2 >= 0.0 else accel_mps2 / max_decel_mps2
    return np.array([min(max(a, -1.0), 1.0)], dtype=np.float32)


class ReferenceDriver(Agent):
    """A fixed rule: acts, never learns. ``config`` is its settings dataclass; ``stateless`` tells the
    runner that resuming needs no checkpoint (a fresh driver acts the same)."""

    stateless = True
    config_cls: type

    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        return {}

    def end_episode(self) -> dict:
        return {}

    def save(self, directory: str | Path) -> None:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        (d / "reference.json").write_text(json.dumps({"name": self.name, "config": config_to_dict(self.config)}))

    @classmethod
    def load_config(cls, directory: str | Path):
        raw = load_json(Path(directory) / "reference.json")
        return config_from_dict(cls.config_cls, raw["config"])
