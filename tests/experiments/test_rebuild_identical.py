"""Rebuilding the tables from unchanged runs changes no committed file (issue 44): the first `make
reproduce-table2` of a fresh clone rewrote 7 committed greedy-reruns/*.md files, only their date (today's),
and every later run then recorded code `...-dirty`. The provenance now gives the date the newest run
finished. This runs the same rebuild as the Makefile's (`hmp table experiments/results/greedy-reruns/runs`)
into a temporary folder and compares every file with the committed one, byte for byte (about 25 s)."""

from __future__ import annotations

import re
import time

from typer.testing import CliRunner

from hmp.cli import app
from hmp.experiments.numerics import machine_line
from hmp.paths import REPO_ROOT

GREEDY = REPO_ROOT / "experiments" / "results" / "greedy-reruns"


def _same_machine(text: str) -> str:
    """The provenance names the machine that rebuilt the tables: on another machine than the one that
    committed them, that part alone may differ (it is this machine's line here)."""
    return re.sub(r"machine: [^\n]*?\.(\n|$)", lambda m: f"machine: {machine_line()}.{m.group(1)}", text)


def test_rebuilding_the_greedy_reruns_tables_leaves_the_committed_files_unchanged(tmp_path):
    r = CliRunner().invoke(app, ["table", str(GREEDY / "runs"), "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output[-2000:]
    assert f"files into {tmp_path}" in r.stdout
    made = sorted(p.name for p in tmp_path.iterdir())
    assert "table2.md" in made and "fig5_test.png" in made and len(made) >= 20
    for name in made:
        committed, rebuilt = (GREEDY / name).read_bytes(), (tmp_path / name).read_bytes()
        if name.endswith(".md"):
            committed, rebuilt = _same_machine(committed.decode()).encode(), rebuilt
        assert rebuilt == committed, f"{name} differs from the committed file"
    today = time.strftime("%Y-%m-%d")
    newest = max((p / "DONE").read_text()[:10] for p in (GREEDY / "runs").glob("*/*"))
    assert f"on {newest};" in (tmp_path / "table2.md").read_text()
    assert today == newest or today not in (tmp_path / "table2.md").read_text()
