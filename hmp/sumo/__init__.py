"""hmp.sumo: the only package that imports libsumo/traci (DESIGN §1, §3).

Session lifecycle and its two backends (libsumo, TraCI), network geometry, kinematics (bicycle model,
throttle/brake map, pure pursuit, PID), collision and off-road geometry, and the bridge that places every
vehicle in SUMO each step.
"""

from .backend import BACKENDS, DEFAULT_BACKEND
from .bridge import BridgeParams, StepOutcome, SumoBridge, Vehicle, VehicleSpec
from .kinematics import LongitudinalLimits, PIDGains, PurePursuitParams, VehicleGeometry
from .network import NetworkError, RoadNetwork
from .path import Path, hermite_join
from .session import SumoError, SumoSession

__all__ = ["BACKENDS", "BridgeParams", "DEFAULT_BACKEND", "LongitudinalLimits", "NetworkError", "Path", "PIDGains",
           "PurePursuitParams", "RoadNetwork", "StepOutcome", "SumoBridge", "SumoError", "SumoSession", "Vehicle",
           "VehicleGeometry", "VehicleSpec", "hermite_join"]
