"""Collision geometry: oriented bounding boxes (separating axes) and the drivable area (DESIGN §3).

SUMO's own collision detection misses side-by-side and off-road overlaps, so hmp decides collisions
here; SUMO's list is only a cross-check (see bridge.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path as _MplPath


def obb_corners(cx: float, cy: float, yaw: float, half_length: float, half_width: float) -> np.ndarray:
    """The 4 corners (front-left, front-right, rear-right, rear-left) of a box, shape (4, 2)."""
    c, s = math.cos(yaw), math.sin(yaw)
    fx, fy = c * half_length, s * half_length
    lx, ly = -s * half_width, c * half_width
    return np.array([[cx + fx + lx, cy + fy + ly], [cx + fx - lx, cy + fy - ly],
                     [cx - fx - lx, cy - fy - ly], [cx - fx + lx, cy - fy + ly]])


def obb_overlap(a: tuple[float, float, float, float, float], b: tuple[float, float, float, float, float]) -> bool:
    """True if two oriented boxes (cx, cy, yaw, half_length, half_width) overlap (separating axis theorem).

    Touching boxes (zero-width contact) do not count. A bounding-circle test rejects far pairs first.
    """
    ax, ay, ayaw, al, aw = a
    bx, by, byaw, bl, bw = b
    dx, dy = bx - ax, by - ay
    ra2 = al * al + aw * aw
    rb2 = bl * bl + bw * bw
    if dx * dx + dy * dy >= ra2 + rb2 + 2.0 * math.sqrt(ra2 * rb2):
        return False
    ca, sa, cb, sb = math.cos(ayaw), math.sin(ayaw), math.cos(byaw), math.sin(byaw)
    # the four candidate axes: each box's length and width directions
    for ux, uy in ((ca, sa), (-sa, ca), (cb, sb), (-sb, cb)):
        dist = abs(dx * ux + dy * uy)
        proj_a = al * abs(ca * ux + sa * uy) + aw * abs(-sa * ux + ca * uy)
        proj_b = bl * abs(cb * ux + sb * uy) + bw * abs(-sb * ux + cb * uy)
        if dist >= proj_a + proj_b:
            return False
    return True


def polyline_to_polygon(points: np.ndarray, width_m: float) -> np.ndarray:
    """A strip of ``width_m`` around a polyline (a lane's shape), as a closed polygon."""
    p = np.asarray(points, float)
    d = np.gradient(p, axis=0)
    n = np.column_stack([-d[:, 1], d[:, 0]])
    n /= np.maximum(np.hypot(n[:, 0], n[:, 1]), 1e-12)[:, None]
    half = width_m / 2.0
    return np.vstack([p + half * n, (p - half * n)[::-1]])


@dataclass
class DrivableArea:
    """The union of lane strips and junction shapes, rasterised once (``resolution_m`` cells).

    A point lookup is one array index, so the host's footprint test costs ~1 us per step.
    """

    mask: np.ndarray  # (ny, nx) bool, True = asphalt
    x0_m: float
    y0_m: float
    resolution_m: float

    @classmethod
    def from_polygons(cls, polygons: list[np.ndarray], resolution_m: float = 0.2, margin_m: float = 5.0) -> "DrivableArea":
        allp = np.vstack(polygons)
        x0, y0 = allp.min(axis=0) - margin_m
        x1, y1 = allp.max(axis=0) + margin_m
        nx = int(math.ceil((x1 - x0) / resolution_m))
        ny = int(math.ceil((y1 - y0) / resolution_m))
        mask = np.zeros((ny, nx), dtype=bool)
        for poly in polygons:
            (px0, py0), (px1, py1) = poly.min(axis=0), poly.max(axis=0)
            i0, i1 = max(int((px0 - x0) / resolution_m), 0), min(int((px1 - x0) / resolution_m) + 1, nx)
            j0, j1 = max(int((py0 - y0) / resolution_m), 0), min(int((py1 - y0) / resolution_m) + 1, ny)
            gx = x0 + (np.arange(i0, i1) + 0.5) * resolution_m
            gy = y0 + (np.arange(j0, j1) + 0.5) * resolution_m
            xx, yy = np.meshgrid(gx, gy)
            inside = _MplPath(poly).contains_points(np.column_stack([xx.ravel(), yy.ravel()]), radius=1e-9)
            mask[j0:j1, i0:i1] |= inside.reshape(xx.shape)
        return cls(mask, float(x0), float(y0), resolution_m)

    def __post_init__(self) -> None:
        # the mask as bytes, row-major: a point lookup indexes a bytes object instead of a NumPy array (~4x
        # cheaper; the host's footprint takes 5 a step). The mask is fixed once the area is built.
        self._ny, self._nx = self.mask.shape
        self._cells = np.ascontiguousarray(self.mask, dtype=bool).tobytes()

    def contains(self, x_m: float, y_m: float) -> bool:
        i = int((x_m - self.x0_m) / self.resolution_m)
        j = int((y_m - self.y0_m) / self.resolution_m)
        if i < 0 or j < 0 or j >= self._ny or i >= self._nx:
            return False
        return self._cells[j * self._nx + i] != 0

    def footprint_on_road(self, cx: float, cy: float, yaw: float, half_length: float, half_width: float) -> bool:
        """True if the box's four corners and its centre all lie on asphalt."""
        c, s = math.cos(yaw), math.sin(yaw)
        fx, fy, lx, ly = c * half_length, s * half_length, -s * half_width, c * half_width
        x0, y0, res, nx, ny, cells = self.x0_m, self.y0_m, self.resolution_m, self._nx, self._ny, self._cells
        for x, y in ((cx, cy), (cx + fx + lx, cy + fy + ly), (cx + fx - lx, cy + fy - ly), (cx - fx - lx, cy - fy - ly),
                     (cx - fx + lx, cy - fy + ly)):  # contains(x, y), inline: 5 lookups a step
            i, j = int((x - x0) / res), int((y - y0) / res)
            if i < 0 or j < 0 or j >= ny or i >= nx or not cells[j * nx + i]:
                return False
        return True
