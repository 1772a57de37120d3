"""hmp.env: the Gymnasium environment (scenario sampling, subtasks, 8-d state, reward, termination).

The reward (eqs. 9-13) is in :mod:`hmp.env.reward`; the scenario file format in :mod:`hmp.env.scenario`.
Importing this package registers the Gymnasium id ``hmp/Intersection-v0``.
"""

import gymnasium as gym

from .intersection import DEFAULT_SCENARIO, EnvConfig, IntersectionEnv
from .reward import RewardConfig, reward_terms
from .scenario import Scenario, ScenarioError, load_scenario

ENV_ID = "hmp/Intersection-v0"
if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="hmp.env.intersection:IntersectionEnv", max_episode_steps=None)

__all__ = ["DEFAULT_SCENARIO", "ENV_ID", "EnvConfig", "IntersectionEnv", "RewardConfig", "Scenario", "ScenarioError",
           "load_scenario", "reward_terms"]
