"""Export a recorded episode as SUMO FCD XML (the format of ``sumo --fcd-output``), readable by SUMO's
own tools (``sumolib.output.parse``, ``traceExporter.py``, ``plotXMLAttributes.py``, ...).

One ``<timestep time="t">`` per recorded frame (frame 0 = after reset, at ``t = 0``); one ``<vehicle>`` per
vehicle in that frame with ``id``, ``x``/``y`` (the SUMO position: the front bumper, exactly what the
bridge sent with ``moveToXY``), ``angle`` (navigational degrees in [0, 360)), ``type`` (the vehicle's role:
``host``, the subtask name or ``background``), ``speed`` (m/s), ``pos`` and ``lane`` (the nearest lane of the network, by
distance of the front bumper to the lane centre line, internal junction lanes included; empty if the
network file is not available) and ``slope`` (0: the network is flat).
"""

from __future__ import annotations

import math
import os
from functools import lru_cache
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .episode import POSE_FIELDS, EpisodeRecord

_FX, _FY, _ANG, _V = (POSE_FIELDS.index(k) for k in ("front_x_m", "front_y_m", "angle_deg", "v_mps"))


@lru_cache(maxsize=4)
def _lane_segments(net_file: str, mtime_ns: int):
    """All lane centre-line segments of a network: ids, segment starts/ends and arclength offsets."""
    import sumolib

    net = sumolib.net.readNet(net_file, withInternal=True)
    ids, a, b, s0 = [], [], [], []
    for edge in net.getEdges(withInternal=True):
        for lane in edge.getLanes():
            shape = np.asarray(lane.getShape(), dtype=np.float64)[:, :2]
            if len(shape) < 2:
                continue
            seg = np.diff(shape, axis=0)
            cum = np.concatenate([[0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))[:-1]])
            ids.extend([lane.getID()] * len(seg))
            a.append(shape[:-1])
            b.append(shape[1:])
            s0.append(cum)
    return np.array(ids), np.concatenate(a), np.concatenate(b), np.concatenate(s0)


def match_lanes(net_file: str | os.PathLike, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest lane id and lane position (m) for each point of ``xy`` ``(n, 2)``."""
    ids, a, b, s0 = _lane_segments(str(net_file), os.stat(net_file).st_mtime_ns)
    d = b - a
    len2 = np.maximum((d * d).sum(1), 1e-12)
    lanes = np.empty(len(xy), dtype=object)
    pos = np.empty(len(xy), dtype=np.float64)
    for i0 in range(0, len(xy), 512):  # chunks keep the (points x segments) matrices small
        p = xy[i0:i0 + 512, None, :]
        t = np.clip(((p - a) * d).sum(2) / len2, 0.0, 1.0)
        q = a + t[..., None] * d
        dist2 = ((p - q) ** 2).sum(2)
        k = dist2.argmin(1)
        rows = np.arange(len(k))
        lanes[i0:i0 + len(k)] = ids[k]
        pos[i0:i0 + len(k)] = s0[k] + t[rows, k] * np.sqrt(len2[k])
    return lanes, pos


def write_fcd(record: EpisodeRecord, path: str | os.PathLike, net_file: str | os.PathLike | None = None) -> Path:
    """Write ``record`` as FCD XML to ``path`` (atomically); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    poses = record.poses
    n_f, n_v = poses.shape[:2]
    net = Path(net_file) if net_file else record.resolve(record.net_file)
    lanes = np.full((n_f, n_v), "", dtype=object)
    lpos = np.zeros((n_f, n_v))
    ok = ~np.isnan(poses[:, :, _FX])
    if net.is_file() and ok.any():
        lanes[ok], lpos[ok] = match_lanes(net, poses[:, :, [_FX, _FY]][ok])
    dt = record.step_length_s
    roles = [quoteattr(r or "DEFAULT_VEHTYPE") for r in record.vehicle_roles]
    ids = [quoteattr(v) for v in record.vehicle_ids]
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f"<!-- hmp episode: method={record.method!r} seed={record.seed} scenario={record.scenario_file} -->",
           '<fcd-export xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" '
           'xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/fcd_file.xsd">']
    for k in range(n_f):
        out.append(f'    <timestep time="{k * dt:.2f}">')
        for j in range(n_v):
            if not ok[k, j]:
                continue
            x, y, ang, v = poses[k, j, _FX], poses[k, j, _FY], poses[k, j, _ANG], poses[k, j, _V]
            ang = math.fmod(ang, 360.0)
            ang = ang + 360.0 if ang < 0 else ang
            out.append(f'        <vehicle id={ids[j]} x="{x:.4f}" y="{y:.4f}" angle="{ang:.4f}" type={roles[j]} '
                       f'speed="{v:.4f}" pos="{lpos[k, j]:.4f}" lane={quoteattr(str(lanes[k, j]))} slope="0.00"/>')
        out.append("    </timestep>")
    out.append("</fcd-export>\n")
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text("\n".join(out), encoding="utf-8")
    os.replace(tmp, path)
    return path


__all__ = ["match_lanes", "write_fcd"]
