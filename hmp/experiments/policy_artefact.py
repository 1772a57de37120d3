"""A run's trained agent as an artefact (``<run>/policy/``), as rl-baselines3-zoo publishes its agents:
only what acting needs, with no replay memories and no optimiser state, so that it can be committed and
evaluated, replayed and inspected from a fresh clone.

    <run>/policy/policy.json   manifest: format, method, seed, env id, scenario, where it came from (the
                               checkpoint, its next epoch, whether the run had finished, code version),
                               the agent's settings, and every file's size and sha256
    ...                        the method's files: ``actor.pt`` (flat DDPG, TD3, SAC: the online actor),
                               ``q_table.npz`` (tabular Q), ``mp_policy.json`` + ``actors.pt`` +
                               ``classifiers.npz`` (MPs: hmp.hrl.policy), ``reference.json`` (a reference
                               driver's settings)

The runner writes it at the end of a run (before ``DONE``); :func:`export_run` makes it from a run's
latest checkpoint (``hmp policy export``), for runs that finished before policies existed.
:func:`load_policy` checks every file against the manifest and returns an :class:`ActingPolicy`: it acts
greedily exactly as the trained agent did (tested), and refuses to explore or learn.

The agent packages (``hmp.baselines``, ``hmp.hrl``: torch; ``hmp.reference``: libsumo) are imported
when a policy of theirs is written or loaded, so that ``hmp policy verify`` and ``hmp --help`` load
neither.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from hmp.agent_interface import Agent
from hmp.files import UnsafeOrCorruptFile, one_line
from hmp.paths import repo_relative

from .methods import FLAT_ACTOR_CRITICS, METHODS, make_agent_class
from .rundir import Checkpoints, code_version, load_checkpoint

FORMAT = "hmp-policy/1"
POLICY_DIR = "policy"
MANIFEST = "policy.json"


class PolicyError(RuntimeError):
    """A policy directory that cannot be used; the message names the file and says why."""


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _kind(agent) -> str:
    """``mps``, ``reference`` (a reference driver), or the method name of an agent that writes its own artefact
    (``save_policy``/``load_policy``: the flat learners, the imitation bound, tabular Q)."""
    from hmp.hrl import HierarchicalAgent
    from hmp.reference.base import ReferenceDriver

    if isinstance(agent, HierarchicalAgent):
        return "mps"
    if isinstance(agent, ReferenceDriver):
        return "reference"
    name = getattr(agent, "name", None)
    if name in METHODS and type(agent) is make_agent_class(name) and hasattr(agent, "save_policy"):
        return name
    raise PolicyError(f"no policy format for a {type(agent).__name__} agent")


def save_policy(agent, method: str, directory: str | Path, source: dict[str, Any]) -> dict:
    """Write ``agent``'s policy to ``directory`` (replaced atomically: a temporary sibling, then a rename);
    ``source`` says where it came from (run config, checkpoint). Returns the manifest."""
    directory = Path(directory)
    directory.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=directory.parent, prefix=f".{directory.name}."))
    try:
        kind = _kind(agent)
        if kind == "mps":
            from hmp.hrl.policy import save_mp_policy

            agent_meta = save_mp_policy(agent, tmp)
        elif kind == "reference":
            agent.save(tmp)
            agent_meta = {"name": agent.name}
        else:
            agent_meta = agent.save_policy(tmp)
        files = {p.name: {"bytes": p.stat().st_size, "sha256": _sha256(p)} for p in sorted(tmp.iterdir())}
        manifest = {"format": FORMAT, "method": method, "kind": kind, **source, "agent": agent_meta, "files": files,
                    "bytes": sum(f["bytes"] for f in files.values()),
                    "exported": time.strftime("%Y-%m-%dT%H:%M:%S")}
        (tmp / MANIFEST).write_text(json.dumps(manifest, indent=2))
        if directory.exists():
            shutil.rmtree(directory)
        tmp.rename(directory)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return manifest


def read_manifest(directory: str | Path) -> dict:
    path = Path(directory) / MANIFEST
    if not path.is_file():
        raise PolicyError(f"{Path(directory)}: no policy here (no {MANIFEST}); `hmp policy export RUN` "
                          "makes one from a run's latest checkpoint")
    try:
        manifest = json.loads(path.read_text())
    except ValueError as exc:
        raise PolicyError(f"{path}: corrupt manifest ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise PolicyError(f"{path}: not an hmp policy (format {manifest.get('format') if isinstance(manifest, dict) else None!r})")
    return manifest


def verify(directory: str | Path) -> dict:
    """The manifest, after checking that every file it lists is there with its size and sha256."""
    directory = Path(directory)
    manifest = read_manifest(directory)
    for name, f in manifest["files"].items():
        p = directory / name
        if not p.is_file():
            raise PolicyError(f"{p}: missing (the manifest lists it)")
        if p.stat().st_size != f["bytes"] or _sha256(p) != f["sha256"]:
            raise PolicyError(f"{p}: changed since export (size or sha256 differs from {MANIFEST})")
    return manifest


class ActingPolicy(Agent):
    """A loaded policy behind the agent interface: greedy ``act``, ``end_episode`` and ``metrics`` as the
    trained agent's; it cannot explore or learn (it has no exploration schedule state to trust, no
    critic, no replay memory). ``manifest`` is its ``policy.json``; ``agent`` the rebuilt agent."""

    def __init__(self, agent, manifest: dict, directory: Path) -> None:
        self.agent, self.manifest, self.directory = agent, manifest, Path(directory)
        self.name = manifest["method"]

    def act(self, obs, explore: bool = False):
        if explore:
            raise ValueError(f"{self.directory}: a policy artefact acts greedily only (explore=False)")
        return self.agent.act(obs, explore=False)

    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        raise RuntimeError(f"{self.directory}: a policy artefact cannot learn (no critic, no replay memory); "
                           "continue the run from its checkpoint instead")

    def end_episode(self) -> dict:
        return self.agent.end_episode()

    def metrics(self) -> dict:
        return self.agent.metrics()

    def set_stage(self, stage: str) -> None:
        self.agent.set_stage(stage)

    def save(self, directory: str | Path) -> None:
        shutil.copytree(self.directory, directory, dirs_exist_ok=True)

    @classmethod
    def load(cls, directory: str | Path) -> "ActingPolicy":
        return load_policy(directory)

    @property
    def library(self):
        """The MP library of an MP policy (``hmp mps list``), else None."""
        return getattr(self.agent, "library", None)


def load_policy(directory: str | Path, env=None) -> ActingPolicy:
    """Load and check a policy directory; ``env`` binds a reference driver that reads the env (privileged).
    Loading a network policy sets torch to one thread, as the runs that trained it ran."""
    from hmp.baselines import CheckpointError
    from hmp.rl.weights import WeightsError

    directory = Path(directory)
    manifest = verify(directory)
    kind = manifest.get("kind")
    if kind == "mps" or kind in FLAT_ACTOR_CRITICS:
        import torch

        # runs act on one thread (DESIGN §8); more threads round matrix products differently, and a
        # trajectory that differs in the last bit of one action is another trajectory
        torch.set_num_threads(1)
    try:
        if kind == "mps":
            from hmp.hrl.policy import load_mp_policy

            agent = load_mp_policy(directory)
        elif kind in FLAT_ACTOR_CRITICS or kind == "qlearning":  # the agent's own artefact (_kind)
            agent = make_agent_class(kind).load_policy(directory, manifest["agent"])
        elif kind == "reference":
            agent = make_agent_class(manifest["method"]).load(directory)
            if env is not None and hasattr(agent, "bind"):
                agent = agent.bind(env)
        else:
            raise PolicyError(f"{directory / MANIFEST}: unknown policy kind {kind!r}")
    except (WeightsError, CheckpointError, UnsafeOrCorruptFile) as exc:
        raise PolicyError(str(exc)) from None
    except (KeyError, TypeError, ValueError, OSError) as exc:
        raise PolicyError(f"{directory}: corrupt policy ({one_line(exc)})") from None
    return ActingPolicy(agent, manifest, directory)


def run_source(run_dir: Path, checkpoint: Path | None, next_epoch: int, finished: bool) -> dict:
    """The manifest's provenance fields for a policy of ``run_dir``."""
    cfg = json.loads((run_dir / "config.json").read_text())
    return {"seed": cfg["seed"], "env": cfg.get("env"), "scenario": cfg.get("scenario"),
            "run": repo_relative(run_dir), "run_code_version": cfg.get("code_version"),
            "checkpoint": None if checkpoint is None else checkpoint.name, "next_epoch": next_epoch,
            "run_finished": finished, "exported_by": code_version()}


