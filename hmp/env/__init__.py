"""hmp.env: the Gymnasium environment (scenario sampling, subtasks, 8-d state, reward, termination).

The reward (eqs. 9-13) is in :mod:`hmp.env.reward`; the scenario file format in :mod:`hmp.env.scenario`;
the observation scaling wrapper for outside learners in :mod:`hmp.env.wrappers`. ``import hmp`` registers
the Gymnasium ids (:mod:`hmp.registration`), ``hmp/Intersection-v0`` among them.
"""

from .intersection import DEFAULT_SCENARIO, EnvConfig, IntersectionEnv
from .reward import RewardConfig, reward_terms
from .scenario import Scenario, ScenarioError, load_scenario
from .wrappers import ScaleObservation, make_intersection_env

ENV_ID = "hmp/Intersection-v0"

__all__ = ["DEFAULT_SCENARIO", "ENV_ID", "EnvConfig", "IntersectionEnv", "RewardConfig", "ScaleObservation",
           "Scenario", "ScenarioError", "load_scenario", "make_intersection_env", "reward_terms"]
