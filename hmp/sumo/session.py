"""The libsumo session: start, reload, close; one per process (DESIGN §3).

libsumo runs one simulation per process and a second ``start`` silently replaces the first, so a
class-level guard refuses a second live session. Reset is ``simulation.load`` (~6 ms) with a fresh seed
(and, with background traffic, its route file: ``route_file``, read at the next start or reload).
A reload while a ``moveToXY`` is pending segfaults SUMO 1.28, so the session remembers pending moves and
steps once before reloading.
"""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar, Sequence

import libsumo


class SumoError(RuntimeError):
    """SUMO refused a command or could not start; the message says which and why."""


class SumoSession:
    _live: ClassVar["SumoSession | None"] = None

    def __init__(self, config_file: str | Path, step_length_s: float = 0.1, extra_args: Sequence[str] = ()) -> None:
        self.config_file = Path(config_file)
        if not self.config_file.is_file():
            raise SumoError(f"{self.config_file}: SUMO configuration not found")
        self.step_length_s = step_length_s
        self.extra_args = list(extra_args)
        self.move_pending = False
        self._running = False
        self.route_file: Path | None = None  # background traffic (hmp.sumo.background); None: none

    def _args(self, seed: int) -> list[str]:
        routes = [] if self.route_file is None else ["--route-files", str(self.route_file)]
        return ["-c", str(self.config_file), "--seed", str(int(seed)), "--step-length", repr(self.step_length_s),
                "--collision.mingap-factor", "0", *routes, *self.extra_args]

    @property
    def running(self) -> bool:
        return self._running

    def start(self, seed: int = 0) -> None:
        """Start SUMO (idempotent: a running session is reloaded with the new seed instead)."""
        if self._running:
            self.reload(seed)
            return
        live = SumoSession._live
        if live is not None and live is not self and live._running:
            raise SumoError("a libsumo simulation is already running in this process (libsumo allows one); "
                            "close the other environment first or use a separate process")
        try:
            libsumo.start(["sumo", *self._args(seed)])
        except libsumo.TraCIException as exc:
            raise SumoError(f"SUMO could not start with {self.config_file}: {exc}") from None
        SumoSession._live = self
        self._running = True
        self.move_pending = False

    def reload(self, seed: int) -> None:
        if not self._running:
            self.start(seed)
            return
        if self.move_pending:  # SUMO 1.28 crashes on load with a pending moveToXY
            libsumo.simulationStep()
            self.move_pending = False
        try:
            libsumo.simulation.load(self._args(seed))
        except libsumo.TraCIException as exc:
            raise SumoError(f"SUMO could not reload {self.config_file}: {exc}") from None

    def close(self) -> None:
        """Close SUMO (idempotent)."""
        if not self._running:
            return
        if self.move_pending:
            libsumo.simulationStep()
            self.move_pending = False
        libsumo.close()
        self._running = False
        if SumoSession._live is self:
            SumoSession._live = None
