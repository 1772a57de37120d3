"""hmp.env: the Gymnasium environment (scenario sampling, subtasks, 8-d state, reward, termination).

The reward (eqs. 9-13) is in :mod:`hmp.env.reward`; the scenario file format in :mod:`hmp.env.scenario`.
Importing this package registers the Gymnasium ids ``hmp/Intersection-v1`` (the default: conflicts timed
to the host's arrival) and ``hmp/Intersection-v0`` (position triggers; the archived first sweep's).
"""

import gymnasium as gym

from .intersection import DEFAULT_ENV_ID, DEFAULT_SCENARIO, SCENARIOS, EnvConfig, IntersectionEnv, scenario_of
from .reward import RewardConfig, reward_terms
from .scenario import Scenario, ScenarioError, load_scenario

ENV_ID = DEFAULT_ENV_ID
for _id, _scenario in SCENARIOS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point="hmp.env.intersection:IntersectionEnv", max_episode_steps=None,
                     kwargs={"scenario": str(_scenario)})

__all__ = ["DEFAULT_ENV_ID", "DEFAULT_SCENARIO", "ENV_ID", "SCENARIOS", "scenario_of", "EnvConfig", "IntersectionEnv", "RewardConfig", "Scenario", "ScenarioError",
           "load_scenario", "reward_terms"]
