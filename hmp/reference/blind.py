"""The floor of Table II: a driver that ignores all traffic and holds a set speed."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .base import ReferenceDriver, accel_to_action


@dataclass(frozen=True)
class BlindCruiseConfig:
    speed_mps: float = 5.0  # the speed the paper asks the host to drive at (R_vel peaks at 5 m/s)
    gain_per_s: float = 6.0  # acceleration command per m/s of speed error (saturates at the env's limits)

    def __post_init__(self) -> None:
        if not self.speed_mps > 0.0:
            raise ValueError("BlindCruiseConfig.speed_mps must be > 0")


class BlindCruise(ReferenceDriver):
    """Reads only its own speed (observation index 3) and holds ``speed_mps``: it perceives nothing."""

    name = "blind"
    config_cls = BlindCruiseConfig

    def __init__(self, config: BlindCruiseConfig = BlindCruiseConfig()) -> None:
        self.config = config

    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        return accel_to_action(self.config.gain_per_s * (self.config.speed_mps - float(obs[3])))

    @classmethod
    def load(cls, directory: str | Path) -> "BlindCruise":
        return cls(cls.load_config(directory))
