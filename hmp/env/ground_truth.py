"""What the simulation knows and no learner sees: the other vehicles' true paths, speeds and trigger
state. Only the reference drivers read it (``hmp.reference``: the privileged yielding rule that calibrates
Table II from above); the learners see the 8-d observation and the documented ``info`` keys only.

Background vehicles (SUMO's own traffic, when the env has it) are in the list too, from their true SUMO
state: their pose and speed, and as their path the lanes SUMO will drive them along to the next normal
lane (the junction's internal lanes included), with its conflict point on the host's route. They have
no scripted speed profile (``profile`` None): SUMO decides their speed, so a reader predicts them at
their current speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hmp.sumo import Path

from .triggers import EpisodeTrigger, conflict_point


@dataclass(frozen=True)
class HostTruth:
    path: Path  # the host's route (rear-axle reference line)
    s_m: float  # rear-axle arclength along it
    v_mps: float
    rear_to_centre_m: float
    rear_to_front_m: float
    length_m: float
    width_m: float


@dataclass(frozen=True)
class OtherTruth:
    name: str  # the subtask, or "background"
    will_move: bool  # this episode's draw: it moves (else it stays stopped where it is)
    moving: bool  # it has set off
    trigger: EpisodeTrigger | None  # the pending departure condition (None once it has set off, or never)
    path: Path  # its scripted path (rear-axle reference line)
    s_m: float  # rear-axle arclength along it
    v_mps: float
    target_mps: float  # its PID set point once moving
    profile: list[float] | None  # its speed limit along the path (curves), one value per path point; None:
    # a background vehicle, whose speed SUMO decides
    x_m: float  # body centre
    y_m: float
    yaw_rad: float
    conflict: tuple[float, float] | None  # where its path first meets the host's route: (route m, path m)
    vid: str = ""  # the vehicle id


def privileged_state(env) -> tuple[HostTruth, list[OtherTruth]]:
    """The host and every present other vehicle of an :class:`~hmp.env.IntersectionEnv`, this step."""
    b, geom = env.bridge, env.config.bridge.geometry
    h = b.host
    host = HostTruth(h.path, h.s, h.v, geom.rear_to_centre_m, geom.rear_to_front_m, geom.length_m, geom.width_m)
    pending = {t.vid: t for t in env._triggers}
    layouts = {st.spec.name: st for st in env.layout.subtasks}
    others = []
    for o in b.others:
        name = o.spec.role
        cx, cy, yaw, _ = o.state()
        others.append(OtherTruth(name, bool(env.episode_spec["subtasks"][name]["moved"]), o.moving,
                                 pending.get(o.spec.vid), o.path, o.s, o.v, o.target, o.profile, cx, cy, yaw,
                                 layouts[name].conflict, o.spec.vid))
    return host, others + _background_truths(env, h.path, geom.rear_to_front_m)


def _background_truths(env, route: Path, rear_to_front_m: float) -> list[OtherTruth]:
    """The background vehicles near the host (``bridge.background_states``) with the lanes SUMO plans
    for them; a vehicle whose next lanes are unknown gets a path of its current lane alone."""
    near = env.bridge.background_states(env.config.sensing_range_m)
    out = []
    for vid, (lane, pos_m, ahead) in env.bridge.background_lanes(list(near)).items():
        cx, cy, yaw, v, _ = near[vid]
        path, conflict = _lane_path(env, lane, ahead[-1] if ahead else None, route)
        out.append(OtherTruth("background", True, True, None, path, pos_m - rear_to_front_m, v, v, None, cx, cy, yaw,
                              conflict, vid))
    return out


def _lane_path(env, lane: str, to_lane: str | None, route: Path) -> tuple[Path, tuple[float, float] | None]:
    """The path along ``lane`` and on to ``to_lane`` (cached per env), and where it meets the host's route."""
    key = (lane, to_lane)
    if key not in env._lane_paths:
        net = env.network
        lanes = (net.lanes_ahead(lane, to_lane) if to_lane else []) or [lane]
        pts = np.vstack([net.lane_shape(lid)[:, :2] for lid in lanes])
        keep = np.r_[True, np.hypot(*np.diff(pts, axis=0).T) > 1e-6]  # joined lanes share an end point
        path = Path.from_points(pts[keep], 0.25)
        env._lane_paths[key] = (path, conflict_point(route, path))
    return env._lane_paths[key]
