"""The ``hmp mps list|show`` commands: a motion-primitive library as tables, read from a library, agent,
checkpoint, policy or run directory (or a finished run's ``mp_library.json``). hmp.hrl (torch) is
imported when a command runs."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from hmp.experiments.policy_artefact import read_manifest
from hmp.experiments.rundir import Checkpoints

from .errors import fail

mps_app = typer.Typer(no_args_is_help=True, help="List and inspect a motion-primitive library.")


def _library_dir(path: Path) -> Path:
    """A library directory, an agent directory, a checkpoint, a policy directory (``policy.json``), a run
    directory (its latest checkpoint; on a clone without checkpoints, its policy, else the description
    ``mp_library.json`` a finished run keeps without weights), or that file itself."""
    for cand in (path, path / "library", path / "agent" / "library"):
        if (cand / "library.json").is_file():
            return cand
    if (path / "policy.json").is_file():
        return path
    if (path / "config.json").is_file():
        latest = Checkpoints(path).latest()
        if latest is not None and (latest / "agent" / "library" / "library.json").is_file():
            return latest / "agent" / "library"
        if (path / "policy" / "policy.json").is_file():
            return path / "policy"
        if (path / "mp_library.json").is_file():
            return path / "mp_library.json"
        fail(f"{path}: this run has no MP library (method is not mps, or no checkpoint or policy yet)")
    if path.name == "mp_library.json" and path.is_file():
        return path
    fail(f"{path}: no MP library here (expected library.json, an agent, policy or run directory)")


def _load_library(path: Path) -> tuple[str, list[dict], Path]:
    """``(table, rows, directory)``: `hmp mps list`'s table and `show`'s rows, from a library, a policy
    (which keeps both as they were at export) or a run's ``mp_library.json``."""
    from hmp.hrl import MPLibrary

    d = _library_dir(path)
    try:
        if d.name == "mp_library.json":
            from hmp.hrl.library import describe_table

            rows = list(json.loads(d.read_text())["mps"])
            return describe_table(rows), rows, d
        if (d / "policy.json").is_file():
            from hmp.hrl.policy import read_mp_policy_meta

            if read_manifest(d).get("kind") != "mps":
                fail(f"{d}: this policy is not an MP agent's (method {read_manifest(d).get('method')!r})")
            meta = read_mp_policy_meta(d)
            return meta["library_table"], meta["library_rows"], d
        lib = MPLibrary.load(d, include_buffers=False)
        return lib.table(), lib.describe(), d
    except typer.Exit:
        raise
    except Exception as exc:
        fail(f"{d}: corrupt MP library ({type(exc).__name__}: {exc})")


@mps_app.command("list")
def mps_list(path: Path = typer.Argument(..., help="Run, policy, checkpoint, agent or library directory.")):
    """One row per MP: phase, termination, when and why it was created, set size, use."""
    table, rows, d = _load_library(path)
    typer.echo(f"MP library {d}: {len(rows)} MP(s)\n")
    typer.echo(table)


@mps_app.command("show")
def mps_show(path: Path = typer.Argument(..., help="Run, policy, checkpoint, agent or library directory."),
             mp_id: int = typer.Argument(..., help="The MP's id (see `hmp mps list`).")):
    """Everything recorded about one MP."""
    _, described, _ = _load_library(path)
    rows = {r["id"]: r for r in described}
    if mp_id not in rows:
        fail(f"no MP with id {mp_id}; ids: {sorted(rows)}")
    for k, v in rows[mp_id].items():
        typer.echo(f"{k:>18}: {v}")
