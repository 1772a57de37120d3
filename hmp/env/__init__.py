"""hmp.env: the Gymnasium environment (scenario sampling, subtasks, 8-d state, reward, termination).

The reward (eqs. 9-13) is in :mod:`hmp.env.reward`; the scenario file format in :mod:`hmp.env.scenario`;
the triggers of scenario v1 in :mod:`hmp.env.triggers`; the observation scaling wrapper for outside
learners in :mod:`hmp.env.wrappers`. ``import hmp`` registers the Gymnasium ids (:mod:`hmp.registration`):
``hmp/Intersection-v1`` (the default: conflicts timed to the host's arrival) and ``hmp/Intersection-v0``
(position triggers; the archived first sweep's).
"""

from .intersection import DEFAULT_ENV_ID, DEFAULT_SCENARIO, SCENARIOS, EnvConfig, IntersectionEnv, scenario_of
from .reward import RewardConfig, reward_terms
from .scenario import Scenario, ScenarioError, load_scenario
from .wrappers import ScaleObservation, make_intersection_env

ENV_ID = DEFAULT_ENV_ID

__all__ = ["DEFAULT_ENV_ID", "DEFAULT_SCENARIO", "ENV_ID", "SCENARIOS", "EnvConfig", "IntersectionEnv", "RewardConfig",
           "ScaleObservation", "Scenario", "ScenarioError", "load_scenario", "make_intersection_env", "reward_terms",
           "scenario_of"]
