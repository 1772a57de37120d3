"""What the simulation knows and no learner sees: the other vehicles' true paths, speeds and trigger
state. Only the reference drivers read it (``hmp.reference``: the privileged yielding rule that calibrates
Table II from above); the learners see the 8-d observation and the documented ``info`` keys only.
"""

from __future__ import annotations

from dataclasses import dataclass

from hmp.sumo import Path

from .triggers import EpisodeTrigger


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
    name: str  # the subtask
    will_move: bool  # this episode's draw: it moves (else it stays stopped where it is)
    moving: bool  # it has set off
    trigger: EpisodeTrigger | None  # the pending departure condition (None once it has set off, or never)
    path: Path  # its scripted path (rear-axle reference line)
    s_m: float  # rear-axle arclength along it
    v_mps: float
    target_mps: float  # its PID set point once moving
    profile: list[float]  # its speed limit along the path (curves), one value per path point
    x_m: float  # body centre
    y_m: float
    yaw_rad: float
    conflict: tuple[float, float] | None  # where its path first meets the host's route: (route m, path m)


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
                                 layouts[name].conflict))
    return host, others
