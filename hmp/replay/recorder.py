"""Recording episodes while they run: :class:`EpisodeRecorder` (for the experiment runner) and the
:class:`RecordEpisode` gymnasium wrapper (one file per episode).

Recording is cheap: each step appends a few tuples to Python lists; arrays are built once in
:meth:`EpisodeRecorder.finish`. Nothing here imports torch or talks to SUMO.

Typical use in a runner::

    rec = EpisodeRecorder()
    obs, info = env.reset(seed=seed)
    rec.start(env, seed, method="hrl")
    while True:
        obs, r, term, trunc, info = env.step(a)
        rec.record(env, a, r, info, mp_id=current_mp, terminated=term, truncated=trunc)  # mp_id=None: flat
        if term or trunc:
            break
    rec.finish().save(run_dir / "episodes" / f"ep{epoch:05d}.npz")
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hmp.paths import repo_relative

from .episode import POSE_FIELDS, EpisodeRecord, _json_roundtrip, file_sha256
from .fcd import write_fcd

_SHA_CACHE: dict[tuple[str, int, int], str] = {}


def _net_sha256(path: str) -> str:
    """sha256 of the network file, cached per (path, mtime, size): hashing once per process is enough."""
    try:
        st = os.stat(path)
    except OSError:
        return ""
    key = (os.path.abspath(path), st.st_mtime_ns, st.st_size)
    if key not in _SHA_CACHE:
        _SHA_CACHE[key] = file_sha256(path)
    return _SHA_CACHE[key]


def _scalar(v: Any) -> Any:
    """An info value as a plain scalar, or ``None`` if it is not one (lists, dicts, arrays are skipped)."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v)
    if isinstance(v, str):
        return v
    if v is None:
        return ""
    if isinstance(v, np.ndarray) and v.size == 1:
        return _scalar(v.reshape(()).item())
    return None


def _column(values: list[Any]) -> np.ndarray:
    """One info column: bool, int64, float64 or unicode, by what was seen (missing: False/-1/NaN/'')."""
    seen = [v for v in values if v is not _MISSING]
    if seen and all(isinstance(v, bool) for v in seen):
        return np.array([bool(v) if v is not _MISSING else False for v in values], dtype=bool)
    if seen and all(isinstance(v, int) and not isinstance(v, bool) for v in seen):
        return np.array([v if v is not _MISSING else -1 for v in values], dtype=np.int64)
    if seen and all(isinstance(v, (int, float)) for v in seen):
        return np.array([float(v) if v is not _MISSING else math.nan for v in values], dtype=np.float64)
    return np.array(["" if v is _MISSING else str(v) for v in values], dtype=str)


_MISSING = object()
_PLAIN = {bool, int, float, str}  # stored as they are (the common case: no conversion per step)


