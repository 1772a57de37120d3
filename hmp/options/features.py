"""Features the initiation classifiers see: named, documented functions of the 8-d state (eq. 1).

The state is ``[x, y, yaw, v]`` of the host followed by the same of the nearest other vehicle, in SUMO
world coordinates (m, rad, m/s). When no vehicle is within sensing range, the environment fills the
other half with a *virtual* vehicle 100 m ahead of the host along its heading, with the host's yaw and
speed; the relative features below then read ``other_lon = rel_pos_clip_m / rel_pos_scale_m``,
``other_lat = 0``, ``other_vlon = other_vlat = 0`` ("nothing near").

Each feature is divided by a *fixed* scale (a config value, never fitted to data), so that an RBF
``gamma`` of 1 means "one length scale" in every dimension and a saved classifier stays valid whatever
data comes later.

=================  =====================================================================  ==========
name               definition                                                              unit/scale
=================  =====================================================================  ==========
host_x, host_y     host position                                                           pos_scale_m
host_v             host speed                                                              speed_scale_mps
host_cos_yaw,      heading of the host as a unit vector (times ``yaw_weight``)            unitless
host_sin_yaw
other_lon          other vehicle's position relative to the host, in the host frame       rel_pos_scale_m
other_lat          (lon = ahead, lat = to the left); the relative vector is shrunk
                   radially to at most ``rel_pos_clip_m`` so "far" and "virtual" agree
other_dist         distance to the other vehicle, clipped at ``rel_pos_clip_m``            rel_pos_scale_m
other_vlon         other vehicle's velocity minus the host's, in the host frame            speed_scale_mps
other_vlat
other_cos_dyaw,    relative heading as a unit vector (times ``yaw_weight``)               unitless
other_sin_dyaw
=================  =====================================================================  ==========

Defaults (:class:`FeatureConfig`): host position (where along the route) plus the other vehicle's
relative position and velocity (what is near). The host's own speed is *not* a default feature: the
speed profile changes as the policies learn (slow while the chain is built, ~5 m/s later), and with
``host_v`` the later, faster states of the very same situation drift out of the initiation sets and
look novel. It remains available (``host_v``) for experiments. (Two pilot variants, a fade of far vehicles
into "nothing near" and position features that switch off near a vehicle, left the core in issue 29:
:data:`RETIRED`.)

A stage-0 state (empty road) always shows the virtual far vehicle, so a real vehicle within
~20 m moves the relative features several length scales away from every stage-0 sample: that is what
the MP manager's novelty test relies on (:mod:`hmp.hrl.manager`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from hmp.config import ANY, drop_retired

__all__ = ["FEATURES", "FeatureConfig", "FeatureMap", "RETIRED"]

#: name -> one-line documentation (the table above).
FEATURES: dict[str, str] = {
    "host_x": "host x / pos_scale_m",
    "host_y": "host y / pos_scale_m",
    "host_v": "host speed / speed_scale_mps",
    "host_cos_yaw": "cos(host yaw) * yaw_weight",
    "host_sin_yaw": "sin(host yaw) * yaw_weight",
    "other_lon": "other vehicle ahead of the host (host frame, clipped) / rel_pos_scale_m",
    "other_lat": "other vehicle left of the host (host frame, clipped) / rel_pos_scale_m",
    "other_dist": "distance to the other vehicle (clipped) / rel_pos_scale_m",
    "other_vlon": "other's velocity minus host's, along the host heading / speed_scale_mps",
    "other_vlat": "other's velocity, across the host heading / speed_scale_mps",
    "other_cos_dyaw": "cos(other yaw - host yaw) * yaw_weight",
    "other_sin_dyaw": "sin(other yaw - host yaw) * yaw_weight",
}

# FeatureConfig fields of earlier versions (pilot variants, off by default) -> their "not used" value
RETIRED = {"rel_fade_start_m": None, "rel_fade_end_m": ANY, "position_off_within_m": None, "position_on_beyond_m": ANY}

DEFAULT_FEATURES = ("host_x", "host_y", "other_lon", "other_lat", "other_vlon", "other_vlat")


@dataclass(frozen=True)
class FeatureConfig:
    """Which features the initiation classifiers see, and their fixed scales (not in the paper).

    With the default scales and the classifier's ``gamma = 1`` the RBF kernel has a length scale of
    ~10 m along the route, ~5 m/s in speed and ~10 m in the other vehicle's relative position.
    """

    names: tuple[str, ...] = DEFAULT_FEATURES
    pos_scale_m: float = 10.0  # host position: 10 m per feature unit
    speed_scale_mps: float = 5.0  # speeds: the paper's 5 m/s target speed is one unit
    rel_pos_scale_m: float = 10.0  # other vehicle's relative position: 10 m per unit
    rel_pos_clip_m: float = 50.0  # relative vector shrunk to this length (virtual vehicle -> 5 units)
    yaw_weight: float = 1.0  # multiplier of the cos/sin heading features

    def __post_init__(self) -> None:
        unknown = [n for n in self.names if n not in FEATURES]
        if unknown:
            raise ValueError(f"FeatureConfig.names: unknown feature(s) {unknown}; known: {sorted(FEATURES)}")
        if not self.names:
            raise ValueError("FeatureConfig.names is empty")
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"FeatureConfig.names has duplicates: {self.names}")
        for f in ("pos_scale_m", "speed_scale_mps", "rel_pos_scale_m", "rel_pos_clip_m"):
            if not getattr(self, f) > 0:
                raise ValueError(f"FeatureConfig.{f} must be > 0")


class FeatureMap:
    """``states (B, 8) -> features (B, F)`` float64, and a fast path for one state (:meth:`one`).

    Non-finite inputs give non-finite features; callers (the classifier) treat those rows as outside.
    """

    STATE_DIM = 8

    def __init__(self, config: FeatureConfig = FeatureConfig()) -> None:
        self.config = config
        self.names: tuple[str, ...] = tuple(config.names)
        self.dim = len(self.names)
        self._inv_pos = 1.0 / config.pos_scale_m
        self._inv_speed = 1.0 / config.speed_scale_mps
        self._inv_rel = 1.0 / config.rel_pos_scale_m
        self._clip = float(config.rel_pos_clip_m)
        self._yw = float(config.yaw_weight)

    # ------------------------------------------------------------------ vectorised
    def __call__(self, states: np.ndarray) -> np.ndarray:
        s = np.asarray(states, dtype=np.float64)
        single = s.ndim == 1
        s = s.reshape(-1, self.STATE_DIM)
        xh, yh, th, vh, xo, yo, to, vo = (s[:, i] for i in range(8))
        c, sn = np.cos(th), np.sin(th)
        dx, dy = xo - xh, yo - yh
        lon = c * dx + sn * dy
        lat = -sn * dx + c * dy
        dist = np.hypot(lon, lat)
        with np.errstate(divide="ignore", invalid="ignore"):
            shrink = np.where(dist > self._clip, self._clip / np.maximum(dist, 1e-12), 1.0)
        dyaw = to - th
        cd, sd = np.cos(dyaw), np.sin(dyaw)
        cols = {
            "host_x": lambda: xh * self._inv_pos,
            "host_y": lambda: yh * self._inv_pos,
            "host_v": lambda: vh * self._inv_speed,
            "host_cos_yaw": lambda: c * self._yw,
            "host_sin_yaw": lambda: sn * self._yw,
            "other_lon": lambda: lon * shrink * self._inv_rel,
            "other_lat": lambda: lat * shrink * self._inv_rel,
            "other_dist": lambda: np.minimum(dist, self._clip) * self._inv_rel,
            "other_vlon": lambda: (vo * cd - vh) * self._inv_speed,
            "other_vlat": lambda: vo * sd * self._inv_speed,
            "other_cos_dyaw": lambda: cd * self._yw,
            "other_sin_dyaw": lambda: sd * self._yw,
        }
        out = np.stack([cols[n]() for n in self.names], axis=1)
        return out[0] if single else out

    # ------------------------------------------------------------------ one state
    def one(self, state) -> np.ndarray:
        """Features of a single state ``(8,) -> (F,)`` with scalar math (a few microseconds)."""
        xh, yh, th, vh, xo, yo, to, vo = (float(v) for v in state[:8])
        c, sn = math.cos(th), math.sin(th)
        dx, dy = xo - xh, yo - yh
        lon = c * dx + sn * dy
        lat = -sn * dx + c * dy
        dist = math.hypot(lon, lat)
        shrink = self._clip / dist if dist > self._clip else 1.0
        dyaw = to - th
        vals = []
        for n in self.names:
            if n == "host_x":
                vals.append(xh * self._inv_pos)
            elif n == "host_y":
                vals.append(yh * self._inv_pos)
            elif n == "host_v":
                vals.append(vh * self._inv_speed)
            elif n == "host_cos_yaw":
                vals.append(c * self._yw)
            elif n == "host_sin_yaw":
                vals.append(sn * self._yw)
            elif n == "other_lon":
                vals.append(lon * shrink * self._inv_rel)
            elif n == "other_lat":
                vals.append(lat * shrink * self._inv_rel)
            elif n == "other_dist":
                vals.append(min(dist, self._clip) * self._inv_rel)
            elif n == "other_vlon":
                vals.append((vo * math.cos(dyaw) - vh) * self._inv_speed)
            elif n == "other_vlat":
                vals.append(vo * math.sin(dyaw) * self._inv_speed)
            elif n == "other_cos_dyaw":
                vals.append(math.cos(dyaw) * self._yw)
            else:  # other_sin_dyaw
                vals.append(math.sin(dyaw) * self._yw)
        return np.array(vals, dtype=np.float64)

    # ------------------------------------------------------------------ inspection / persistence
    def describe(self) -> list[dict[str, str]]:
        """One row per feature: name and definition."""
        return [{"feature": n, "definition": FEATURES[n]} for n in self.names]

    def to_dict(self) -> dict:
        d = asdict(self.config)
        d["names"] = list(d["names"])
        return d

    @classmethod
    def from_dict(cls, d: dict) -> FeatureMap:
        """Inverse of :meth:`to_dict`; a dict saved by an earlier version loads without its :data:`RETIRED` fields."""
        d = drop_retired(d, RETIRED, "features")
        d["names"] = tuple(d["names"])
        return cls(FeatureConfig(**d))

    def __repr__(self) -> str:
        return f"FeatureMap({', '.join(self.names)})"
