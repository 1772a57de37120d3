"""A profile's ``agents`` entry changes a method's settings: built into the method's settings dataclass
once, at load (kept through pickling), merged through ``extends``, recorded in config.json, and the same
run as passing that config by hand."""

import dataclasses
import json

import pandas as pd
import pytest

from hmp.experiments import load_profile, run_one
from hmp.experiments.methods import agent_config
from hmp.experiments.profile import ProfileError
from hmp.config import config_replace


def _write(tmp_path, text, name="p.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_config_replace_changes_only_the_named_keys():
    from hmp.hrl import HierarchicalConfig

    base = HierarchicalConfig()
    cfg = config_replace(base, {"mp_schedule": {"train_every_steps": 5}, "mp_epsilon": {"end": 0.1},
                                "manager": {"max_mps": 7}})
    assert cfg.mp_schedule.train_every_steps == 5 and cfg.manager.max_mps == 7
    assert cfg.mp_schedule.gradient_steps == base.mp_schedule.gradient_steps
    assert cfg.fallback_schedule == base.fallback_schedule
    # the nested instance keeps its other values (not EpsilonConfig's class defaults)
    assert cfg.mp_epsilon == dataclasses.replace(base.mp_epsilon, end=0.1)
    assert cfg.manager.novelty_window == base.manager.novelty_window
    assert cfg.chain == base.chain
    with pytest.raises(ValueError, match=r"manager: unknown key\(s\) \['max_mp'\]"):
        config_replace(base, {"manager": {"max_mp": 7}})


def test_check_choice_names_the_field_and_every_allowed_value():
    from hmp.config import check_choice
    from hmp.hrl import HierarchicalConfig

    cfg = HierarchicalConfig()
    check_choice(cfg, "mp_critic", ("own", "fallback"))  # the default is allowed: no error
    with pytest.raises(ValueError, match=r"^HierarchicalConfig\.mp_critic must be 'fallback'$"):
        check_choice(cfg, "mp_critic", ("fallback",))
    with pytest.raises(ValueError, match=r"^HierarchicalConfig\.fallback_update_mode must be 'always' or 'uncovered'$"):
        HierarchicalConfig(fallback_update_mode="sometimes")


def test_agents_entry_is_validated_and_merged_through_extends(tmp_path):
    base = _write(tmp_path, "extends: tiny\nagents: {mps: {max_mp_updates_per_step: 5}, "
                  "ddpg: {schedule: {train_every_steps: 2}}}\n", "base.yaml")
    child = _write(tmp_path, f"extends: {base}\nagents: {{mps: {{max_mp_updates_per_step: 3}}}}\n")
    p = load_profile(child)
    tiny = load_profile("tiny").agents
    assert set(tiny) == {"imitation"}  # tiny cuts the imitation bound's fit to seconds; nothing else
    assert p.agents == {"mps": {"max_mp_updates_per_step": 3}, "ddpg": {"schedule": {"train_every_steps": 2}}, **tiny}
    for text, message in [("agents: {sarsa: {}}", "unknown method 'sarsa'"),
                          ("agents: {mps: {update_every: 3}}", r"unknown key\(s\) \['update_every'\]"),
                          ("agents: [mps]", "expected a mapping"),
                          ("agents: {ddpg: {ddpg: 3}}", "ddpg.ddpg: expected a mapping, got int"),
                          ("agents: {mps: {max_mp_updates_per_step: fast}}", "expected int, got 'fast'"),
                          ("agents: {qlearning: {alpha: true}}", "expected float, got True"),
                          ("agents: {mps: {mp_schedule: {train_every_steps: 0}}}",
                           "LearnSchedule.train_every_steps must be an integer >= 1, got 0"),
                          ("agents: {ddpg: {schedule: {train_every_steps: 0}}}",
                           "LearnSchedule.train_every_steps must be an integer >= 1, got 0"),
                          ("agents: {td3: {schedule: {gradient_steps: -1}}}",
                           "LearnSchedule.gradient_steps must be an integer >= 0, got -1"),
                          ("agents: {ddpg: {schedule: {train_every_steps: 2.5}}}", "expected int, got 2.5"),
                          ("agents: {ddpg: {schedule: {every: 2}}}", r"ddpg.schedule: unknown key\(s\) \['every'\]")]:
        with pytest.raises(ProfileError, match=message):
            load_profile(_write(tmp_path, f"extends: tiny\n{text}\n", "bad.yaml"))


OLD_SPELLING = ("agents: {ddpg: {train_every_steps: 1}, td3: {train_every_steps: 2, gradient_steps: 3}, "
                "imitation: {gradient_steps: 2}, mps: {mp_schedule: {every_steps: 4}}}")
NEW_SPELLING = ("agents: {ddpg: {schedule: {train_every_steps: 1}}, td3: {schedule: {train_every_steps: 2, "
                "gradient_steps: 3}}, imitation: {schedule: {gradient_steps: 2}}, "
                "mps: {mp_schedule: {train_every_steps: 4}}}")


def test_a_profile_in_the_spelling_before_issue_43_gives_the_same_settings(tmp_path):
    """Before issue 43 flat DDPG's and TD3's learn schedule stood at the top of their settings and the MP
    agent's schedules said ``every_steps``: such a profile (a committed run's recorded one, an older YAML
    file, a --set item) builds the settings of the new spelling."""
    from hmp.rl import LearnSchedule

    old = load_profile(_write(tmp_path, f"extends: tiny\n{OLD_SPELLING}\n", "old.yaml"))
    new = load_profile(_write(tmp_path, f"extends: tiny\n{NEW_SPELLING}\n", "new.yaml"))
    for method in ("ddpg", "td3", "imitation", "mps"):
        assert old.agent_config(method) == new.agent_config(method), method
    assert old.agent_config("ddpg").schedule == LearnSchedule(train_every_steps=1, gradient_steps=1)
    assert old.agent_config("td3").schedule == LearnSchedule(train_every_steps=2, gradient_steps=3)
    assert old.agent_config("mps").mp_schedule == LearnSchedule(train_every_steps=4, gradient_steps=1)
    by_set = load_profile("tiny", ["agents.ddpg.train_every_steps=1"])
    assert by_set.agent_config("ddpg") == new.agent_config("ddpg")
    with pytest.raises(ProfileError, match=r"ddpg: train_every_steps = 1 and schedule.train_every_steps = 2"):
        load_profile(_write(tmp_path, "extends: tiny\nagents: {ddpg: {train_every_steps: 1, "
                                      "schedule: {train_every_steps: 2}}}\n", "both.yaml"))


def test_a_run_started_in_the_old_spelling_resumes_under_the_new(tmp_path):
    """check_resume compares what the profiles' ``agents`` set, not how they spell it: a run whose config.json
    records the spelling before issue 43 continues under the profile file rewritten in the new one."""
    from hmp.experiments.rundir import RunDirError
    from hmp.experiments.runner import check_resume

    old = load_profile(_write(tmp_path, f"extends: tiny\n{OLD_SPELLING}\n", "p.yaml"))
    new = load_profile(_write(tmp_path, f"extends: tiny\n{NEW_SPELLING}\n", "p.yaml"))
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "config.json").write_text(json.dumps({"method": "ddpg", "seed": 0, "profile": old.to_dict()}))
    check_resume(tmp_path / "run", "ddpg", 0, new, None)
    other = load_profile(_write(tmp_path, "extends: tiny\nagents: {ddpg: {schedule: {train_every_steps: 2}}}\n",
                                "p.yaml"))
    with pytest.raises(RunDirError, match="with other agents than"):
        check_resume(tmp_path / "run", "ddpg", 0, other, None)


