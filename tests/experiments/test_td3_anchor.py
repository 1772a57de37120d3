"""experiments/td3_anchor.py on a tiny budget: both learners train, update and are evaluated, the report
holds the goal rates, P(improvement) with its interval and the speed ratio; its statistics by hand."""

import json
from pathlib import Path

import pytest
from script_helpers import load_script

SCRIPT = Path(__file__).resolve().parents[2] / "experiments" / "td3_anchor.py"


@pytest.fixture(scope="module")
def anchor():
    return load_script(SCRIPT)


def test_p_improvement_by_hand(anchor):
    assert anchor.p_improvement([0.5, 0.7], [0.4, 0.5]) == pytest.approx((1 + 1 + 1 + 0.5) / 4)
    assert anchor.p_improvement([0.2], [0.2]) == 0.5
    p, lo, hi = anchor.p_improvement_ci([0.1, 0.2, 0.3], [0.6, 0.7, 0.8])
    assert p == 0.0 and lo == hi == 0.0  # every resample of wholly separated samples gives 0
    p, lo, hi = anchor.p_improvement_ci([0.1, 0.5, 0.9], [0.2, 0.5, 0.8])
    assert lo < 0.5 < hi and lo <= p <= hi


def test_a_tiny_anchor_run_reports_everything(anchor, tmp_path, capsys):
    out = tmp_path / "anchor.json"
    assert anchor.main(["--steps", "300", "--seeds", "2", "--episodes", "1", "--learning-starts", "100",
                        "--max-steps", "120", "--out", str(out)]) == 0
    r = json.loads(out.read_text())
    assert [(x["learner"], x["seed"]) for x in r["rows"]] == [("hmp", 0), ("sb3", 0), ("hmp", 1), ("sb3", 1)]
    assert all(x["goal"] in (0.0, 1.0) for x in r["rows"])
    assert r["ci_low"] <= r["p_improvement"] <= r["ci_high"]
    train_s = {name: sum(x["train_s"] for x in r["rows"] if x["learner"] == name) for name in ("hmp", "sb3")}
    assert r["speed_ratio"] == pytest.approx(train_s["sb3"] / train_s["hmp"])  # steps per second, same steps
    text = capsys.readouterr().out
    assert "P(hmp > SB3)" in text and "hmp is" in text and "machine:" in text
    assert anchor.main(["--steps", "0"]) == 2 and "error: --steps must be at least 1" in capsys.readouterr().err


def test_the_anchor_s_sb3_learner_gets_hmp_s_settings(anchor, tmp_path, make_env):
    """The matched settings reach SB3: the two learning rates, the nets, the TD3 knobs."""
    env = make_env(presence=0.5)
    model, _ = anchor.train_sb3(env, 0, 120, 100, str(tmp_path))
    td3 = anchor.hmp_config(100).td3
    assert [g["lr"] for g in model.actor.optimizer.param_groups] == [td3.actor_lr]
    assert [g["lr"] for g in model.critic.optimizer.param_groups] == [td3.critic_lr]
    assert (model.batch_size, model.tau, model.gamma, model.policy_delay) == (64, 0.01, 0.99, 2)
    assert (model.target_policy_noise, model.target_noise_clip, model.train_freq.frequency) == (0.2, 0.5, 4)
    widths = [m.out_features for m in model.actor.mu if hasattr(m, "out_features")]
    assert widths == [400, 300, 1] and model.critic.n_critics == 2
