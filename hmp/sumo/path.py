"""Planar reference paths: a polyline resampled at a fixed spacing, with arclength, heading and curvature.

Pure geometry (no SUMO calls). Every vehicle in hmp follows one of these: the host its route's centre line,
the other vehicles their scripted paths. Lookups are O(1) by arclength; progress tracking is a local
hill-climb from the last known index, so a step costs a few microseconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _resample(points: np.ndarray, spacing_m: float) -> np.ndarray:
    seg = np.diff(points, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    keep = np.concatenate([[True], seg_len > 1e-9])  # drop repeated vertices (lane joins)
    points = points[keep]
    seg = np.diff(points, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    s = np.concatenate([[0.0], np.cumsum(seg_len)])
    n = max(2, int(math.ceil(s[-1] / spacing_m)) + 1)
    s_new = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(s_new, s, points[:, 0]), np.interp(s_new, s, points[:, 1])])


def hermite_join(p0, heading0_rad: float, p1, heading1_rad: float, n: int = 40) -> np.ndarray:
    """A cubic Hermite curve from pose (p0, heading0) to (p1, heading1), tangents scaled to the chord.

    Used to join the legs of a scripted path where SUMO has no connection (a lane change, a U-turn).
    """
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    chord = max(float(np.hypot(*(p1 - p0))), 1e-6)
    # A U-turn (opposite headings, short chord) needs longer tangents to stay round.
    scale = chord * (1.0 + 0.5 * (1.0 - math.cos(heading1_rad - heading0_rad)))
    m0 = scale * np.array([math.cos(heading0_rad), math.sin(heading0_rad)])
    m1 = scale * np.array([math.cos(heading1_rad), math.sin(heading1_rad)])
    t = np.linspace(0.0, 1.0, n)[:, None]
    h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
    h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
    return h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1


@dataclass
class Path:
    """A polyline resampled every ``spacing_m`` metres.

    Attributes: ``xy`` (n, 2) points, ``s_m`` (n,) arclength, ``heading_rad`` (n,), ``curvature_1pm`` (n,).
    """

    xy: np.ndarray
    spacing_m: float

    @classmethod
    def from_points(cls, points, spacing_m: float = 0.25) -> "Path":
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError("a path needs at least two (x, y) points")
        return cls(_resample(pts, spacing_m), spacing_m)

    def __post_init__(self) -> None:
        d = np.diff(self.xy, axis=0)
        self.ds_m = float(np.hypot(d[:, 0], d[:, 1]).mean())
        self.s_m = np.arange(len(self.xy)) * self.ds_m
        self.length_m = float(self.s_m[-1])
        h = np.arctan2(d[:, 1], d[:, 0])
        self.heading_rad = np.concatenate([h, h[-1:]])
        dh = np.diff(np.unwrap(self.heading_rad))
        k = np.concatenate([dh, dh[-1:]]) / self.ds_m
        self.curvature_1pm = np.convolve(k, np.ones(5) / 5, mode="same")  # light smoothing of the finite differences
        # plain Python lists: scalar indexing is several times faster than numpy indexing in the step loop
        self._x = self.xy[:, 0].tolist()
        self._y = self.xy[:, 1].tolist()
        self._n = len(self._x)

    # --- lookups by arclength -------------------------------------------------------------------------
    def point_at(self, s_m: float) -> tuple[float, float]:
        """(x, y) at arclength s (clamped; beyond the end it extrapolates along the last heading)."""
        f = s_m / self.ds_m
        if f <= 0.0:
            return self._x[0], self._y[0]
        i = int(f)
        if i >= self._n - 1:
            extra = s_m - self.length_m
            h = self.heading_rad[-1]
            return self._x[-1] + extra * math.cos(h), self._y[-1] + extra * math.sin(h)
        t = f - i
        return self._x[i] + t * (self._x[i + 1] - self._x[i]), self._y[i] + t * (self._y[i + 1] - self._y[i])

    def heading_at(self, s_m: float) -> float:
        i = min(max(int(round(s_m / self.ds_m)), 0), self._n - 1)
        return float(self.heading_rad[i])

    def pose_at(self, s_m: float) -> tuple[float, float, float]:
        x, y = self.point_at(s_m)
        return x, y, self.heading_at(s_m)

    # --- progress tracking ---------------------------------------------------------------------------
    def track(self, x: float, y: float, index_hint: int) -> tuple[int, float, float]:
        """Nearest point near ``index_hint`` by local hill-climb.

        Returns (index, arclength s_m, signed lateral offset_m; positive = left of the path).
        """
        xs, ys, n = self._x, self._y, self._n
        i = min(max(index_hint, 0), n - 1)
        d = (xs[i] - x) ** 2 + (ys[i] - y) ** 2
        while i + 1 < n:
            dn = (xs[i + 1] - x) ** 2 + (ys[i + 1] - y) ** 2
            if dn > d:
                break
            i, d = i + 1, dn
        while i > 0:
            dp = (xs[i - 1] - x) ** 2 + (ys[i - 1] - y) ** 2
            if dp >= d:
                break
            i, d = i - 1, dp
        j = i if i + 1 < n else i - 1  # project on segment j -> j+1
        sx, sy = xs[j + 1] - xs[j], ys[j + 1] - ys[j]
        seg2 = sx * sx + sy * sy
        t = ((x - xs[j]) * sx + (y - ys[j]) * sy) / seg2
        s = (j + t) * self.ds_m
        lateral = (sx * (y - ys[j]) - sy * (x - xs[j])) / math.sqrt(seg2)
        return i, s, lateral

    def nearest_index(self, x: float, y: float) -> int:
        """Global nearest vertex (O(n); used once at placement, not per step)."""
        return int(np.argmin((self.xy[:, 0] - x) ** 2 + (self.xy[:, 1] - y) ** 2))
