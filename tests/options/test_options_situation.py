"""Opt-in MP-manager experiments (issue 12) against known answers: the SITUATION termination, the
manager settings' checks, and stage-end checkpoints kept from pruning."""

from types import SimpleNamespace

import numpy as np
import pytest

from hmp.hrl.manager import ManagerConfig
from hmp.options import TerminationKind
from hmp.options.option import Option


def fake(inside):
    """Just what ``Option.is_terminal`` reads: a termination kind and an initiation test."""
    return SimpleNamespace(termination=TerminationKind.SITUATION, initiation=lambda s: bool(inside(s)))


def test_a_situation_option_ends_only_outside_its_own_set_and_inside_another():
    own = fake(lambda s: s[0] < 10)  # its situation: x < 10
    other = fake(lambda s: s[0] > 5)  # another MP covers x > 5
    states = {2.0: False, 7.0: False, 12.0: True}  # inside own (also other's): runs on; outside own, in other: ends
    for x, ends in states.items():
        s = np.array([x] + [0.0] * 7)
        assert Option.is_terminal(own, s, False, [own, other]) is ends, x
    nowhere = np.array([20.0] + [0.0] * 7)
    assert Option.is_terminal(own, nowhere, False, [own]) is False  # no other MP there: it keeps driving
    assert Option.is_terminal(own, np.zeros(8), True, [own, other]) is True  # the goal always ends it


@pytest.mark.parametrize("bad", [{"novelty_termination": "sometimes"}, {"novelty_k_steps": 0},
                                 {"grow_radius": 0.0}, {"grow_min_new": 0}, {"novelty_cooldown_episodes": -1}])
def test_manager_settings_reject_bad_values(bad):
    with pytest.raises(ValueError):
        ManagerConfig(**bad)


def test_stage_end_checkpoints_marked_keep_survive_pruning(tmp_path):
    from hmp.experiments.rundir import Checkpoints

    ck = Checkpoints(tmp_path / "checkpoints")
    save = lambda d: d.mkdir(parents=True)  # noqa: E731
    ck.save(400, save, {}, keep=True)
    ck.save(450, save, {})
    ck.save(500, save, {})
    assert sorted(p.name for p in ck.dir.glob("ckpt-*")) == ["ckpt-000400", "ckpt-000500"]
    assert ck.latest().name == "ckpt-000500"


def test_the_termination_rule_is_one_truth_table_for_states_and_batches():
    """``TerminationKind.ends`` over every (own, parent, others) membership, as bools and as one batch."""
    rows = [(o, p, x) for o in (False, True) for p in (False, True) for x in (False, True)]
    expected = {
        TerminationKind.GOAL: lambda o, p, x: False,  # only the goal event ends it
        TerminationKind.PARENT: lambda o, p, x: p,
        TerminationKind.COVERED: lambda o, p, x: x,
        TerminationKind.SITUATION: lambda o, p, x: x and not o,
    }
    own, parent, others = (np.array(c) for c in zip(*rows))
    for kind, rule in expected.items():
        want = [rule(*r) for r in rows]
        assert [bool(kind.ends(*r)) for r in rows] == want, kind
        assert kind.ends(own, parent, others).tolist() == want, kind
