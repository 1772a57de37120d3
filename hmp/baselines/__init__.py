"""hmp.baselines: flat DDPG and tabular Q-learning (paper III.D), and flat TD3 and flat SAC (reference learners, not the
paper's), behind the same agent interface; and the imitation bound (DAgger on the causal rule: not a learner)."""

from .common import CheckpointError
from .flat_ddpg import FlatDDPG, FlatDDPGConfig
from .flat_td3 import FlatTD3, FlatTD3Config
from .flat_sac import FlatSAC, FlatSACConfig
from .imitation import CausalImitation, ImitationConfig
from .tabular_q import TabularQ, TabularQConfig, discretise

__all__ = ["CausalImitation", "CheckpointError", "FlatDDPG", "ImitationConfig", "FlatDDPGConfig", "FlatTD3", "FlatTD3Config", "FlatSAC", "FlatSACConfig", "TabularQ", "TabularQConfig", "discretise"]