def test_a_profile_holds_each_methods_settings_and_pickles_with_them(tmp_path, monkeypatch):
    import pickle

    from hmp.experiments import profile as profile_module

    p = load_profile(_write(tmp_path, "extends: tiny\nagents: {mps: {mp_schedule: {train_every_steps: 3}}, "
                                      "ddpg: {schedule: {train_every_steps: 2}}}\n"))
    assert p.agent_config("mps") == agent_config("mps", {"mp_schedule": {"train_every_steps": 3}})
    assert p.agent_config("ddpg").schedule.train_every_steps == 2
    assert p.agent_config("td3") == agent_config("td3")  # no entry: hmp's defaults
    assert "agent_configs" not in p.to_dict() and p.to_dict()["agents"] == p.agents  # config.json keeps the overrides

    def rebuilt(*_):
        raise AssertionError("the settings were built again")

    monkeypatch.setattr(profile_module, "agent_config", rebuilt)
    copy = pickle.loads(pickle.dumps(p))  # as the process pool and Ray hand it to a worker
    assert copy == p and copy.agent_configs == p.agent_configs


def test_a_profile_override_is_the_run_the_same_config_by_hand_gives(tmp_path, monkeypatch):
    from hmp.experiments import methods
    from hmp.hrl import HierarchicalAgent

    profile = load_profile(_write(tmp_path, "extends: tiny\nagents: {mps: {fallback_schedule: {train_every_steps: 2}}}\n"))

    def rebuilt(*_):
        raise AssertionError("the runner built the settings again instead of using the profile's")

    with monkeypatch.context() as m:
        m.setattr(methods, "agent_config", rebuilt)
        by_profile = run_one("mps", 0, profile, tmp_path / "profile", stop_after=3)
    cfg = agent_config("mps", {"fallback_schedule": {"train_every_steps": 2}})
    by_hand = run_one("mps", 0, load_profile("tiny"), tmp_path / "hand", stop_after=3,
                      agent_factory=lambda env, seed: HierarchicalAgent.from_env(env, cfg, seed))
    recorded = json.loads((by_profile / "config.json").read_text())
    assert recorded["agent_config"]["fallback_schedule"] == {"train_every_steps": 2, "gradient_steps": 1}
    assert recorded["profile"]["agents"] == {"mps": {"fallback_schedule": {"train_every_steps": 2}},
                                             **load_profile("tiny").agents}
    a, b = pd.read_csv(by_profile / "metrics.csv"), pd.read_csv(by_hand / "metrics.csv")
    assert len(a) == 3
    pd.testing.assert_frame_equal(a, b)


