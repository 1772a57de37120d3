"""The pilot scripts' MP-agent variants are valid HierarchicalConfig overrides (a misspelt key would only
show up after a pilot's first stage has run for minutes)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hmp.config import config_replace
from hmp.hrl import HierarchicalConfig
from script_helpers import load_script

PILOT = Path(__file__).resolve().parents[2] / "experiments" / "pilots" / "mp_pilot.py"


def _script(name: str):
    """A pilot script of ``experiments/pilots`` as a module (they are scripts, not a package)."""
    return load_script(PILOT.parent / f"{name}.py")


def _variants() -> dict:
    return _script("mp_pilot").VARIANTS


@pytest.mark.parametrize("name", sorted(_variants()))
def test_each_variant_builds_a_config(name):
    overrides = _variants()[name]
    cfg = _script("mp_pilot").variant_config(name)
    assert (cfg != HierarchicalConfig()) == bool(overrides)  # a variant changes something; the baseline nothing
    if "mp_schedule" in overrides:
        assert cfg.mp_schedule.train_every_steps == overrides["mp_schedule"]["train_every_steps"]


def test_a_variant_that_left_the_core_names_the_commit_that_runs_it():
    mod = _script("mp_pilot")
    assert not set(mod.LEFT_THE_CORE) & set(mod.VARIANTS)
    with pytest.raises(SystemExit, match=f"rsc4-handover.*left hmp's core.*{mod.LEFT_AT}"):
        mod.main(["rsc4-handover", "/nonexistent/out"])
    erasure = _script("erasure_pilot")
    with pytest.raises(SystemExit, match="no_sharing.*left hmp's core.*ff75e50"):
        erasure.apply(None, "no_sharing")


def test_the_mps_shared_critic_profile_runs_the_best_pilot_variant():
    from hmp.experiments import load_profile

    profile = load_profile("mps-shared-critic")  # the same settings, the profile in this version's spelling
    assert profile.agent_config("mps") == _script("mp_pilot").variant_config("rest-grow-shared-critic-4")
    assert profile.agent_config("mps") != HierarchicalConfig()


def test_a_misspelt_key_is_caught():
    with pytest.raises(ValueError, match="share_transition"):
        config_replace(HierarchicalConfig(), {"share_transition": False}, "variant")


def test_fallback_only_masks_every_mp_of_a_committed_run():
    mod = _script("fallback_only")
    run = PILOT.parents[2] / "experiments" / "results" / "runs" / "mps" / "seed0"
    d = mod.drive(run, episodes=1)
    assert len(d) == 8 and set(d["mode"]) == {"as_trained", "fallback_only"}
    assert (d[d["mode"] == "fallback_only"]["mp_steps"] == 0).all()
    assert (d["mp_outside_own_steps"] <= d["mp_steps"]).all()  # counted among the MP's steps only
    as_trained = d[d["mode"] == "as_trained"].set_index("task")
    assert as_trained.loc["empty", "mp_steps"] > 0.9 * as_trained.loc["empty", "steps"]  # the chain drives the empty road
    assert d["run"].iloc[0] == "experiments/results/runs/mps/seed0"  # no path of this machine


COMMITTED_MP_RUN = PILOT.parents[2] / "experiments" / "results" / "runs" / "mps" / "seed0"


def _critic_decision_run(tmp_path: Path) -> Path:
    """The committed MP run's final policy with its decision made the critic's, as a run directory (its
    fallback critic untrained: the DDQN-decision artefact does not carry one)."""
    import dataclasses
    import shutil

    from hmp.experiments.policy_artefact import load_policy, read_manifest, save_policy

    critic_run = tmp_path / "seed0"
    critic_run.mkdir()
    shutil.copy(COMMITTED_MP_RUN / "config.json", critic_run)
    agent = load_policy(COMMITTED_MP_RUN / "policy").agent
    agent.config = dataclasses.replace(agent.config, decision="critic")
    manifest = read_manifest(COMMITTED_MP_RUN / "policy")
    save_policy(agent, "mps", critic_run / "policy", {k: manifest[k] for k in ("run", "checkpoint") if k in manifest})
    return critic_run


@pytest.mark.long
def test_fallback_only_margins_lie_between_as_trained_and_fallback_only(tmp_path):
    """A margin of 0 is the critic decision as trained, one no value difference reaches is fallback only
    (the probes are greedy, so no MP drives), and an agent with the DDQN decision is refused."""
    mod = _script("fallback_only")
    with pytest.raises(SystemExit, match="decision='critic'"):
        mod.drive(COMMITTED_MP_RUN, episodes=1, margins=[1.0])
    critic_run = _critic_decision_run(tmp_path)
    d = mod.drive(critic_run, episodes=1, margins=[0.0, 1e9])
    assert list(d["mode"].unique()) == ["as_trained", "margin=0", "margin=1e+09", "fallback_only"]
    cols = ["task", "goal", "steps", "mp_steps"]
    by_mode = {m: g[cols].reset_index(drop=True) for m, g in d.groupby("mode")}
    pd.testing.assert_frame_equal(by_mode["margin=0"], by_mode["as_trained"])
    pd.testing.assert_frame_equal(by_mode["margin=1e+09"], by_mode["fallback_only"])
    assert (by_mode["as_trained"]["mp_steps"] > 0).any()  # the critic lets some MP drive at margin 0


@pytest.mark.long
def test_fallback_only_yield_margins_an_unreachable_one_is_as_trained(tmp_path):
    """An interruption margin no value difference reaches never makes a running MP yield, so the agent
    drives as trained (it was trained without interruption); a margin of 0 lets the MPs yield and drives
    in its own mode; a policy without its trained critic is refused."""
    mod = _script("fallback_only")
    with pytest.raises(SystemExit, match="--yield-margins needs .* trained critic"):
        mod.drive(COMMITTED_MP_RUN, episodes=1, yield_margins=[1.0])
    d = mod.drive(_critic_decision_run(tmp_path), episodes=1, yield_margins=[0.0, 1e9])
    assert list(d["mode"].unique()) == ["as_trained", "yield=0", "yield=1e+09", "fallback_only"]
    cols = ["task", "goal", "steps", "mp_steps"]
    by_mode = {m: g[cols].reset_index(drop=True) for m, g in d.groupby("mode")}
    pd.testing.assert_frame_equal(by_mode["yield=1e+09"], by_mode["as_trained"])
    with pytest.raises(SystemExit, match="--yield-margins must be finite"):
        mod.main([str(COMMITTED_MP_RUN), "--yield-margins", "-1"])


def test_compare_reads_a_committed_pilot_summary_and_refuses_a_broken_one(tmp_path, capsys):
    cmp = _script("compare")
    got = cmp.parse(cmp.pilot_file("rsc4-try-new", 0).read_text())
    assert (got["test_first100"], got["test_last100"], got["n_mps"]) == (70, 68, 12)
    assert [got[f"probe_{p}"] for p in cmp.PROBES] == [97.0, 100.0, 10.0]
    assert (got["mp_steps"], got["mp_vehicle_steps"]) == (79, 73)
    # retention starts from each subtask's probe after its own stage: stage 1's lane change, 2's left turn, 3's U-turn
    assert [got[f"own_{p}"] for p in cmp.PROBES] == [0.0, 83.0, 27.0]
    assert cmp.main(["rsc4-try-new", "ddpg", "--seeds", "0", "1"]) == 0
    out = capsys.readouterr().out
    assert "70 / 68" in out and "ddpg" in out
    assert cmp.main(["rsc4-try-new", "--seeds", "0"]) == 0
    assert "0.0 -> 97.0  83.0 -> 100.0  27.0 -> 10.0" in capsys.readouterr().out
    (tmp_path / "mp_pilot_broken.txt").write_text("mps variant broken, seed 0\nwall 1.0 min\n")
    assert cmp.main(["broken", "--dir", str(tmp_path)]) == 2
    assert "mp_pilot_broken.txt: no 'test: first 100 goal' line" in capsys.readouterr().err
    assert cmp.main(["absent", "--dir", str(tmp_path)]) == 2


def _summary(last100: int, probes: tuple[float, float, float], test_all: float | None = None) -> str:
    """A pilot summary as mp_pilot.py prints it (the lines compare.py reads)."""
    tail = "" if test_all is None else f"; all 300 goal {test_all:.1f}%"
    return (f"mps variant x, seed 0\ntest: first 100 goal 70% return 100.0; last 100 goal {last100}%{tail}\n"
            f"test  100.0  {probes[0]}  {probes[1]}  {probes[2]}\nwall 10.0 min\n")


def test_compare_pairs_seeds_and_decides_only_with_six(tmp_path, capsys):
    """P(variant > ddpg) on paired seeds is the share of seeds won; a clean sweep of 5 seeds is no verdict
    (sign test 2/32 > 5%), of 6 it is."""
    import numpy as np

    from hmp.analysis.stats import detectable_difference

    cmp = _script("compare")
    ddpg = [80, 82, 78, 85, 79, 81]
    for seed, base in enumerate(ddpg):
        (tmp_path / cmp.pilot_file("ddpg", seed, tmp_path).name).write_text(_summary(base, (90.0, 90.0, 90.0)))
        (tmp_path / cmp.pilot_file("low", seed, tmp_path).name).write_text(
            _summary(base - 10 - seed, (80.0, 90.0, 90.0 + (seed == 0)), test_all=70.0 + seed))
    df = cmp.table(["low", "ddpg"], list(range(5)), tmp_path)
    p = cmp.paired(df).set_index("statistic")
    last = p.loc["test_last100"]
    assert last.p == 0.0 and last.seeds == 5 and last.difference == pytest.approx(-12.0)
    assert last.verdict.startswith("not separable with 5 seeds (smallest detectable difference: ")
    d = np.array([-10, -11, -12, -13, -14], float)
    assert last.sd == pytest.approx(d.std(ddof=1)) and last.detectable == pytest.approx(
        detectable_difference(d.std(ddof=1), 5, paired=True))
    probes = p.loc["probe_subtasks"]  # seed 0 scores (80 + 90 + 91) / 3 against 90: a loss; one in five is lower
    assert probes.p == 0.0 and probes.difference == pytest.approx(np.mean([-3, -10 / 3, -10 / 3, -10 / 3, -10 / 3]))
    assert "test_all" not in p.index  # the DDPG summaries predate the all-epochs line
    first = p.loc["test_first100"]  # 70% on every seed of both: five ties, each won by half
    assert (first.p, first.difference) == (0.5, 0.0) and first.verdict.startswith("not separable with 5 seeds")
    six = cmp.paired(cmp.table(["low", "ddpg"], list(range(6)), tmp_path)).set_index("statistic")
    assert six.loc["test_last100"].verdict == "ddpg beats low"
    assert cmp.main(["--all", "--dir", str(tmp_path), "--seeds", "0", "1", "2", "3", "4", "5"]) == 0
    out = capsys.readouterr().out
    assert "| low | test goal, last 100 epochs | 6 | -12.5 | 0.00 [0.00, 0.00] | ddpg beats low |" in out
    assert cmp.main(["--dir", str(tmp_path)]) == 2 and "--all" in capsys.readouterr().err


def test_mp_pilot_puts_its_run_in_place_of_its_seed(tmp_path):
    cmp, pilot = _script("compare"), _script("mp_pilot")
    for seed in range(2):
        (tmp_path / cmp.pilot_file("ddpg", seed, tmp_path).name).write_text(_summary(80, (90.0, 90.0, 90.0)))
    (tmp_path / cmp.pilot_file("v", 0, tmp_path).name).write_text(_summary(95, (90.0, 90.0, 90.0)))  # replaced
    out = pilot.against_ddpg("v", 0, _summary(70, (90.0, 90.0, 90.0), 71.0), tmp_path)
    assert "| v | test goal, last 100 epochs | 1 | -10.0 | 0.00 [0.00, 0.00] | not separable with 1 seed" in out


def test_subtask_goal_splits_the_test_stage_by_presence(tmp_path, capsys):
    mod = _script("subtask_goal")
    # 2 offline epochs (ignored), then 4 test epochs: lane change present in the first two, which fail once
    metrics = pd.DataFrame({
        "stage": ["stage1_lane_change", "stage1_lane_change", "test", "test", "test", "test"],
        "goal": [0, 0, 1, 0, 1, 1],
        "lane_change_present": [1, 1, 1, 1, 0, 0],
        "u_turn_present": [0, 0, 1, 0, 1, 0],
    })
    row = mod.subtask_goal(metrics)
    assert row == pytest.approx({"epochs": 4, "goal": 75.0, "lane_change_present": 50.0, "lane_change_absent": 100.0,
                                 "u_turn_present": 100.0, "u_turn_absent": 50.0})
    run = tmp_path / "run"
    run.mkdir()
    metrics.to_csv(run / "metrics.csv", index=False)
    assert mod.main([str(run), "--out", str(tmp_path / "t.csv")]) == 0
    assert pd.read_csv(tmp_path / "t.csv")["lane_change_present"].tolist() == [50.0]
    assert mod.main([str(tmp_path / "missing")]) == 2
    assert "has no metrics.csv" in capsys.readouterr().err


def test_the_readmes_tables_are_what_compare_prints():
    """The pilots README's paired table and per-seed tables are ``compare.py``'s, row for row, and so are
    the ones ``--write-readme`` would write; the paired table has every committed variant."""
    cmp = _script("compare")
    text = cmp.README.read_text()
    blocks = [m["args"] for m in cmp.BLOCK.finditer(text)]
    assert blocks[0] == "--all" and {"--per-seed critic-reuse", "--per-seed critic-reuse-fit"} <= set(blocks)
    assert cmp.write_tables(text) == text
    paired_rows = cmp.block_table("--all")
    assert {r.split(" | ")[0].removeprefix("| ") for r in paired_rows[2:]} == set(cmp.all_variants()) - {"ddpg"}


def test_write_tables_rewrites_only_a_blocks_rows(tmp_path, monkeypatch, capsys):
    cmp = _script("compare")
    per_seed = cmp.block_table("--per-seed critic-reuse")
    stale = ("intro\n<!-- compare.py --per-seed critic-reuse -->\nabove\n| old | row |\n|---|---|\n\nprose kept\n"
             "<!-- end of compare.py --per-seed critic-reuse -->\nafter\n")
    assert cmp.write_tables(stale) == stale.replace("| old | row |\n|---|---|", "\n".join(per_seed))
    empty = "<!-- compare.py --per-seed critic-reuse -->\n<!-- end of compare.py --per-seed critic-reuse -->"
    assert cmp.write_tables(empty) == empty.replace("-->\n<", "-->\n" + "\n".join(per_seed) + "\n<", 1)
    with pytest.raises(ValueError, match="unknown README block"):
        cmp.write_tables("<!-- compare.py --sideways -->\n| a |\n<!-- end of compare.py --sideways -->")
    readme = tmp_path / "README.md"
    readme.write_text(stale)
    monkeypatch.setattr(cmp, "README", readme)
    assert cmp.main(["--write-readme"]) == 0 and "1 tables, rewritten" in capsys.readouterr().out
    assert readme.read_text() == cmp.write_tables(stale)
    readme.write_text("<!-- compare.py --per-seed x y -->\n| a |\n<!-- end of compare.py --per-seed x y -->")
    assert cmp.main(["--write-readme"]) == 2 and "error: unknown README block" in capsys.readouterr().err


def test_decision_gaps_are_the_best_mps_value_over_the_fallbacks(tmp_path, monkeypatch):
    """Every recorded gap is the critic's best MP value minus the fallback's at a decision with MPs
    available (worked out here from the critic itself, at each such decision), beside the fallback's
    value; a DDQN-decision run is refused."""
    from critic_helpers import values_by_hand

    from hmp.hrl import FALLBACK
    from hmp.hrl.deciders import DecisionView

    mod = _script("decision_gaps")
    with pytest.raises(SystemExit, match="needs 'critic'"):
        mod.gaps(COMMITTED_MP_RUN, episodes=1)
    by_hand = []  # (gap, fallback value) at each decision among the fallback and at least one MP
    inner = DecisionView.values

    def watching(view, obs, candidates):
        if candidates[0] == FALLBACK and len(candidates) > 1:
            v = values_by_hand(view, obs, candidates)
            by_hand.append((max(v[1:]) - v[0], v[0]))
        return inner(view, obs, candidates)

    monkeypatch.setattr(DecisionView, "values", watching)  # the script wraps whatever is there
    d = mod.gaps(_critic_decision_run(tmp_path), episodes=1)
    assert len(d) == len(by_hand) > 0 and set(d["task"]) <= {"empty", "lane_change", "left_turn", "u_turn"}
    # (the committed run's policy carries no critic, its decision being the DDQN's: the values here are an
    # untrained critic's; tests/hrl/test_hrl_policy.py holds a critic-decision policy to its trained critic)
    np.testing.assert_allclose(d["gap"], [g for g, _ in by_hand], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(d["fallback_q"], [q for _, q in by_hand], rtol=1e-5, atol=1e-6)


def test_a_gap_is_the_best_available_mps_value_over_the_fallbacks_at_a_decision_only(monkeypatch):
    """The committed run has one MP available at each decision, so here, with given values: among several
    MPs the best one's value counts, and a running MP's yield test (the MP first) records nothing."""
    from hmp.hrl import FALLBACK
    from hmp.hrl.deciders import DecisionView

    mod = _script("decision_gaps")
    given = {FALLBACK: 1.0, 0: 3.0, 1: -4.0, 2: 5.0}
    monkeypatch.setattr(DecisionView, "values", lambda view, obs, candidates: np.array([given[c] for c in candidates]))
    records = []
    values = mod._recording(records)
    np.testing.assert_array_equal(values(None, None, [FALLBACK, 0, 1, 2]), [1.0, 3.0, -4.0, 5.0])  # passed on
    values(None, None, [0, FALLBACK, 2])  # MP 0 runs: does another candidate beat it by the margin?
    values(None, None, [FALLBACK])  # no MP available
    values(None, None, [FALLBACK, 1])
    assert records == [(4.0, 1.0), (-5.0, 1.0)]


def test_decision_gaps_summary_against_hand_worked_quantiles():
    """``summarise``: per seed and task, the decisions, the gap's quantiles (linear interpolation), the
    share of gaps above 0 (a gap of 0 is no win) and the fallback value's median and IQR."""
    mod = _script("decision_gaps")
    d = pd.DataFrame({"seed": [0] * 5 + [1] * 2, "task": ["empty"] * 5 + ["u_turn"] * 2,
                      "episode": 0, "gap": [5.0, -1.0, 2.0, 0.0, 3.0, -2.0, -1.0],
                      "fallback_q": [1.0, 2.0, 3.0, 4.0, 5.0, 10.0, 20.0]})
    s = mod.summarise(d)
    assert list(s.index) == [(0, "empty"), (1, "u_turn")]
    expected = pd.DataFrame(
        {"decisions": [5.0, 2.0], "gap min": [-1.0, -2.0], "gap 10%": [-0.6, -1.9], "gap median": [2.0, -1.5],
         "gap 90%": [4.2, -1.1], "gap max": [5.0, -1.0], "MP wins %": [60.0, 0.0],
         "Q(fallback) median": [3.0, 15.0], "Q(fallback) IQR": [2.0, 5.0]}, index=s.index)
    pd.testing.assert_frame_equal(s.astype(float), expected, check_exact=False, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("script", ["decision_gaps", "fallback_only"])
def test_the_policy_scripts_check_every_run_before_the_first_drives(script, tmp_path, capsys):
    """A wrong method, a run without its policy or a folder that is no run is one ``error:`` line, found
    before the good run given first has driven a single episode."""
    import json
    import shutil

    mod = _script(script)
    called = []
    mod.gaps = mod.drive = lambda *a, **k: called.append(a)  # whichever the script drives with
    ddpg = COMMITTED_MP_RUN.parents[1] / "ddpg" / "seed0"
    no_policy = tmp_path / "no_policy"
    no_policy.mkdir()
    shutil.copy(COMMITTED_MP_RUN / "config.json", no_policy / "config.json")
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "config.json").write_text("{not json")
    not_hmp = tmp_path / "not_hmp"
    not_hmp.mkdir()
    (not_hmp / "config.json").write_text(json.dumps({"seed": 0}))
    for bad, message in [(ddpg, "a run of method 'mps' is needed, this one's is 'ddpg'"), (no_policy, "no policy here"),
                         (tmp_path / "missing", "not a run directory"), (corrupt, "unreadable"),
                         (not_hmp, "not an hmp run configuration")]:
        with pytest.raises(SystemExit, match=f"^error: .*{message}"):
            mod.main([str(COMMITTED_MP_RUN), str(bad), "--episodes", "1"])
    assert called == []
