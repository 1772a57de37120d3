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
look novel. It remains available (``host_v``) for experiments.

**Fade** (off by default; an experiment, not a validated improvement). With ``rel_fade_start_m`` and
``rel_fade_end_m`` set (e.g. 20 and 35 m), a real vehicle farther than the end distance reads exactly as
the virtual one ("nothing near"), and between the two each relative feature blends linearly from its
real value into the "nothing near" value. It shrinks the novel region, so that the MP manager creates
fewer MPs; but then the stage-0 MPs keep driving until the other vehicle is close, which in the one
pilot run so far ended more lane-change episodes in a collision (issue notes of 2026-12-14).

**Situation position** (off by default; an experiment of issue 12). With ``position_off_within_m`` and
``position_on_beyond_m`` set (e.g. 20 and 40 m), the host's position features (``host_x``, ``host_y``) read
0 while a real vehicle is within the first distance, the true position beyond the second, and are scaled
linearly in between. On the empty road (the virtual vehicle is 100 m away) nothing changes, so the skill
chain still tells one stretch of the route from another; but the sets fit on states with a vehicle near,
the MP manager's novelty MPs, then depend only on where that vehicle is and how it moves relative to
the host: one situation looks alike wherever along the route it happens, and an MP learned for it is
available wherever it comes back. The MPs' policies still see the full state.

A stage-0 state (empty road) always shows the virtual far vehicle, so a real vehicle within
~20 m moves the relative features several length scales away from every stage-0 sample: that is what
the MP manager's novelty test relies on (:mod:`hmp.hrl.manager`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["FEATURES", "FeatureConfig", "FeatureMap"]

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
    # Fade (module docstring), off by default: a vehicle farther than rel_fade_end_m reads exactly as
    # "nothing near"; between the two distances its relative features blend linearly into that.
    rel_fade_start_m: float | None = None  # both None: no fade
    rel_fade_end_m: float | None = None
    # Situation position (module docstring), off by default: host_x / host_y read 0 with a real vehicle
    # within position_off_within_m, the true position beyond position_on_beyond_m, scaled linearly between.
    position_off_within_m: float | None = None  # both None: the position is always the true one
    position_on_beyond_m: float | None = None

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
        fade = (self.rel_fade_start_m, self.rel_fade_end_m)
        if (fade[0] is None) != (fade[1] is None):
            raise ValueError("FeatureConfig: set both rel_fade_start_m and rel_fade_end_m, or neither")
        if fade[0] is not None and not 0 < fade[0] <= fade[1] <= self.rel_pos_clip_m:
            raise ValueError("FeatureConfig: need 0 < rel_fade_start_m <= rel_fade_end_m <= rel_pos_clip_m")
        pos = (self.position_off_within_m, self.position_on_beyond_m)
        if (pos[0] is None) != (pos[1] is None):
            raise ValueError("FeatureConfig: set both position_off_within_m and position_on_beyond_m, or neither")
        if pos[0] is not None and not 0 <= pos[0] < pos[1]:
            raise ValueError("FeatureConfig: need 0 <= position_off_within_m < position_on_beyond_m")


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
        self._fading = config.rel_fade_start_m is not None
        self._fade0 = float(config.rel_fade_start_m) if self._fading else math.inf
        self._fade1 = float(config.rel_fade_end_m) if self._fading else math.inf
        self._situation = config.position_off_within_m is not None
        self._pos0 = float(config.position_off_within_m) if self._situation else 0.0
        self._pos1 = float(config.position_on_beyond_m) if self._situation else 0.0
        # "nothing near" (the virtual vehicle) in every relative feature: the value a faded vehicle reads
        self._far = {"other_lon": self._clip * self._inv_rel, "other_lat": 0.0, "other_dist": self._clip * self._inv_rel,
                     "other_vlon": 0.0, "other_vlat": 0.0, "other_cos_dyaw": self._yw, "other_sin_dyaw": 0.0}

    def _weight(self, dist):
        """Fade weight of the real vehicle (scalar or array; only with a fade): 1 up to rel_fade_start_m,
        linear to 0 at rel_fade_end_m."""
        return np.clip((self._fade1 - dist) / max(self._fade1 - self._fade0, 1e-12), 0.0, 1.0)

    def _position_weight(self, dist):
        """Situation position (only when set): 0 within position_off_within_m, linear to 1 at
        position_on_beyond_m (scalar or array)."""
        return np.clip((dist - self._pos0) / (self._pos1 - self._pos0), 0.0, 1.0)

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
        u = self._position_weight(dist) if self._situation else 1.0
        cols = {
            "host_x": lambda: u * xh * self._inv_pos,
            "host_y": lambda: u * yh * self._inv_pos,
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
        if self._fading:
            w = self._weight(dist)
            for j, n in enumerate(self.names):
                if n in self._far:
                    out[:, j] = w * out[:, j] + (1.0 - w) * self._far[n]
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
        w = float(self._weight(dist)) if self._fading and dist > self._fade0 else 1.0
        u = float(self._position_weight(dist)) if self._situation and dist < self._pos1 else 1.0
        vals = []
        for n in self.names:
            if n == "host_x":
                vals.append(u * xh * self._inv_pos)
            elif n == "host_y":
                vals.append(u * yh * self._inv_pos)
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
            if w != 1.0 and n in self._far:
                vals[-1] = w * vals[-1] + (1.0 - w) * self._far[n]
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
        """Inverse of :meth:`to_dict` (a dict from before the fade existed has no fade either)."""
        d = dict(d)
        d["names"] = tuple(d["names"])
        return cls(FeatureConfig(**d))

    def __repr__(self) -> str:
        return f"FeatureMap({', '.join(self.names)})"
