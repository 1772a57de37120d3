"""The exceptions that mean bad input, in a module that imports nothing (issue 43): a command catches them
without importing libsumo, torch or SciPy. Each is also exported where it is raised (``hmp.sumo``, ``hmp.env``,
``hmp.baselines``, ``hmp.analysis.table``), under the same name; both names are one class."""

from __future__ import annotations

__all__ = ["CheckpointError", "NetworkError", "NoRunsError", "ScenarioError", "SumoError"]


class SumoError(RuntimeError):
    """SUMO refused a command or could not start; the message says which and why."""


class NetworkError(ValueError):
    """A network file that is missing or unreadable, or a lane/connection it does not have."""


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names the file and the field."""


class NoRunsError(FileNotFoundError):
    """No (finished) run directory where a table or a command looked for one."""


class CheckpointError(RuntimeError):
    """A checkpoint that is missing, truncated, not what it claims to be, or holds pickled objects."""
