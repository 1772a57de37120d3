"""``hmp/Intersection-v0``: the paper's intersection task as a Gymnasium environment (DESIGN §2-4).

Observation (eq. 1): ``Box(8,)`` float32, ``[x, y, yaw, v]`` of the host's body centre followed by the same
for the nearest other vehicle (centre distance), in SUMO world coordinates (m, rad in [-pi, pi), m/s).
When no other vehicle is within ``sensing_range_m``, the other half is a *virtual vehicle* that poses no
threat: ``sensing_range_m`` ahead of the host along its heading, with the host's yaw and speed.

Action: ``Box(-1, 1, (1,))``; positive = throttle, negative = brake (see ``hmp.sumo.kinematics``:
+3 m/s^2 full throttle, -6 m/s^2 full brake). Out-of-range actions are clipped to [-1, 1]; a NaN or
infinite action raises ``ValueError``. Pure pursuit steers the host along its route.

Episode: terminated on collision (another vehicle, or off the road) or on reaching the goal; truncated
after ``max_steps`` steps (1000, paper Figs. 4-5).

Subtasks: each has a presence probability (``presence``, per episode) and its vehicle moves with the
scenario's ``move_probability`` (else it stays stopped at its start point, off the host's lane). A moving
vehicle sets off when the host passes its trigger point (or at once). ``info`` reports per subtask
``subtask_<name>_present``, ``_moved`` and ``_passed``, plus each reward term and the outcome flags
(``goal``; ``is_success``, the same flag under the name Stable-Baselines3 reads for its success rates).
Observations in [-1, 1]: ``gym.make(..., normalize_obs=True)`` (:mod:`hmp.env.wrappers`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import gymnasium as gym
import numpy as np

from hmp.sumo import BridgeParams, RoadNetwork, SumoBridge, VehicleSpec

from .layout import Layout, build_layout
from .reward import RewardConfig, reward_terms
from .scenario import Scenario, ScenarioError, load_scenario

DEFAULT_SCENARIO = Path(__file__).resolve().parents[2] / "experiments" / "scenarios" / "intersection.yaml"

HOST_COLOR = (220, 30, 30, 255)
SUBTASK_COLORS = [(30, 100, 255, 255), (0, 180, 220, 255), (130, 60, 230, 255), (40, 160, 90, 255)]


@dataclass(frozen=True)
class EnvConfig:
    max_steps: int = 1000  # per episode ("epoch"), paper Figs. 4-5
    sensing_range_m: float = 100.0  # beyond this the other half of the state is the virtual vehicle
    reward: RewardConfig = field(default_factory=RewardConfig)
    bridge: BridgeParams = field(default_factory=BridgeParams)


class IntersectionEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, scenario: str | Path | Scenario | None = None, presence: Mapping[str, float] | None = None,
                 move_probability: Mapping[str, float] | float | None = None, config: EnvConfig | None = None,
                 sumo_args: tuple[str, ...] = ()) -> None:
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario or DEFAULT_SCENARIO)
        self.config = config or EnvConfig()
        self.network = RoadNetwork(self.scenario.net_file)
        self.layout: Layout = build_layout(self.scenario, self.network)
        self.subtask_names = self.scenario.subtask_names
        self.presence = self._check_probs(presence, "presence", {s.name: s.presence_probability for s in self.scenario.subtasks})
        self.move_probability = self._check_probs(move_probability, "move_probability",
                                                  {s.name: s.move_probability for s in self.scenario.subtasks})
        self.bridge = SumoBridge(self.network, str(self.scenario.sumocfg), self.config.bridge, tuple(sumo_args))
        x0, y0, x1, y1 = self.network.bounds()
        m = self.config.sensing_range_m + 10.0
        vmax = self.config.bridge.limits.v_max_mps
        lo = np.array([x0 - m, y0 - m, -math.pi, 0.0] * 2, dtype=np.float32)
        hi = np.array([x1 + m, y1 + m, math.pi, vmax] * 2, dtype=np.float32)
        self.observation_space = gym.spaces.Box(lo, hi, dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        self._steps = 0
        self._episode: dict[str, Any] = {}

    # --- configuration -------------------------------------------------------------------------------
    def _check_probs(self, probs, name: str, default: dict[str, float]) -> dict[str, float]:
        if probs is None:
            return dict(default)
        if isinstance(probs, (int, float)):
            probs = {k: float(probs) for k in default}
        unknown = set(probs) - set(default)
        if unknown:
            raise ScenarioError(f"{self.scenario.file}: {name}: unknown subtask(s) {sorted(unknown)}; "
                                f"this scenario has {list(default)}")
        out = dict(default)
        for k, p in probs.items():
            if not 0.0 <= float(p) <= 1.0:
                raise ScenarioError(f"{name}[{k}]: probability {p} is outside [0, 1]")
            out[k] = float(p)
        return out

    def set_stage(self, presence: Mapping[str, float], move_probability: Mapping[str, float] | None = None) -> None:
        """Switch the protocol stage (takes effect at the next reset)."""
        self.presence = self._check_probs(presence, "presence", {k: 0.0 for k in self.subtask_names})
        if move_probability is not None:
            self.move_probability = self._check_probs(move_probability, "move_probability", self.move_probability)

    # --- gymnasium API -------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if options and "presence" in options:
            self.set_stage(options["presence"], options.get("move_probability"))
        rng = self.np_random
        sumo_seed = int(rng.integers(0, 2**31 - 1))
        L = self.layout
        host = VehicleSpec(self.bridge.HOST_ID, "host", L.host_path, L.host_route_edge, L.start_m,
                           self.scenario.host.start_speed_mps, color=HOST_COLOR)
        others, ep = [], {"sumo_seed": sumo_seed, "subtasks": {}}
        self._triggers: list[tuple[float, str]] = []
        for i, st in enumerate(L.subtasks):
            name = st.spec.name
            # draw every random number whether or not it is used, so stages share the random stream layout
            present = bool(rng.random() < self.presence[name])
            moves = bool(rng.random() < self.move_probability[name])
            start_m = st.spec.vehicle.start_m.sample(rng)
            speed = st.spec.vehicle.speed_mps.sample(rng)
            moves = present and moves
            ep["subtasks"][name] = {"present": present, "moved": moves, "start_m": start_m,
                                    "speed_mps": speed if moves else 0.0}
            if not present:
                continue
            vid = f"{name}"
            at_once = moves and st.trigger_m is None
            others.append(VehicleSpec(vid, name, st.path, st.route_edge, start_m, speed if at_once else 0.0,
                                      speed, at_once, SUBTASK_COLORS[i % len(SUBTASK_COLORS)]))
            if moves and st.trigger_m is not None:
                self._triggers.append((st.trigger_m, vid))
        self._triggers.sort()
        self.bridge.reset(sumo_seed, host, others)
        self._episode = ep
        self._steps = 0
        self._passed = {st.spec.name: False for st in L.subtasks}
        self._zone_end = {st.spec.name: st.zone_end_m for st in L.subtasks}
        self._check_triggers()
        obs = self._observe()
        return obs, self._info(obs_only=True)

    def step(self, action):
        try:
            a = np.asarray(action, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            a = np.empty(0)
        if a.size != 1 or not np.all(np.isfinite(a)):
            raise ValueError(f"action must be one finite number in [-1, 1] (throttle > 0, brake < 0); got {action!r}")
        if not self._episode:
            raise RuntimeError("call reset() before step()")
        throttle_brake = min(max(float(a[0]), -1.0), 1.0)  # out-of-range actions are clipped
        lim = self.config.bridge.limits
        accel = throttle_brake * (lim.max_accel_mps2 if throttle_brake >= 0 else lim.max_decel_mps2)
        out = self.bridge.step(accel)
        self._steps += 1
        h = self.bridge.host
        goal = h.s >= self.layout.goal_m and not out.collision
        collision = bool(out.collision)
        for name, end in self._zone_end.items():
            if not self._passed[name] and h.s >= end and not collision:
                self._passed[name] = True
        self._check_triggers()
        terms = reward_terms(h.v, collision, goal, self.config.reward)
        reward = terms["r_vel"] + terms["r_living"] + terms["r_col"] + terms["r_goal"]
        terminated = collision or goal
        truncated = (not terminated) and self._steps >= self.config.max_steps
        obs = self._observe()
        info = self._info()
        info.update(terms)
        info.update(collision=collision, collision_kind=out.collision, collided_with=out.collided_with,
                    sumo_collision=out.sumo_collision, goal=goal, is_success=goal)  # is_success: SB3's name
        return obs, float(reward), terminated, truncated, info

    def close(self) -> None:
        self.bridge.close()

    # --- helpers -------------------------------------------------------------------------------------
    def _check_triggers(self) -> None:
        """Set off every waiting vehicle whose trigger point the host has passed (triggers sorted)."""
        s = self.bridge.host.s
        while self._triggers and s >= self._triggers[0][0]:
            self.bridge.set_moving(self._triggers.pop(0)[1], True)

    def _observe(self) -> np.ndarray:
        h = self.bridge.host
        hx, hy, hyaw, hv = h.state()
        best, best_d2 = None, self.config.sensing_range_m ** 2
        for o in self.bridge.others:
            ox, oy, _, _ = o.state()
            d2 = (ox - hx) ** 2 + (oy - hy) ** 2
            if d2 <= best_d2:
                best, best_d2 = o, d2
        if best is None:
            r = self.config.sensing_range_m
            other = (hx + r * math.cos(hyaw), hy + r * math.sin(hyaw), hyaw, hv)
            self._nearest = ""
        else:
            other = best.state()
            self._nearest = best.spec.vid
        return np.array((hx, hy, hyaw, hv, *other), dtype=np.float32)

    def _info(self, obs_only: bool = False) -> dict[str, Any]:
        h = self.bridge.host
        info: dict[str, Any] = {"step": self._steps, "progress_m": h.s - self.layout.start_m,
                                "route_length_m": self.layout.goal_m - self.layout.start_m,
                                "speed_mps": h.v, "nearest": self._nearest, "sumo_seed": self._episode["sumo_seed"]}
        for name, d in self._episode["subtasks"].items():
            info[f"subtask_{name}_present"] = d["present"]
            info[f"subtask_{name}_moved"] = d["moved"]
            info[f"subtask_{name}_passed"] = self._passed[name]
        return info

    # --- read-outs for recording and tests -------------------------------------------------------------
    def vehicle_poses(self) -> list[dict[str, Any]]:
        """Every vehicle's pose this step: id, role, body centre (x, y, yaw, v) and the SUMO pose
        (front bumper x, y and angle in degrees) that the bridge sent with moveToXY."""
        out = []
        for veh in self.bridge.vehicles():
            cx, cy, yaw, v = veh.state()
            fx, fy, ang = self.bridge.front_pose(veh)
            out.append({"vid": veh.spec.vid, "role": veh.spec.role, "x_m": cx, "y_m": cy, "yaw_rad": yaw, "v_mps": v,
                        "front_x_m": fx, "front_y_m": fy, "angle_deg": ang})
        return out

    @property
    def episode_spec(self) -> dict[str, Any]:
        """What was drawn at the last reset (SUMO seed; per subtask present/moved/start/speed)."""
        return self._episode


__all__ = ["DEFAULT_SCENARIO", "EnvConfig", "IntersectionEnv"]
