"""hmp.reference: the reference drivers that calibrate Table II (README, "Scenario v1").

- ``blind`` (:class:`BlindCruise`), the floor: ignores all traffic and holds a set speed;
- ``privileged`` (:class:`PrivilegedYield`), an upper bound: reads the simulation's ground truth (paths,
  speeds, trigger state, whether a vehicle will move at all), which no learner sees, and yields by gap acceptance at each conflict;
- ``causal`` (:class:`CausalYield`), the ceiling a learner is measured against: the same yielding from
  what is public or sensed (``hmp.env.sensed``), never an episode's draw; ``sees: nearest`` reads only
  the vehicle the 8-d observation shows.

They implement the agent interface (``hmp.agent_interface.Agent``) and run through the same evaluation
code as the learners; they never learn.
"""

from .base import ReferenceDriver, accel_to_action
from .blind import BlindCruise, BlindCruiseConfig
from .causal_yield import CausalYield, CausalYieldConfig
from .privileged_yield import PrivilegedYield, PrivilegedYieldConfig

__all__ = ["BlindCruise", "BlindCruiseConfig", "CausalYield", "CausalYieldConfig", "PrivilegedYield",
           "PrivilegedYieldConfig", "ReferenceDriver", "accel_to_action"]
