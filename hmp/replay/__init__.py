"""hmp.replay: recorded episodes (one self-contained ``.npz`` each), SUMO FCD XML export, and offline
playback in sumo-gui through TraCI (DESIGN §7). Imports neither torch nor libsumo; traci and sumolib are
imported only when a replay or an FCD export runs, and the names below load on first use (so that
``hmp --help`` stays fast). The ``hmp replay`` command is :mod:`hmp.cli.replay_command`.

* :mod:`hmp.replay.episode`  -- :class:`EpisodeRecord` and the file format (documented there).
* :mod:`hmp.replay.recorder` -- :class:`EpisodeRecorder` (runner) and :class:`RecordEpisode` (gym wrapper).
* :mod:`hmp.replay.run_episodes` -- where a run keeps its evaluation episodes (:func:`eval_episode_files`).
* :mod:`hmp.replay.fcd`      -- :func:`write_fcd`.
* :mod:`hmp.replay.player`   -- :func:`replay` (sumo-gui, optional headless screenshots under Xvfb).
"""

from __future__ import annotations

import importlib

_EXPORTS = {"POSE_FIELDS": "episode", "EpisodeFileError": "episode", "EpisodeRecord": "episode",
            "EpisodeRecorder": "recorder", "RecordEpisode": "recorder", "write_fcd": "fcd",
            "ReplayError": "player", "ReplayResult": "player", "replay": "player", "replay_positions": "player"}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