def test_cli_reports_a_bad_agents_entry_without_a_traceback(tmp_path):
    bad = _write(tmp_path, "extends: tiny\nagents: {mps: {max_mps: 3}}\n")
    from typer.testing import CliRunner

    from cli_helpers import one_error_line
    from hmp.cli import app

    one_error_line(CliRunner().invoke(app, ["train", "--profile", bad, "--out", str(tmp_path / "r")]),
                   "unknown key(s) ['max_mps']")
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("entry, message", [
    ("{manager: {fallback: {kind: sac}}}", "mps.manager.fallback.kind must be one of ['ddpg', 'td3'], got 'sac'"),
    ("{manager: {fallback: td3}, cloning_margin: 0.1}",
     "HierarchicalConfig: cloning_margin needs manager.fallback.kind 'ddpg', got 'td3'"),
])
def test_a_bad_base_learner_of_the_mp_agent_is_one_line_naming_it(tmp_path, entry, message):
    bad = _write(tmp_path, f"extends: tiny\nagents: {{mps: {entry}}}\n")
    with pytest.raises(ProfileError) as exc:
        load_profile(bad)
    assert str(exc.value).endswith(message) and "\n" not in str(exc.value)


def test_the_mp_agent_on_td3_is_a_profile_setting_that_keeps_the_rest(tmp_path):
    from hmp.rl import TD3Config

    p = load_profile(_write(tmp_path, "extends: tiny\nagents: {mps: {manager: {fallback: {kind: td3, policy_delay: 3}}}}\n"))
    cfg = p.agent_config("mps")
    assert cfg.manager.fallback.settings == TD3Config(policy_delay=3)
    assert cfg.manager == dataclasses.replace(load_profile("tiny").agent_config("mps").manager, fallback=cfg.manager.fallback)


def test_probe_episodes_by_method_is_validated_and_inherited(tmp_path):
    p = load_profile(_write(tmp_path, "extends: tiny\nprobe_episodes: 4\nprobe_episodes_by_method: {qlearning: 1}\n"))
    assert (p.probes_for("qlearning"), p.probes_for("ddpg"), p.probes_for("mps")) == (1, 4, 4)
    child = load_profile(_write(tmp_path, f"extends: {tmp_path / 'p.yaml'}\nseeds: 1\n", "child.yaml"))
    assert child.probe_episodes_by_method == {"qlearning": 1}
    assert load_profile("tiny").probe_episodes_by_method == {}
    for bad, match in [("{qlerning: 1}", "qlerning"), ("{qlearning: -1}", ">= 0"), ("[1, 2]", "mapping")]:
        with pytest.raises(ProfileError, match=match):
            load_profile(_write(tmp_path, f"extends: tiny\nprobe_episodes_by_method: {bad}\n", "bad.yaml"))
