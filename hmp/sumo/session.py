"""The SUMO session: start, reload, close, through libsumo or TraCI (DESIGN §3; :mod:`hmp.sumo.backend`).

``sim`` is the API the bridge calls while the session runs: the libsumo module, or the TraCI connection
of this session's own SUMO process; the two take the same commands. libsumo runs one simulation per
process and a second ``start`` silently replaces the first, so a class-level guard keeps track of the
session that holds it; a session asked for libsumo while another one holds it takes TraCI instead, with
a one-time warning that names the cost. Reset is ``simulation.load`` (~6 ms under libsumo) with a fresh
seed (and, with background traffic, its route file: ``route_file``, read at the next start or reload).
A reload while a ``moveToXY`` is pending segfaults SUMO 1.28, so the session remembers pending moves and
steps once before reloading.
"""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar, Sequence

import libsumo

from hmp.input_errors import SumoError

from .backend import DEFAULT_BACKEND, TRACI_ERRORS, TraciLink, TraciStartError, check_backend, warn_fallback


class SumoSession:
    _live: ClassVar["SumoSession | None"] = None  # the session holding this process's libsumo

    def __init__(self, config_file: str | Path, step_length_s: float = 0.1, extra_args: Sequence[str] = (),
                 backend: str = DEFAULT_BACKEND) -> None:
        self.config_file = Path(config_file)
        if not self.config_file.is_file():
            raise SumoError(f"{self.config_file}: SUMO configuration not found")
        self.step_length_s = step_length_s
        self.extra_args = list(extra_args)
        self.backend = check_backend(backend)  # asked for; ``active_backend``: what runs
        self.move_pending = False
        self._running = False
        self.route_file: Path | None = None  # background traffic (hmp.sumo.background_traffic); None: none
        self.sim = None  # while running: libsumo, or this session's TraCI connection
        self.errors: tuple[type[BaseException], ...] = (libsumo.TraCIException,)  # what ``sim`` raises
        self._link: TraciLink | None = None

    def _args(self, seed: int) -> list[str]:
        routes = [] if self.route_file is None else ["--route-files", str(self.route_file)]
        return ["-c", str(self.config_file), "--seed", str(int(seed)), "--step-length", repr(self.step_length_s),
                "--collision.mingap-factor", "0", *routes, *self.extra_args]

    @property
    def running(self) -> bool:
        return self._running

    @property
    def active_backend(self) -> str | None:
        """``"libsumo"`` or ``"traci"`` while running, else None."""
        if not self._running:
            return None
        return "traci" if self._link is not None else "libsumo"

    @property
    def sumo_pid(self) -> int | None:
        """The SUMO process of a TraCI session (None under libsumo or when closed)."""
        return None if self._link is None else self._link.pid

    def start(self, seed: int = 0) -> None:
        """Start SUMO (idempotent: a running session is reloaded with the new seed instead)."""
        if self._running:
            self.reload(seed)
            return
        live = SumoSession._live
        if self.backend == "libsumo" and (live is None or live is self or not live._running):
            try:
                libsumo.start(["sumo", *self._args(seed)])
            except libsumo.TraCIException as exc:
                raise SumoError(f"SUMO could not start with {self.config_file}: {exc}") from None
            SumoSession._live = self
            self.sim, self.errors = libsumo, (libsumo.TraCIException,)
        else:
            if self.backend == "libsumo":
                warn_fallback()
            try:
                self._link = TraciLink.start(self._args(seed))
            except TraciStartError as exc:
                raise SumoError(f"SUMO could not start with {self.config_file} (TraCI): {exc}") from None
            self.sim, self.errors = self._link.conn, TRACI_ERRORS
        self._running = True
        self.move_pending = False

    def reload(self, seed: int) -> None:
        if not self._running:
            self.start(seed)
            return
        sim = self.sim
        if self.move_pending:  # SUMO 1.28 crashes on load with a pending moveToXY
            sim.simulationStep()
            self.move_pending = False
        try:
            sim.load(self._args(seed))
        except self.errors as exc:
            raise SumoError(f"SUMO could not reload {self.config_file}: {exc}") from None

    def close(self) -> None:
        """Close SUMO (idempotent)."""
        if not self._running:
            return
        try:
            if self.move_pending:
                self.sim.simulationStep()
        except self.errors:  # a TraCI SUMO that is gone already: nothing to flush
            if self._link is None:
                raise
        finally:
            self.move_pending = False
            self._running = False
            self.sim = None
            if self._link is not None:
                self._link.close()
                self._link = None
            else:
                libsumo.close()
                if SumoSession._live is self:
                    SumoSession._live = None