class EpisodeRecorder:
    """Collects one episode at a time: ``start`` after ``reset``, ``record`` after each ``step``, ``finish``."""

    def __init__(self) -> None:
        self._active = False

    @property
    def active(self) -> bool:
        return self._active

    @property
    def n_steps(self) -> int:
        return len(self._rewards) if self._active else 0

    def start(self, env: gym.Env, seed: int | None, method: str = "", **extra: Any) -> None:
        """Begin an episode; call right after ``env.reset(seed=seed)`` (captures frame 0)."""
        u = env.unwrapped
        sc = u.scenario
        self._meta = {"scenario_file": repo_relative(sc.file), "net_file": repo_relative(sc.net_file),
                      "sumocfg": repo_relative(sc.sumocfg),
                      "net_sha256": _net_sha256(str(sc.net_file)), "seed": None if seed is None else int(seed),
                      "method": str(method or ""),
                      "step_length_s": float(getattr(getattr(getattr(u, "config", None), "bridge", None),
                                                     "step_length_s", 0.1)),
                      "episode_spec": _json_roundtrip(getattr(u, "episode_spec", {}) or {}), "extra": _json_roundtrip(extra)}
        geom = getattr(getattr(getattr(u, "config", None), "bridge", None), "geometry", None)
        if geom is not None:
            self._meta.update(vehicle_length_m=float(geom.length_m), vehicle_width_m=float(geom.width_m))
        self._vids: list[str] = []
        self._roles: list[str] = []
        self._col: dict[str, int] = {}
        self._frames: list[dict[int, tuple]] = []
        self._actions: list[tuple[float, ...]] = []
        self._rewards: list[float] = []
        self._mp: list[Any] = []
        self._info: list[dict[str, Any]] = []
        self._active = True
        self._add_frame(u.vehicle_poses())

    def _add_frame(self, poses: list[dict[str, Any]]) -> None:
        frame: dict[int, tuple] = {}
        for p in poses:
            vid = p["vid"]
            j = self._col.get(vid)
            if j is None:
                j = self._col[vid] = len(self._vids)
                self._vids.append(vid)
                self._roles.append(str(p.get("role", "")))
            frame[j] = (p["x_m"], p["y_m"], p["yaw_rad"], p["v_mps"], p["front_x_m"], p["front_y_m"], p["angle_deg"])
        self._frames.append(frame)

    def record(self, env: gym.Env, action: Any, reward: float, info: dict[str, Any], mp_id: int | str | None = None,
               terminated: bool | None = None, truncated: bool | None = None) -> None:
        """Append one step (call after ``env.step``): every vehicle's pose, the action, reward, MP and info
        (plus ``terminated``/``truncated`` as info columns when given)."""
        if not self._active:
            raise RuntimeError("EpisodeRecorder.record() before start()")
        self._add_frame(env.unwrapped.vehicle_poses())
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        self._actions.append(tuple(a.tolist()))
        self._rewards.append(float(reward))
        self._mp.append(mp_id)
        row = {k: (v if type(v) in _PLAIN else _scalar(v)) for k, v in info.items()}
        row = {k: v for k, v in row.items() if v is not None} if None in row.values() else row
        if terminated is not None:
            row["terminated"] = bool(terminated)
        if truncated is not None:
            row["truncated"] = bool(truncated)
        self._info.append(row)

    def finish(self) -> EpisodeRecord:
        """Build the :class:`EpisodeRecord` (arrays) and reset the recorder."""
        if not self._active:
            raise RuntimeError("EpisodeRecorder.finish() before start()")
        n_v, n_f, n = len(self._vids), len(self._frames), len(self._rewards)
        poses = np.full((n_f, n_v, len(POSE_FIELDS)), np.nan, dtype=np.float64)
        for k, frame in enumerate(self._frames):
            for j, p in frame.items():
                poses[k, j] = p
        a_dim = max((len(a) for a in self._actions), default=1)
        actions = np.full((n, a_dim), np.nan, dtype=np.float64)
        for k, a in enumerate(self._actions):
            actions[k, :len(a)] = a
        keys: list[str] = []
        for d in self._info:
            keys.extend(k for k in d if k not in keys)
        info = {k: _column([d.get(k, _MISSING) for d in self._info]) for k in keys}
        rec = EpisodeRecord(vehicle_ids=list(self._vids), vehicle_roles=list(self._roles), poses=poses,
                            actions=actions, rewards=np.array(self._rewards, dtype=np.float64),
                            mp=_mp_column(self._mp), info=info, **self._meta)
        self._active = False
        return rec


def _mp_column(ids: list[Any]) -> np.ndarray:
    if all(i is None or (isinstance(i, (int, np.integer)) and not isinstance(i, bool)) for i in ids):
        return np.array([-1 if i is None else int(i) for i in ids], dtype=np.int64)
    return np.array(["" if i is None else str(i) for i in ids], dtype=str)




class RecordEpisode(gym.Wrapper):
    """Writes every episode to ``directory`` as ``<method or 'episode'>-<n:05d>[-seed<seed>].npz`` (and the
    SUMO FCD XML beside it when ``fcd=True``). The MP id is taken from ``info['mp_id']`` if the wrapped
    env reports one. An episode cut short by a new ``reset`` or ``close`` is saved too."""

    def __init__(self, env: gym.Env, directory: str | os.PathLike, method: str = "", fcd: bool = False) -> None:
        super().__init__(env)
        self.directory = Path(directory)
        self.method = method
        self.fcd = fcd
        self.recorder = EpisodeRecorder()
        self.episode_index = 0
        self.saved: list[Path] = []
        self._seed: int | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        self._save()
        obs, info = self.env.reset(seed=seed, options=options)
        self._seed = seed
        self.recorder.start(self.env, seed, self.method)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self.recorder.active:
            self.recorder.record(self.env, action, reward, info, info.get("mp_id"), terminated, truncated)
            if terminated or truncated:
                self._save()
        return obs, reward, terminated, truncated, info

    def _save(self) -> None:
        if not self.recorder.active:
            return
        if self.recorder.n_steps == 0:
            self.recorder.finish()
            return
        rec = self.recorder.finish()
        name = f"{self.method or 'episode'}-{self.episode_index:05d}" + ("" if self._seed is None else f"-seed{self._seed}")
        path = rec.save(self.directory / f"{name}.npz")
        if self.fcd:
            write_fcd(rec, path.with_suffix(".fcd.xml"))
        self.saved.append(path)
        self.episode_index += 1

    def close(self):
        self._save()
        return super().close()


__all__ = ["EpisodeRecorder", "RecordEpisode"]
