"""How every ``hmp`` command reports bad input: one ``error: ...`` line on stderr and exit code 2.

A leaf module of :mod:`hmp.cli` (it imports only Typer at the top), which every command module shares.
"""

from __future__ import annotations

import typer

from hmp.input_errors import NetworkError, ScenarioError, SumoError


def fail(msg: str, code: int = 2) -> None:
    """Print ``error: msg`` on stderr and end the command with exit code ``code`` (2: bad input)."""
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)


def user_errors() -> tuple[type[BaseException], ...]:
    """The exceptions that mean bad input to a command that builds an env (a bad scenario or network
    file, SUMO failing to start), reported with :func:`fail` (:mod:`hmp.input_errors`: no libsumo imported)."""
    return (ScenarioError, NetworkError, SumoError, FileNotFoundError, ValueError)


__all__ = ["fail", "user_errors"]