def run_config(run_dir: str | Path) -> dict:
    """``<run>/config.json``, or a PolicyError where ``run_dir`` is not a run directory."""
    cfg_file = Path(run_dir) / "config.json"
    if not cfg_file.is_file():
        raise PolicyError(f"{run_dir}: not a run directory (no config.json)")
    try:
        cfg = json.loads(cfg_file.read_text())
    except (OSError, ValueError) as exc:
        raise PolicyError(f"{cfg_file}: unreadable ({one_line(exc)})") from None
    if not isinstance(cfg, dict) or "method" not in cfg:
        raise PolicyError(f"{cfg_file}: not an hmp run configuration (no method)")
    return cfg


def finished_run_config(run_dir: str | Path, method: str) -> dict:
    """The configuration of a run of ``method`` that keeps a policy (``<run>/policy/``), checked before
    any work starts: a script that drives several runs' policies fails on the first bad one at once."""
    cfg = run_config(run_dir)
    if cfg["method"] != method:
        raise PolicyError(f"{run_dir}: a run of method {method!r} is needed, this one's is {cfg['method']!r}")
    read_manifest(Path(run_dir) / POLICY_DIR)
    return cfg


def export_run(run_dir: str | Path) -> dict:
    """``<run>/policy/`` from the run's latest checkpoint (``<run>/checkpoints/LATEST``); returns the manifest."""
    run_dir = Path(run_dir)
    method = run_config(run_dir)["method"]
    latest = Checkpoints(run_dir).latest()
    if latest is None:
        raise PolicyError(f"{run_dir}: no checkpoint to export (checkpoints/LATEST is missing)")
    agent, next_epoch = load_checkpoint(make_agent_class(method), latest)
    return save_policy(agent, method, run_dir / POLICY_DIR,
                       run_source(run_dir, latest, next_epoch, (run_dir / "DONE").is_file()))


__all__ = ["ActingPolicy", "FORMAT", "MANIFEST", "POLICY_DIR", "PolicyError", "export_run", "finished_run_config",
           "load_policy", "read_manifest", "run_config", "run_source", "save_policy", "verify"]
