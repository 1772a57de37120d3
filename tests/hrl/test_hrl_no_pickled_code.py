"""The MP agent's checkpoint with a library of MPs never runs code (issue 27): a pickle payload in any of
its files (agent.json, fallback.pt, ddqn.pt, the buffers, library.json and each MP's policy.pt,
classifier.npz, samples.npz, buffer.npz) gives the one-line corrupt-checkpoint error naming the file, and
the payload's marker never appears. Run directories of every method: tests/test_no_pickled_code.py."""

import json
import shutil

from hmp.baselines import CheckpointError
from hmp.hrl import HierarchicalAgent
from hmp.experiments.rundir import load_checkpoint
from pickle_payload import PLANTABLE, plant

import pytest


def test_a_payload_in_any_file_of_an_mp_checkpoint_is_refused(plain_agent_dir, tmp_path):
    files = sorted(p.relative_to(plain_agent_dir) for p in plain_agent_dir.rglob("*")
                   if p.is_file() and p.suffix in PLANTABLE)
    assert any(r.parts[0] == "library" and r.name == "policy.pt" for r in files), files  # MPs are there
    assert {r.suffix for r in files} == {".pt", ".npz", ".json"} | ({".npy"} & {r.suffix for r in files})
    for i, rel in enumerate(files):
        ckpt = tmp_path / f"case{i}"
        shutil.copytree(plain_agent_dir, ckpt / "agent")
        (ckpt / "runner.json").write_text(json.dumps({"next_epoch": 1}))
        marker = tmp_path / f"marker{i}"
        plant(ckpt / "agent" / rel, marker)
        with pytest.raises(CheckpointError) as e:
            load_checkpoint(HierarchicalAgent, ckpt)
        msg = str(e.value)
        assert "\n" not in msg and rel.name in msg and ("corrupt" in msg or "refused" in msg), (rel, msg)
        assert not marker.exists(), f"{rel}: the payload ran"
