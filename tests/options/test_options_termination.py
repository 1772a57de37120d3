"""The manager settings' checks, stage-end checkpoints kept from pruning, and the termination rule as
one truth table."""

import numpy as np
import pytest

from hmp.hrl.manager import ManagerConfig
from hmp.options import TerminationKind


@pytest.mark.parametrize("bad", [{"grow_radius": 0.0}, {"grow_min_new": 0}, {"novelty_cooldown_episodes": -1}])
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
    """``TerminationKind.ends`` over every (parent, others) membership, as bools and as one batch."""
    rows = [(p, x) for p in (False, True) for x in (False, True)]
    expected = {
        TerminationKind.GOAL: lambda p, x: False,  # only the goal event ends it
        TerminationKind.PARENT: lambda p, x: p,
        TerminationKind.COVERED: lambda p, x: x,
    }
    parent, others = (np.array(c) for c in zip(*rows))
    for kind, rule in expected.items():
        want = [rule(*r) for r in rows]
        assert [bool(kind.ends(*r)) for r in rows] == want, kind
        assert kind.ends(parent, others).tolist() == want, kind
    assert set(expected) == set(TerminationKind)
