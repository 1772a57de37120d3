"""The README's runnable command blocks run as written (issue 44): each ```bash block just below a
``<!-- runnable -->`` line is extracted and run line by line (``hmp`` and ``python`` from this checkout),
with ``/tmp/hmp-first`` and ``/tmp/demo`` moved into a temporary folder. Blocks that train use the tiny
profile. Also: the replay example does what its docstring and the README say (the goal, 340 steps, frame 180)."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys

import pytest

from hmp.paths import REPO_ROOT

README = REPO_ROOT / "README.md"
MARK = "<!-- runnable -->"


def runnable_blocks() -> list[list[str]]:
    lines = README.read_text().splitlines()
    blocks = []
    for i, line in enumerate(lines):
        if line.strip() == MARK:
            assert lines[i + 1].strip() == "```bash", f"README.md:{i + 2}: {MARK} must sit just above a ```bash fence"
            end = next(j for j in range(i + 2, len(lines)) if lines[j].strip() == "```")
            blocks.append([ln for ln in lines[i + 2:end] if ln.strip() and not ln.lstrip().startswith("#")])
    return blocks


def test_the_readme_marks_its_runnable_blocks():
    blocks = runnable_blocks()
    assert len(blocks) >= 2
    trains = [c for b in blocks for c in b if re.match(r"hmp (train|test|reproduce)\b", c)]
    assert trains and all("--profile tiny" in c or " --run " in c or "--resume" in c for c in trains), trains


def _run(command: str, tmp) -> subprocess.CompletedProcess:
    command = re.sub(r"\s+#.*$", "", command)  # the trailing comment
    command = command.replace("/tmp/hmp-first", str(tmp / "hmp-first")).replace("/tmp/demo", str(tmp / "demo"))
    argv = shlex.split(command)
    if argv[0] == "hmp":
        argv = [sys.executable, "-m", "hmp.cli", *argv[1:]]
    elif argv[0] == "python":
        argv = [sys.executable, *argv[1:]]
    else:
        pytest.fail(f"a runnable README line starts with hmp or python: {command}")
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    return subprocess.run(argv, cwd=REPO_ROOT, capture_output=True, text=True, env=env, timeout=600)


@pytest.mark.long
@pytest.mark.parametrize("k", range(len(runnable_blocks())))
def test_a_runnable_readme_block(k, tmp_path):
    before = subprocess.run(["git", "status", "--porcelain"], cwd=REPO_ROOT, capture_output=True, text=True).stdout
    for command in runnable_blocks()[k]:
        r = _run(command, tmp_path)
        assert r.returncode == 0, f"{command}\n{r.stdout[-1500:]}\n{r.stderr[-1500:]}"
        assert "Traceback" not in r.stderr, command
        if "hmp.replay.example" in command:
            assert r.stdout.strip().endswith("340 steps, goal"), r.stdout  # the docstring's episode
    after = subprocess.run(["git", "status", "--porcelain"], cwd=REPO_ROOT, capture_output=True, text=True).stdout
    assert after == before  # nothing inside the repository (a committed run evaluated included) was written


def test_the_replay_example_reaches_the_goal_and_has_the_readmes_frame(tmp_path):
    from hmp.replay.episode import EpisodeRecord
    from hmp.replay.example import main
    from hmp.replay.player import frame_range

    main([str(tmp_path / "demo.npz")])
    rec = EpisodeRecord.load(tmp_path / "demo.npz")
    assert rec.outcome() == "goal" and rec.n_steps == 340
    frame_range(rec, 180, 180)  # the README's `--start 180 --end 180` (it failed: frames 0..174)
