"""Helpers for tests of the ``hmp`` command line (a module with a unique name: tests/ has no packages)."""

from __future__ import annotations

from pathlib import Path


def one_error_line(result, *expected: str) -> str:
    """A Typer ``CliRunner`` result that failed as bad input must: exit code 2, no traceback, and exactly
    one line on stderr, ``error: ...``, holding every ``expected`` text. Returns that line."""
    assert result.exit_code == 2, (result.exit_code, result.output)
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for e in expected:
        assert e in lines[0], lines[0]
    return lines[0]


def snapshot(directory: Path) -> dict[str, bytes]:
    """Every file under ``directory`` (relative path -> bytes), to show that a failed command changed nothing."""
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}
