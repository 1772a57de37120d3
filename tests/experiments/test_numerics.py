"""The numeric environment of a run (hmp.experiments.numerics): recorded in config.json, and a resume on
another machine or library set says so."""

import json
import warnings

import numpy as np
import pytest
import torch

from hmp.experiments import load_profile, run_one
from hmp.experiments.numerics import differences, numeric_environment


def test_numeric_environment_names_this_machine_and_these_libraries():
    env = numeric_environment()
    assert env["versions"]["torch"].startswith(torch.__version__.split("+")[0])
    assert env["versions"]["numpy"] == np.__version__
    assert env["torch_cpu_capability"] == torch.backends.cpu.get_cpu_capability()
    assert env["cpu"]["model_name"]
    json.dumps(env)  # plain data: it goes into config.json


def test_differences_lists_each_changed_fact_and_nothing_for_runs_without_a_record():
    now = numeric_environment()
    assert differences(now, now) == []
    assert differences(None, now) == [] and differences({}, now) == []  # made before hmp recorded it
    other = json.loads(json.dumps(now))
    other["versions"]["numpy"] = "1.0.0"
    other["kernel_variables"]["MKL_CBWR"] = "AVX2"
    changed = differences(other, now)
    assert len(changed) == 2
    assert any(c.startswith("versions.numpy: '1.0.0' -> ") for c in changed)
    assert any(c.startswith("kernel_variables.MKL_CBWR: 'AVX2' -> ") for c in changed)


def test_a_run_records_its_numerics_and_a_resume_elsewhere_warns(tmp_path):
    tiny = load_profile("tiny")
    run = tmp_path / "run"
    run_one("qlearning", 0, tiny, run, stop_after=4)
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["numerics"]["versions"] == numeric_environment()["versions"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same machine: no warning
        run_one("qlearning", 0, tiny, run, resume=True, stop_after=1)
    cfg["numerics"]["cpu"]["model_name"] = "another CPU"
    (run / "config.json").write_text(json.dumps(cfg))
    with pytest.warns(UserWarning, match="another CPU"):
        run_one("qlearning", 0, tiny, run, resume=True)
    assert (run / "DONE").exists()  # a warning, not a refusal
