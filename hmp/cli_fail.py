"""How every ``hmp`` command reports bad input: one ``error: ...`` line on stderr and exit code 2.

A leaf module (it imports only Typer), so the CLI modules of every package (``hmp.cli``,
``hmp.experiments.commands``, ``hmp.replay.cli``) share it without importing each other.
"""

from __future__ import annotations

import typer


def fail(msg: str, code: int = 2) -> None:
    """Print ``error: msg`` on stderr and end the command with exit code ``code`` (2: bad input)."""
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)


__all__ = ["fail"]
