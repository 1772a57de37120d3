"""The ceiling a learner can be measured against: the privileged rule's yielding, from what is public or sensed.

:class:`CausalYield` is :class:`~hmp.reference.privileged_yield.PrivilegedYield` (cruise, follow with the
IDM, gap acceptance at each crossing) with the ground truth replaced by the public view of
:mod:`hmp.env.sensed`. Three things change:

1. **Will a waiting vehicle come?** The privileged rule reads the episode's draw. This rule cannot: a
   vehicle that stands may still set off, so its crossing stays closed (the host stops before it) until
   the host's front is within the trigger's public ``min_distance_m`` of the point the trigger measures to
   (the conflict point; for the cut-in, the vehicle's rear). By then any vehicle that moves has set off,
   so one still standing stays, and the host goes on. The distance the host covered in the last step is
   taken off first (:meth:`CausalYield._settled`): a trigger that fires on a step shows as motion only on
   the next.
2. **Has it set off?** A speed above ``hmp.env.sensed.STANDING_MPS``, as a sensor sees it; not the
   trigger's state.
3. **When does it come and go?** Its set speed is drawn per episode, so the occupancy window of the
   conflict zone is bounded by the scenario's speed range: it enters no earlier than at the range's top
   and leaves no later than at its bottom (the same PID and the path's curve limit as the bridge).

``sees``: ``all`` reads every vehicle; ``nearest`` only the one the 8-d observation shows (the nearest by
centre distance within the sensing range, found as the vehicle at the observation's other pose), so it
knows exactly what a learner's observation holds, plus the map.

It is a reference, not a learner: no learning, no exploration, no memory between steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hmp.env.sensed import SensedView
from hmp.env.triggers import route_offsets, travel_time_s

from .privileged_yield import PrivilegedYield, PrivilegedYieldConfig, background_time_s

SEES = ("all", "nearest")


@dataclass(frozen=True)
class CausalYieldConfig(PrivilegedYieldConfig):
    sees: str = "all"  # "all": every vehicle; "nearest": only the one the 8-d observation shows

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.sees not in SEES:
            raise ValueError(f"CausalYieldConfig.sees: {self.sees!r}; choose one of {list(SEES)}")


class CausalYield(PrivilegedYield):
    """The causal yielding rule (module docstring); it needs the env it drives in, for the public view."""

    name = "causal"
    config_cls = CausalYieldConfig

    def __init__(self, env=None, config: CausalYieldConfig = CausalYieldConfig()) -> None:
        super().__init__(env, config)
        self.name = "causal-nearest" if config.sees == "nearest" else "causal"  # its method, its column
        self._view = None if self.env is None else SensedView(self.env)  # checks the triggers: one line if not

    def bind(self, env) -> "CausalYield":
        return type(self)(env, self.config)

    @classmethod
    def load(cls, directory: str | Path) -> "CausalYield":
        return cls(None, cls.load_config(directory))  # unbound: bind(env) before acting

    def _state(self, obs: np.ndarray):
        host, others = self._view()
        if self.config.sees == "nearest":
            others = self._nearest(host, others, obs)
        return host, others

    def _nearest(self, host, others, obs: np.ndarray) -> list:
        """The vehicle the observation's other half shows, or none (the virtual vehicle)."""
        hx, hy = float(obs[0]), float(obs[1])
        rng2 = self.env.config.sensing_range_m ** 2
        seen = [o for o in others if (o.x_m - hx) ** 2 + (o.y_m - hy) ** 2 <= rng2]
        if not seen:
            return []
        ox, oy = float(obs[4]), float(obs[5])
        return [min(seen, key=lambda o: (o.x_m - ox) ** 2 + (o.y_m - oy) ** 2)]

    def _may_cross(self, o, host) -> bool:
        if o.moving:
            return True
        if o.trigger is None:  # no trigger: a subtask vehicle moves from the start or never
            return False
        return not self._settled(o, host)

    def _settled(self, o, host) -> bool:
        """Whether a standing vehicle has shown that it stays: the host's front has come within the trigger's
        ``min_distance_m`` of the trigger's point by more than it moved in the last step."""
        front_m = host.s_m + host.rear_to_front_m
        if o.trigger.kind == "time_to_arrival":
            point_m = o.conflict[0]
        else:  # time_gap: the waiting vehicle's rear along the host's route
            centre_m = float(route_offsets(host.path, np.array([[o.x_m, o.y_m]]))[0][0])
            point_m = centre_m - 0.5 * host.length_m
        last_step_m = (host.v_mps + self._limits.max_decel_mps2 * self._dt) * self._dt + 0.05
        return point_m - front_m <= o.trigger.min_distance_m - last_step_m

    def _window(self, o, enter_m: float, exit_m: float) -> tuple[float, float]:
        if o.speed_range_mps is None:  # background: SUMO decides its speed; predicted at its current one
            return background_time_s(o, enter_m), background_time_s(o, exit_m)
        lo, hi = o.speed_range_mps
        return self._travel(o, enter_m, hi), self._travel(o, exit_m, lo)

    def _travel(self, o, target_m: float, v_set_mps: float) -> float:
        """Its arrival at ``target_m`` for the set speed ``v_set_mps`` (0 where it is there already)."""
        return travel_time_s(o.limit_profile, o.path.ds_m, o.s_m, target_m, v_set_mps, self._pid, self._limits,
                             self._dt, v0_mps=o.v_mps)


__all__ = ["CausalYield", "CausalYieldConfig", "SEES"]
