"""``hmp/Intersection-v1`` (and v0): the paper's intersection task as a Gymnasium environment (DESIGN §2-4).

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
vehicle waits until its trigger fires (``hmp.env.triggers``): in v1 when the host's time to arrival at the
conflict point (or its time gap to a cut-in) falls to a per-episode threshold, in v0 when the host passes a
fixed point of its route; a vehicle without a trigger moves at once. ``info`` reports per subtask
``subtask_<name>_present``, ``_moved`` and ``_passed``, plus each reward term and the outcome flags
(``goal``; ``is_success``, the same flag under the name Stable-Baselines3 reads for its success rates).
Observations in [-1, 1]: ``gym.make(..., normalize_obs=True)`` (:mod:`hmp.env.wrappers`).

Background traffic (``background="light"`` or ``"dense"``, a density of the scenario file's ``background``
section; ``hmp.env.background_section``): SUMO's own vehicles around the host, driven by SUMO. They count for the
nearest-vehicle half of the observation and for hmp's collision test like the subtask vehicles; the same
reset seed gives the same traffic (SUMO's ``--seed`` is drawn from ``np_random``). The default,
``none``, is the paper's scenario and runs exactly as without the feature.

SUMO backend (``sumo_backend``, :mod:`hmp.sumo.backend`): ``"libsumo"`` (the default, the fast one; one
per process) or ``"traci"`` (a SUMO process per env, so several envs live in one process: vector envs, an
evaluation env beside the training one). An env asked for libsumo while another env of the process holds
it takes TraCI by itself, with a one-time warning. Both give the same episodes, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import gymnasium as gym
import numpy as np

from hmp.registration import DEFAULT_ENV_ID, ENVS
from hmp.sumo import BridgeParams, RoadNetwork, SumoBridge, VehicleSpec
from hmp.sumo.backend import DEFAULT_BACKEND
from hmp.sumo.background_traffic import max_speed_of
from hmp.sumo.bridge import BACKGROUND_ROLE

from .layout import Layout, build_layout
from .ground_truth import privileged_state
from .reward import RewardConfig, reward_terms
from .scenario import ArrivalTrigger, GapTrigger, Scenario, ScenarioError, load_scenario
from .triggers import EpisodeTrigger, episode_trigger, route_offsets, travel_time_s

# Gymnasium ids and their scenario files (hmp.registration): v1 (arrival-timed, the default) and v0
SCENARIOS = {env_id: Path(kwargs["scenario"]) for env_id, kwargs in ENVS.items()}
DEFAULT_SCENARIO = SCENARIOS[DEFAULT_ENV_ID]


def scenario_of(env_id: str) -> Path:
    """The scenario file of a registered hmp env id."""
    if env_id not in SCENARIOS:
        raise ScenarioError(f"unknown env id {env_id!r}; hmp registers {list(SCENARIOS)}")
    return SCENARIOS[env_id]

HOST_COLOR = (220, 30, 30, 255)
SUBTASK_COLORS = [(30, 100, 255, 255), (0, 180, 220, 255), (130, 60, 230, 255), (40, 160, 90, 255)]


@dataclass(frozen=True)
class EnvConfig:
    max_steps: int = 1000  # per episode ("epoch"), paper Figs. 4-5
    sensing_range_m: float = 100.0  # beyond this the other half of the state is the virtual vehicle
    reward: RewardConfig = field(default_factory=RewardConfig)
    bridge: BridgeParams = field(default_factory=BridgeParams)


def observation_box(scenario: Scenario, network: RoadNetwork, config: EnvConfig) -> gym.spaces.Box:
    """The observation space: bounds that hold every state the scenario can produce (issue 27).

    Positions: the network's boundary widened by the sensing range (plus 10 m), where the virtual vehicle
    can lie. Yaw: [-pi, pi]. The host's speed: [0, v_max] (the bridge caps it). The other vehicle's speed:
    the bridge caps the subtask vehicles at the same v_max (their speed ranges are checked against it), and
    SUMO caps each background vehicle type at its ``maxSpeed`` (``max_speed_mps``, v_max unless the file
    sets another), so the bound is the largest of these over every density of the scenario, whichever one
    an episode uses. The default scenario's background types keep v_max: its box is the paper-setting box."""
    vmax = config.bridge.limits.v_max_mps
    _check_speeds(scenario, vmax)
    other_vmax = max([vmax, *(max_speed_of(t, vmax) for spec in scenario.background.values() for t in spec.vtypes)])
    x0, y0, x1, y1 = network.bounds()
    m = config.sensing_range_m + 10.0
    lo = np.array([x0 - m, y0 - m, -math.pi, 0.0] * 2, dtype=np.float32)
    hi = np.array([x1 + m, y1 + m, math.pi, vmax, x1 + m, y1 + m, math.pi, other_vmax], dtype=np.float32)
    return gym.spaces.Box(lo, hi, dtype=np.float32)


