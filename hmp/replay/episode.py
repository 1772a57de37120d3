"""One recorded episode, in one self-contained file (DESIGN §7).

File format (``.npz``, version 1)
---------------------------------
A NumPy ``.npz`` archive (a zip of ``.npy`` arrays, written with ``numpy.savez_compressed``, read with
``allow_pickle=False``: no Python objects are ever unpickled). It holds:

``meta``
    a 0-d unicode array with one JSON object: ``format`` (``"hmp-episode"``), ``version`` (1),
    ``scenario_file``, ``net_file``, ``sumocfg`` (POSIX paths relative to the repository root, e.g.
    ``sumo_net/intersection.sumocfg``, or absolute for a file outside it: :mod:`hmp.paths`), ``net_sha256`` (of
    the network file when recorded, so a replay can warn if it changed), ``seed`` (the ``reset`` seed, or
    null), ``method`` (e.g. ``"hrl"``, ``"ddpg"``), ``step_length_s``, ``episode_spec`` (what the env drew
    at reset: SUMO seed, per subtask present/moved/start_m/speed_mps), ``vehicle_ids`` and
    ``vehicle_roles`` (``"host"``, the subtask name, or ``"background"`` for SUMO's own traffic, one per
    vehicle column; a background vehicle is NaN in the frames before it entered and after it left), ``vehicle_length_m`` and
    ``vehicle_width_m`` (the footprint every vehicle had, 4.5 m x 1.8 m by default), ``pose_fields``,
    ``info_keys`` and free-form ``extra`` metadata.
``poses``
    float64 ``(n_frames, n_vehicles, 7)``; the fields are :data:`POSE_FIELDS`: body centre ``x_m, y_m,
    yaw_rad`` (math convention), ``v_mps``, and the exact SUMO pose the bridge sent with ``moveToXY``:
    front bumper ``front_x_m, front_y_m`` and ``angle_deg`` (navigational degrees). Frame 0 is the state
    after ``reset``; frame ``k`` the state after step ``k``, so ``n_frames = n_steps + 1``. A vehicle that
    is not in the simulation in a frame has NaN there.
``actions``
    float64 ``(n_steps, action_dim)``: the host's action as given to ``step`` (before clipping).
``rewards``
    float64 ``(n_steps,)``.
``mp``
    ``(n_steps,)`` the motion primitive in use at each step: int64 with ``-1`` for "none", or unicode with
    ``""`` for "none" when the ids are strings. A non-hierarchical method has all ``-1``.
``info__<key>``
    ``(n_steps,)`` one per scalar ``info`` key of ``step`` (reward terms, collision, goal, per-subtask
    present/moved/passed, progress, speed, ...; plus ``terminated`` and ``truncated`` when the recorder
    was given them): bool, int64, float64 or unicode. Missing values: False, -1, NaN or ''.

Writes are atomic (a temporary file in the same folder, then ``os.replace``). :meth:`EpisodeRecord.load`
raises :class:`EpisodeFileError` with a one-line message for a missing, truncated, corrupt or foreign file
or a version it does not know.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hmp.config import json_default
from hmp.files import atomic_savez
from hmp.paths import resolve_stored

FORMAT = "hmp-episode"
VERSION = 1
POSE_FIELDS = ("x_m", "y_m", "yaw_rad", "v_mps", "front_x_m", "front_y_m", "angle_deg")
_INFO_PREFIX = "info__"


class EpisodeFileError(ValueError):
    """An episode file that cannot be read; the message names the file and says why."""


def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _arrays_equal(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype.kind != b.dtype.kind:
        return False
    if a.dtype.kind == "f":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


@dataclass(eq=False)
class EpisodeRecord:
    """A recorded episode. Arrays as described in the module docstring; ``==`` compares every field."""

    scenario_file: str
    net_file: str
    sumocfg: str
    net_sha256: str
    seed: int | None
    method: str
    step_length_s: float
    episode_spec: dict[str, Any]
    vehicle_ids: list[str]
    vehicle_roles: list[str]
    poses: np.ndarray  # (n_frames, n_vehicles, len(POSE_FIELDS)) float64
    actions: np.ndarray  # (n_steps, action_dim) float64
    rewards: np.ndarray  # (n_steps,) float64
    mp: np.ndarray  # (n_steps,) int64 (-1 = none) or unicode ('' = none)
    info: dict[str, np.ndarray] = field(default_factory=dict)  # key -> (n_steps,)
    extra: dict[str, Any] = field(default_factory=dict)
    vehicle_length_m: float = 4.5  # every vehicle's footprint as the env had it (hmp.sumo VehicleGeometry)
    vehicle_width_m: float = 1.8

    # --- derived -------------------------------------------------------------------------------------
    @property
    def n_steps(self) -> int:
        return int(self.rewards.shape[0])

    @property
    def n_frames(self) -> int:
        return int(self.poses.shape[0])

    def pose(self, vid: str, fields: str | tuple[str, ...] = POSE_FIELDS) -> np.ndarray:
        """One vehicle's pose over the frames: ``(n_frames,)`` for one field name, else ``(n_frames, k)``."""
        j = self.vehicle_ids.index(vid)
        if isinstance(fields, str):
            return self.poses[:, j, POSE_FIELDS.index(fields)]
        return self.poses[:, j, [POSE_FIELDS.index(f) for f in fields]]

    def front_xy(self, vid: str) -> np.ndarray:
        """``(n_frames, 2)``: the SUMO position (front bumper) of ``vid``, as sent with ``moveToXY``."""
        return self.pose(vid, ("front_x_m", "front_y_m"))

    @property
    def hierarchical(self) -> bool:
        return bool(np.any(self.mp != (-1 if self.mp.dtype.kind in "iu" else "")))

    def outcome(self) -> str:
        """``goal``, ``collision``, ``time-out`` or ``unfinished`` (from the last step's info flags; without
        ``truncated`` flags an episode with neither goal nor collision reads ``no goal/collision``)."""
        last = lambda k: self.n_steps > 0 and k in self.info and bool(self.info[k][-1])  # noqa: E731
        if last("goal"):
            return "goal"
        if last("collision"):
            return "collision"
        if "truncated" in self.info:
            return "time-out" if last("truncated") else "unfinished"
        return "no goal/collision"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, EpisodeRecord):
            return NotImplemented
        scalars = ("scenario_file", "net_file", "sumocfg", "net_sha256", "seed", "method", "vehicle_ids",
                   "vehicle_roles")
        if any(getattr(self, k) != getattr(other, k) for k in scalars):
            return False
        if (float(self.step_length_s), float(self.vehicle_length_m), float(self.vehicle_width_m)) != \
                (float(other.step_length_s), float(other.vehicle_length_m), float(other.vehicle_width_m)):
            return False
        if _json_roundtrip(self.episode_spec) != _json_roundtrip(other.episode_spec):
            return False
        if _json_roundtrip(self.extra) != _json_roundtrip(other.extra):
            return False
        if not all(_arrays_equal(getattr(self, k), getattr(other, k)) for k in ("poses", "actions", "rewards", "mp")):
            return False
        if set(self.info) != set(other.info):
            return False
        return all(_arrays_equal(self.info[k], other.info[k]) for k in self.info)

    # --- checks --------------------------------------------------------------------------------------
    def validate(self) -> None:
        """Raise ``ValueError`` if the arrays do not fit together."""
        n_v = len(self.vehicle_ids)
        if len(self.vehicle_roles) != n_v:
            raise ValueError(f"{len(self.vehicle_roles)} vehicle roles for {n_v} vehicles")
        if self.poses.ndim != 3 or self.poses.shape[1:] != (n_v, len(POSE_FIELDS)):
            raise ValueError(f"poses has shape {self.poses.shape}, expected (n_frames, {n_v}, {len(POSE_FIELDS)})")
        n = self.rewards.shape[0]
        if self.rewards.ndim != 1:
            raise ValueError(f"rewards has shape {self.rewards.shape}, expected (n_steps,)")
        if self.poses.shape[0] != n + 1:
            raise ValueError(f"{self.poses.shape[0]} pose frames for {n} steps (expected n_steps + 1)")
        if self.actions.ndim != 2 or self.actions.shape[0] != n:
            raise ValueError(f"actions has shape {self.actions.shape}, expected ({n}, action_dim)")
        if self.mp.shape != (n,) or self.mp.dtype.kind not in "iuU":
            raise ValueError(f"mp has shape {self.mp.shape} and dtype {self.mp.dtype}, expected ({n},) int or str")
        for k, v in self.info.items():
            if v.shape != (n,):
                raise ValueError(f"info[{k!r}] has shape {v.shape}, expected ({n},)")

    # --- file ----------------------------------------------------------------------------------------
    def _meta(self) -> dict[str, Any]:
        return {"format": FORMAT, "version": VERSION, "scenario_file": self.scenario_file, "net_file": self.net_file,
                "sumocfg": self.sumocfg, "net_sha256": self.net_sha256, "seed": self.seed, "method": self.method,
                "step_length_s": float(self.step_length_s), "episode_spec": self.episode_spec,
                "vehicle_ids": list(self.vehicle_ids), "vehicle_roles": list(self.vehicle_roles),
                "vehicle_length_m": float(self.vehicle_length_m), "vehicle_width_m": float(self.vehicle_width_m),
                "pose_fields": list(POSE_FIELDS), "info_keys": list(self.info), "extra": self.extra}

    def save(self, path: str | os.PathLike) -> Path:
        """Write the episode to ``path`` atomically (temporary file in the same folder + ``os.replace``)."""
        self.validate()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {"meta": np.array(json.dumps(self._meta(), default=json_default)),
                  "poses": np.asarray(self.poses, dtype=np.float64),
                  "actions": np.asarray(self.actions, dtype=np.float64),
                  "rewards": np.asarray(self.rewards, dtype=np.float64),
                  "mp": np.asarray(self.mp)}
        for k, v in self.info.items():
            arrays[_INFO_PREFIX + k] = np.asarray(v)
        atomic_savez(path, arrays, compressed=True)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> "EpisodeRecord":
        """Read an episode file; :class:`EpisodeFileError` (one line) if it is missing or unusable."""
        path = Path(path)
        if not path.exists():
            raise EpisodeFileError(f"{path}: episode file not found")
        if not path.is_file():
            raise EpisodeFileError(f"{path}: not a file")
        try:
            z = np.load(path, allow_pickle=False)
        except Exception as exc:  # not a zip/npy at all, or unreadable
            raise EpisodeFileError(f"{path}: not an hmp episode file or corrupt ({_why(exc)})") from None
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise EpisodeFileError(f"{path}: not an hmp episode file (expected an .npz archive)")
        try:
            with z:
                arrays = {k: z[k] for k in z.files}
        except Exception as exc:  # bad CRC, truncated member, zlib error, bad .npy header, ...
            raise EpisodeFileError(f"{path}: corrupt or truncated episode file ({_why(exc)})") from None
        if "meta" not in arrays:
            raise EpisodeFileError(f"{path}: not an hmp episode file (no 'meta' entry)")
        try:
            meta = json.loads(str(arrays["meta"][()]))
        except (ValueError, TypeError, IndexError) as exc:
            raise EpisodeFileError(f"{path}: corrupt episode metadata ({exc})") from None
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            raise EpisodeFileError(f"{path}: not an hmp episode file (format {meta.get('format') if isinstance(meta, dict) else None!r})")
        if meta.get("version") != VERSION:
            raise EpisodeFileError(f"{path}: episode file version {meta.get('version')!r} is not supported "
                                   f"(this hmp reads version {VERSION})")
        if tuple(meta.get("pose_fields", ())) != POSE_FIELDS:
            raise EpisodeFileError(f"{path}: unexpected pose fields {meta.get('pose_fields')!r}")
        missing = [k for k in ("poses", "actions", "rewards", "mp") if k not in arrays]
        missing += [_INFO_PREFIX + k for k in meta.get("info_keys", []) if _INFO_PREFIX + k not in arrays]
        if missing:
            raise EpisodeFileError(f"{path}: truncated episode file (missing {', '.join(missing)})")
        try:
            rec = cls(scenario_file=str(meta["scenario_file"]), net_file=str(meta["net_file"]),
                      sumocfg=str(meta["sumocfg"]), net_sha256=str(meta["net_sha256"]),
                      seed=None if meta["seed"] is None else int(meta["seed"]), method=str(meta["method"]),
                      step_length_s=float(meta["step_length_s"]), episode_spec=dict(meta["episode_spec"]),
                      vehicle_ids=[str(v) for v in meta["vehicle_ids"]],
                      vehicle_roles=[str(v) for v in meta["vehicle_roles"]],
                      poses=arrays["poses"], actions=arrays["actions"], rewards=arrays["rewards"], mp=arrays["mp"],
                      info={k: arrays[_INFO_PREFIX + k] for k in meta.get("info_keys", [])},
                      extra=dict(meta.get("extra") or {}),
                      vehicle_length_m=float(meta.get("vehicle_length_m", 4.5)),
                      vehicle_width_m=float(meta.get("vehicle_width_m", 1.8)))
            rec.validate()
        except (KeyError, TypeError, ValueError) as exc:
            raise EpisodeFileError(f"{path}: inconsistent episode file ({exc})") from None
        return rec

    def resolve(self, stored: str, episode_path: str | os.PathLike | None = None) -> Path:
        """The file one of the stored paths (``net_file``, ``sumocfg``, ``scenario_file``) names on this
        machine (:func:`hmp.paths.resolve_stored`; a relative path not in the repository is also looked
        for beside the episode file ``episode_path``)."""
        return resolve_stored(stored, *(() if episode_path is None else (Path(episode_path).parent,)))

    def check_network(self) -> str | None:
        """A one-line warning if the network file is gone or changed since recording, else ``None``."""
        p = self.resolve(self.net_file)
        if not p.is_file():
            return f"network file {self.net_file} not found"
        if self.net_sha256 and file_sha256(p) != self.net_sha256:
            return f"network file {self.net_file} changed since this episode was recorded (sha256 differs)"
        return None


def _why(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _json_roundtrip(o: Any) -> Any:
    return json.loads(json.dumps(o, default=json_default))


__all__ = ["EpisodeFileError", "EpisodeRecord", "FORMAT", "POSE_FIELDS", "VERSION", "file_sha256"]
