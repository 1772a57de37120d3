"""experiments/greedy_noise.py on the committed greedy-evaluation reruns: its numbers are the files' own."""

import math
from pathlib import Path

import pandas as pd
from script_helpers import load_script

ROOT = Path(__file__).resolve().parents[2]
RUNS = ROOT / "experiments" / "results" / "greedy-reruns" / "runs"


def _script():
    return load_script(ROOT / "experiments" / "greedy_noise.py")


def test_greedy_noise_prints_each_runs_late_checkpoints_and_the_seed_sds(capsys, tmp_path):
    assert _script().main([str(RUNS)]) == 0
    out = capsys.readouterr().out
    g = pd.read_csv(RUNS / "mps" / "seed0" / "greedy_evals.csv")
    late = g[g["test_epochs_done"] > 500].groupby("test_epochs_done")["goal"].mean()
    row = next(line for line in out.splitlines() if line.startswith("mps seed0 |"))
    assert row.split(" | ")[1] == ", ".join(f"{100 * x:.1f}" for x in late)
    assert row.split(" | ")[3] == f"{100 * late.std(ddof=1) / math.sqrt(len(late)):.1f}"
    scores = pd.read_csv(RUNS.parent / "run_scores.csv")
    ddpg = scores[scores["method"] == "ddpg"]
    assert f"ddpg | {len(ddpg)} | {100 * ddpg['table2_goal'].std(ddof=1):.1f}," in out
    assert _script().main([str(tmp_path)]) == 2  # no run there: one line, exit 2