def _check_speeds(scenario: Scenario, vmax: float) -> None:
    """Speeds the scenario asks of bridge-driven vehicles must lie within the bridge's cap (no silent clip)."""
    if scenario.host.start_speed_mps > vmax:
        raise ScenarioError(f"{scenario.file}: host.start_speed_mps: {scenario.host.start_speed_mps} m/s exceeds "
                            f"the vehicles' top speed {vmax} m/s (BridgeParams.limits.v_max_mps)")
    for st in scenario.subtasks:
        hi = st.vehicle.speed_mps.hi
        if hi > vmax:
            raise ScenarioError(f"{scenario.file}: subtasks.{st.name}.vehicle.speed_mps: {hi} m/s exceeds the "
                                f"vehicles' top speed {vmax} m/s (BridgeParams.limits.v_max_mps)")


def _trigger_range(trigger):
    """The per-episode range a trigger draws from (None: it draws nothing)."""
    if isinstance(trigger, ArrivalTrigger):
        return trigger.offset_s
    if isinstance(trigger, GapTrigger):
        return trigger.gap_s
    return None


def _action_value(action) -> float:
    """The one finite number an action holds, as a Python float (float64); ``ValueError`` otherwise.

    The common forms (a float ndarray of one element, a Python float) are read directly; anything else goes
    through ``np.asarray(action, float64)``: the same value either way (a float32 or float64 element
    converts to float64 exactly), at a fraction of the cost (issue 42: the array check took ~18 us a step)."""
    if type(action) is np.ndarray and action.size == 1 and action.dtype.kind == "f":
        value = float(action.reshape(-1)[0])
    elif type(action) is float:
        value = action
    else:
        try:
            a = np.asarray(action, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            a = np.empty(0)
        value = float(a[0]) if a.size == 1 else math.nan
    if not math.isfinite(value):
        raise ValueError(f"action must be one finite number (throttle > 0, brake < 0; outside [-1, 1] it is clipped); "
                         f"got {action!r}")
    return value


class IntersectionEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, scenario: str | Path | Scenario | None = None, presence: Mapping[str, float] | None = None,
                 move_probability: Mapping[str, float] | float | None = None, config: EnvConfig | None = None,
                 sumo_args: tuple[str, ...] = (), background: str | None = None,
                 sumo_backend: str = DEFAULT_BACKEND) -> None:
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario or DEFAULT_SCENARIO)
        self.config = config or EnvConfig()
        self.network = RoadNetwork(self.scenario.net_file)
        self.layout: Layout = build_layout(self.scenario, self.network)
        self.subtask_names = self.scenario.subtask_names
        self.presence = self._check_probs(presence, "presence", {s.name: s.presence_probability for s in self.scenario.subtasks})
        self.move_probability = self._check_probs(move_probability, "move_probability",
                                                  {s.name: s.move_probability for s in self.scenario.subtasks})
        self.bridge = SumoBridge(self.network, str(self.scenario.sumocfg), self.config.bridge, tuple(sumo_args),
                                 sumo_backend)
        self.set_background(background)
        self.observation_space = observation_box(self.scenario, self.network, self.config)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        self._steps = 0
        self._episode: dict[str, Any] = {}
        self._lane_paths: dict = {}  # privileged state: background vehicles' paths by lanes (hmp.env.ground_truth)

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

    def set_background(self, density: str | None) -> None:
        """Background traffic from the next reset on: a density of the scenario's ``background`` section
        (``none``/None: no background, the paper's scenario)."""
        spec = self.scenario.background_density(density)
        self.background = spec.name
        self.bridge.set_background(spec)

    # --- gymnasium API -------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if options and "presence" in options:
            self.set_stage(options["presence"], options.get("move_probability"))
        if options and "background" in options:
            self.set_background(options["background"])
        rng = self.np_random
        sumo_seed = int(rng.integers(0, 2**31 - 1))
        L = self.layout
        host = VehicleSpec(self.bridge.HOST_ID, "host", L.host_path, L.host_route_edge, L.start_m,
                           self.scenario.host.start_speed_mps, color=HOST_COLOR, route_edges=L.host_route_edges)
        others, ep = [], {"sumo_seed": sumo_seed, "subtasks": {}}
        if self.bridge.background_spec.active:  # recorded only with background: v1 episodes stay as they were
            ep["background"] = self.background
        waiting = []  # (subtask layout, vehicle id, this episode's trigger draw)
        for i, st in enumerate(L.subtasks):
            name = st.spec.name
            # draw every random number whether or not it is used, so stages share the random stream layout
            present = bool(rng.random() < self.presence[name])
            moves = bool(rng.random() < self.move_probability[name])
            start_m = st.spec.vehicle.start_m.sample(rng)
            speed = st.spec.vehicle.speed_mps.sample(rng)
            trig = st.spec.vehicle.trigger
            draw_range = _trigger_range(trig)
            draw = None if draw_range is None else draw_range.sample(rng)
            moves = present and moves
            ep["subtasks"][name] = {"present": present, "moved": moves, "start_m": start_m,
                                    "speed_mps": speed if moves else 0.0, "set_off_step": None}
            if not present:
                continue
            vid = f"{name}"
            at_once = moves and trig is None
            others.append(VehicleSpec(vid, name, st.path, st.route_edge, start_m, speed if at_once else 0.0,
                                      speed, at_once, SUBTASK_COLORS[i % len(SUBTASK_COLORS)], st.route_edges))
            if at_once:
                ep["subtasks"][name]["set_off_step"] = 0
            elif moves:
                waiting.append((st, vid, draw))
        self.bridge.reset(sumo_seed, host, others)
        self._triggers = [self._episode_trigger(st, vid, draw) for st, vid, draw in waiting]
        for t in self._triggers:
            ep["subtasks"][t.vid]["trigger"] = {"kind": t.kind, "point_m": t.point_m, "threshold_s": t.threshold_s}
        self._episode = ep
        self._steps = 0
        self._passed = {st.spec.name: False for st in L.subtasks}
        self._zone_end = {st.spec.name: st.zone_end_m for st in L.subtasks}
        self._check_triggers()
        obs = self._observe()
        return obs, self._info(obs_only=True)

    def step(self, action):
        value = _action_value(action)
        if not self._episode:
            raise RuntimeError("call reset() before step()")
        throttle_brake = min(max(value, -1.0), 1.0)  # out-of-range actions are clipped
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
    def _episode_trigger(self, st, vid: str, draw: float | None) -> EpisodeTrigger:
        """A waiting vehicle's trigger with this episode's numbers: its travel time to the conflict point
        (time_to_arrival) or where its rear lies along the host's route (time_gap)."""
        veh = next(o for o in self.bridge.others if o.spec.vid == vid)
        p = self.config.bridge
        vehicle_time = rear_route_m = None
        if isinstance(st.spec.vehicle.trigger, ArrivalTrigger):
            target_m = st.conflict[1] - p.geometry.rear_to_front_m  # its front at the conflict point
            vehicle_time = travel_time_s(veh.profile, st.path.ds_m, veh.s, target_m, veh.target, p.pid, p.limits,
                                         p.step_length_s)
        elif isinstance(st.spec.vehicle.trigger, GapTrigger):
            cx, cy, _, _ = veh.state()
            centre_m = float(route_offsets(self.layout.host_path, np.array([[cx, cy]]))[0][0])
            rear_route_m = centre_m - p.geometry.length_m / 2.0
        return episode_trigger(st.spec.vehicle.trigger, vid, draw, st.trigger_m,
                               None if st.conflict is None else st.conflict[0], vehicle_time, rear_route_m)

    def _check_triggers(self) -> None:
        """Set off every waiting vehicle whose trigger fires now (hmp.env.triggers)."""
        if not self._triggers:
            return
        h = self.bridge.host
        front_m = h.s + self.config.bridge.geometry.rear_to_front_m
        for t in [t for t in self._triggers if t.fires(h.s, front_m, h.v)]:
            self.bridge.set_moving(t.vid, True)
            self._episode["subtasks"][t.vid]["set_off_step"] = self._steps
            self._triggers.remove(t)

    def _observe(self) -> np.ndarray:
        h = self.bridge.host
        hx, hy, hyaw, hv = h.state()
        best, best_d2 = None, self.config.sensing_range_m ** 2
        for o in self.bridge.others:
            ox, oy, _, _ = o.state()
            d2 = (ox - hx) ** 2 + (oy - hy) ** 2
            if d2 <= best_d2:
                best, best_d2 = o, d2
        other = None if best is None else best.state()
        nearest = "" if best is None else best.spec.vid
        for vid, (ox, oy, oyaw, ov, _) in self.bridge.background_states().items():  # empty without background
            d2 = (ox - hx) ** 2 + (oy - hy) ** 2
            if d2 < best_d2 or (other is None and d2 <= best_d2):  # ties: the subtask vehicle
                other, nearest, best_d2 = (ox, oy, oyaw, ov), vid, d2
        if other is None:
            r = self.config.sensing_range_m
            other = (hx + r * math.cos(hyaw), hy + r * math.sin(hyaw), hyaw, hv)
        self._nearest = nearest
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
        for vid, cx, cy, yaw, v, fx, fy, ang in self.bridge.background_poses():  # SUMO's own traffic, if any
            out.append({"vid": vid, "role": BACKGROUND_ROLE, "x_m": cx, "y_m": cy, "yaw_rad": yaw, "v_mps": v,
                        "front_x_m": fx, "front_y_m": fy, "angle_deg": ang})
        return out

    def privileged_state(self):
        """The other vehicles' true paths, speeds and trigger state (``hmp.env.ground_truth``): for the
        reference drivers only; no learner reads it."""
        return privileged_state(self)

    @property
    def episode_spec(self) -> dict[str, Any]:
        """What was drawn at the last reset (SUMO seed; per subtask present/moved/start/speed)."""
        return self._episode


__all__ = ["DEFAULT_ENV_ID", "DEFAULT_SCENARIO", "EnvConfig", "IntersectionEnv", "SCENARIOS", "scenario_of"]
