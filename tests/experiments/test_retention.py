"""Retention, forgetting and reuse arithmetic (hmp.analysis.retention) against hand-made probes and epochs."""

import numpy as np
import pandas as pd
import pytest

from hmp.analysis.retention import forgetting, retention, retention_markdown, reuse, reuse_markdown, subtask_stages

STAGES = [
    {"name": "stage0_empty", "learn": True, "presence": {"a": 0.0, "b": 0.0}},
    {"name": "stage1_a", "learn": True, "presence": {"a": 1.0, "b": 0.0}},
    {"name": "stage2_b", "learn": True, "presence": {"a": 0.0, "b": 1.0}},
    {"name": "test", "learn": True, "presence": {"a": 0.5, "b": 0.5}},
    {"name": "eval", "learn": False, "presence": {"a": 0.5, "b": 0.5}},
]


def probe_rows(method, seed, goals):
    """goals: {(stage, probe): [goal per episode]}"""
    rows = []
    for (stage, probe), gs in goals.items():
        for ep, g in enumerate(gs):
            rows.append({"method": method, "seed": seed, "after_stage": stage, "probe": probe, "episode": ep,
                         "goal": g, "return": 10.0 * g})
    return rows


def test_subtask_stages_from_the_profile():
    own, offline_end, test = subtask_stages(STAGES)
    assert own == {"a": "stage1_a", "b": "stage2_b"} and offline_end == "stage2_b" and test == "test"


def test_retention_matrix_and_continual_world_forgetting():
    p = pd.DataFrame(
        probe_rows("ddpg", 0, {("stage1_a", "a"): [1, 1, 1, 1], ("stage2_b", "a"): [1, 0, 0, 0], ("test", "a"): [1, 1, 0, 0],
                               ("stage2_b", "b"): [1, 1, 1, 0], ("test", "b"): [1, 1, 1, 1]})
        + probe_rows("ddpg", 1, {("stage1_a", "a"): [1, 1, 0, 0], ("stage2_b", "a"): [0, 0, 0, 0], ("test", "a"): [1, 1, 1, 1],
                                 ("stage2_b", "b"): [1, 1, 0, 0], ("test", "b"): [1, 1, 0, 0]}))
    r = retention(p).set_index(["after_stage", "probe"])
    assert r.loc[("stage1_a", "a"), "goal"] == 0.75 and r.loc[("stage2_b", "a"), "goal"] == 0.125
    assert r.loc[("test", "b"), "seeds"] == 2 and r.loc[("test", "b"), "mean_return"] == 7.5
    f = forgetting(p, STAGES).set_index(["subtask", "against"])
    # a: seed 0 1.0 - 0.25 = 0.75, seed 1 0.5 - 0.0 = 0.5 -> 0.625; against test: 0.5 and -0.5 -> 0.0
    assert f.loc[("a", "offline_end"), "forgetting"] == pytest.approx(0.625)
    assert f.loc[("a", "test_end"), "forgetting"] == pytest.approx(0.0)
    # b's own stage is the offline end: no forgetting there; against test: -0.25 and 0.0 -> -0.125
    assert f.loc[("b", "offline_end"), "forgetting"] == 0.0 and f.loc[("b", "test_end"), "forgetting"] == pytest.approx(-0.125)
    assert f.loc[("mean", "offline_end"), "forgetting"] == pytest.approx(0.3125)
    md = retention_markdown(retention(p), forgetting(p, STAGES))
    assert "| stage2_b | 12% [0, 25] | 62% [50, 75] |" in md and "| DDPG | offline end | +62 [" in md


def test_reuse_windows_and_the_epoch_a_method_reaches_the_mps_level():
    rows = []
    for seed in (0, 1):
        for e in range(200):
            rows.append({"method": "mps", "seed": seed, "stage": "test", "stage_epoch": e, "goal": 1, "return": 100.0})
            rows.append({"method": "ddpg", "seed": seed, "stage": "test", "stage_epoch": e, "goal": int(e >= 100),
                         "return": 0.0 if e < 100 else 200.0})
    r = reuse(pd.DataFrame(rows)).set_index(["method", "quantity"])
    assert r.loc[("ddpg", "goal_first50"), "mean"] == 0.0 and r.loc[("mps", "return_first100"), "mean"] == 100.0
    # DDPG's EMA(0.95) from 0 jumps toward 200 at epoch 100: it first reaches 100 when 1 - 0.95^(k+1) >= 0.5
    k = int(np.ceil(np.log(0.5) / np.log(0.95))) - 1
    assert r.loc[("ddpg", "reach_epoch"), "mean"] == 100 + k and r.loc[("mps", "reach_epoch"), "mean"] == 0
    assert r.loc[("ddpg", "reach_epoch_seeds"), "seeds"] == 2
    assert "| Goal, first 50 test epochs | 100% [100, 100] | 0% [0, 0] |" in reuse_markdown(reuse(pd.DataFrame(rows)))
