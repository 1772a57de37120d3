"""Helpers for the replay tests (a module with a unique name: tests/ has no packages)."""

from __future__ import annotations

import os
import shutil

import pytest


def gui_available() -> str | None:
    """None if sumo-gui can render here (DISPLAY or xvfb-run), else why not."""
    from hmp.replay.player import ReplayError, find_sumo_gui

    try:
        find_sumo_gui()
    except ReplayError as exc:
        return str(exc)
    if not os.environ.get("DISPLAY") and not shutil.which("xvfb-run"):
        return "no DISPLAY and no xvfb-run (make setup installs xvfb)"
    return None


needs_gui = pytest.mark.skipif(gui_available() is not None, reason=str(gui_available()))


STEPS = 50  # length of the session's recorded test episode (conftest.recorded)
