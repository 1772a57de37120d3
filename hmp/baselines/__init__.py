"""hmp.baselines: flat DDPG and tabular Q-learning (paper III.D), behind the same agent interface."""

from .common import CheckpointError
from .flat_ddpg import FlatDDPG, FlatDDPGConfig
from .tabular_q import TabularQ, TabularQConfig, discretise

__all__ = ["CheckpointError", "FlatDDPG", "FlatDDPGConfig", "TabularQ", "TabularQConfig", "discretise"]
