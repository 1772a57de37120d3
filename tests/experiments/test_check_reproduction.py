"""experiments/check_reproduction.py: a rerun of a run's first epochs on the same machine and code is
identical; a changed number is found at its epoch; bad input gets one clear message."""

import subprocess
import sys
from pathlib import Path

import pandas as pd

from hmp.experiments import load_profile, run_one
from script_helpers import load_script

SCRIPT = Path(__file__).resolve().parents[2] / "experiments" / "check_reproduction.py"


def _module():
    return load_script(SCRIPT)


def test_same_machine_rerun_is_identical_and_a_changed_row_is_found(tmp_path):
    run = run_one("ddpg", 1, load_profile("tiny"), tmp_path / "ddpg" / "seed1")
    check = _module().check
    r = check(run, 4, tmp_path / "scratch")
    assert r["result"] == "identical over 4 epochs" and r["numerics"] == "same"
    m = pd.read_csv(run / "metrics.csv")
    m.loc[2, "return"] += 1.0
    m.to_csv(run / "metrics.csv", index=False)
    assert check(run, 4, tmp_path / "scratch")["result"].startswith("differs from epoch 2: return ")


def test_not_a_run_directory_is_one_message_and_exit_2(tmp_path):
    p = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 2 and "not a run directory" in p.stderr and "Traceback" not in p.stderr


def test_a_damaged_config_is_one_message_and_exit_2(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.json").write_text("{not json")
    (run / "metrics.csv").write_text("epoch\n")
    p = subprocess.run([sys.executable, str(SCRIPT), str(run)], capture_output=True, text=True)
    assert p.returncode == 2 and "cannot be rerun (JSONDecodeError" in p.stderr and "Traceback" not in p.stderr
