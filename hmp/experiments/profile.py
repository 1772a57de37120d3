"""Protocol profiles (DESIGN §6): data files in ``experiments/profiles/``, not code.

A profile lists the env id (``env``, default ``hmp/Intersection-v1``), the stages (name, epochs, whether
the agent learns, subtask presence), seeds, methods, checkpoint interval, how many evaluation episodes
to record, and the stage-end probes (``probe_episodes`` per task, ``record_probe_episodes`` saved;
``hmp.experiments.probes``; ``probe_episodes_by_method`` gives a method its own count, e.g. Q-learning,
whose learning costs nothing beside the env, so that probes stay a small share of every run). ``extends: full`` plus ``epoch_scale``
derives a shorter profile from the paper's schedule; ``max_steps`` overrides the 1000-step episode cap.
``epoch_seed_offset`` shifts the env seeds: global epoch ``e`` resets with the seed of epoch ``e + offset``,
so a profile without the offline stages (``direct.yaml``: offset 1600) draws the same test-stage and
evaluation episodes as ``full`` does.
``agents`` changes a method's settings from hmp's defaults, e.g. ``agents: {mps: {mp_schedule:
{train_every_steps: 4}}}`` (keys are the fields of ``HierarchicalConfig``, ``FlatDDPGConfig``, ``FlatTD3Config`` or ``TabularQConfig``; a nested
mapping changes only the keys it names; a profile that extends another merges per method). The Profile
keeps them as written (``agents``, what a run's config.json records) and holds each method's settings
dataclass built from them once, when it is made (``agent_config(method)``), so that the runner and every
worker it is pickled to use that object instead of validating the overrides again.
``greedy_evals: {every_test_epochs: 100, episodes: 40, episodes_by_method: {qlearning: 15}}`` turns on the
greedy checkpoint evaluations of the test stage (``hmp.experiments.greedy_evals``); absent or ``null``:
none. A profile that extends another changes only the keys it names there.
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from hmp.config import yaml_problem

from hmp.registration import DEFAULT_ENV_ID, ENVS

from .greedy_evals import TEST_STAGE
from .methods import METHODS, agent_config, default_config

PROFILE_DIR = Path(__file__).resolve().parents[2] / "experiments" / "profiles"
DEFAULT_ENV = DEFAULT_ENV_ID
V0_ENV = "hmp/Intersection-v0"  # what a profile or run saved before env ids were recorded ran on


class ProfileError(ValueError):
    pass


@dataclass(frozen=True)
class Stage:
    name: str
    epochs: int
    learn: bool
    presence: dict[str, float]


@dataclass(frozen=True)
class GreedyEvals:
    """Greedy checkpoint evaluations (hmp.experiments.greedy_evals): after every ``every_test_epochs`` test
    epochs, ``episodes`` greedy episodes on the evaluation setting (``episodes_by_method``: a method's own)."""

    every_test_epochs: int
    episodes: int
    episodes_by_method: dict[str, int] = field(default_factory=dict)

    def episodes_for(self, method: str) -> int:
        return int(self.episodes_by_method.get(method, self.episodes))


@dataclass(frozen=True)
class Profile:
    name: str
    stages: tuple[Stage, ...]
    seeds: int
    methods: tuple[str, ...]
    checkpoint_every: int
    record_eval_episodes: int
    max_steps: int = 1000
    agents: dict[str, dict] = field(default_factory=dict)  # method -> settings overrides (module doc)
    env: str = DEFAULT_ENV  # the Gymnasium id whose scenario the runs use
    probe_episodes: int = 0  # per probe task at the end of each learning stage (hmp.experiments.probes); 0: none
    record_probe_episodes: int = 0  # of each subtask probe after the last two learning stages, saved for replay
    keep_stage_checkpoints: bool = False  # keep the checkpoint of every stage end (pilots reload them)
    probe_episodes_by_method: dict[str, int] = field(default_factory=dict)  # method -> its own probe_episodes
    greedy_evals: GreedyEvals | None = None  # greedy checkpoint evaluations in the test stage; None: none
    epoch_seed_offset: int = 0  # epoch e resets the env with the seed of epoch e + offset (module doc)
    overrides: tuple[str, ...] = ()  # the command line's `--set key=value` items this profile was made with
    # method -> its settings dataclass: ``agents``' overrides on hmp's defaults, built in __post_init__ (an
    # override the settings reject raises ProfileError there); not recorded: to_dict keeps ``agents``
    agent_configs: dict[str, Any] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "agent_configs", _agent_configs(self.agents))
        object.__setattr__(self, "agents", {str(m): dict(o or {}) for m, o in self.agents.items()})

    def agent_config(self, method: str):
        """``method``'s settings dataclass (:func:`hmp.experiments.methods.agent_config` of its ``agents``
        entry, built when the profile was made); hmp's defaults for a method the profile does not change."""
        config = self.agent_configs.get(method)
        return default_config(method) if config is None else config

    def probes_for(self, method: str) -> int:
        """Probe episodes per task for ``method``: its entry in ``probe_episodes_by_method``, else
        ``probe_episodes``."""
        return int(self.probe_episodes_by_method.get(method, self.probe_episodes))

    def greedy_episodes_for(self, method: str) -> int:
        """Greedy checkpoint-evaluation episodes per point for ``method``; 0 where none is due (no
        ``greedy_evals``, or a test stage shorter than their spacing)."""
        g = self.greedy_evals
        test_epochs = sum(s.epochs for s in self.stages if s.name == TEST_STAGE)
        return 0 if g is None or test_epochs < g.every_test_epochs else g.episodes_for(method)

    @property
    def total_epochs(self) -> int:
        return sum(s.epochs for s in self.stages)

    def stage_at(self, epoch: int) -> tuple[Stage, int]:
        """The stage of a global epoch index and the epoch's index within it."""
        for s in self.stages:
            if epoch < s.epochs:
                return s, epoch
            epoch -= s.epochs
        raise IndexError(epoch)

    def stage_start(self, name: str) -> int:
        start = 0
        for s in self.stages:
            if s.name == name:
                return start
            start += s.epochs
        raise KeyError(name)

    def to_dict(self) -> dict:
        """Plain data, as config.json records it: ``agents`` holds the overrides, not the configs built from them."""
        d = asdict(self)
        del d["agent_configs"]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Profile":
        """The inverse of :meth:`to_dict` (a run directory's config.json holds the resolved profile)."""
        return cls(name=d["name"], stages=tuple(Stage(**s) for s in d["stages"]), seeds=int(d["seeds"]),
                   methods=tuple(d["methods"]), checkpoint_every=int(d["checkpoint_every"]),
                   record_eval_episodes=int(d["record_eval_episodes"]), max_steps=int(d["max_steps"]),
                   agents=dict(d.get("agents") or {}), env=str(d.get("env", V0_ENV)),
                   probe_episodes=int(d.get("probe_episodes", 0)), record_probe_episodes=int(d.get("record_probe_episodes", 0)),
                   keep_stage_checkpoints=bool(d.get("keep_stage_checkpoints", False)),
                   probe_episodes_by_method={str(m): int(n) for m, n in (d.get("probe_episodes_by_method") or {}).items()},
                   greedy_evals=None if d.get("greedy_evals") is None else GreedyEvals(**d["greedy_evals"]),
                   epoch_seed_offset=int(d.get("epoch_seed_offset", 0)), overrides=tuple(d.get("overrides") or ()))


_KEYS = {"extends", "seeds", "methods", "checkpoint_every", "record_eval_episodes", "stages", "epoch_scale",
         "max_steps", "agents", "env", "probe_episodes", "record_probe_episodes", "keep_stage_checkpoints",
         "probe_episodes_by_method", "greedy_evals", "epoch_seed_offset"}
_GREEDY_KEYS = ("every_test_epochs", "episodes", "episodes_by_method")


def available_profiles() -> list[str]:
    return sorted(p.stem for p in PROFILE_DIR.glob("*.yaml"))


# the type of each scalar key (what a YAML value or a `--set` value must be); "number": an int or a float
_TYPES = {"extends": str, "seeds": int, "checkpoint_every": int, "record_eval_episodes": int, "epoch_scale": "number",
          "max_steps": int, "env": str, "probe_episodes": int, "record_probe_episodes": int,
          "keep_stage_checkpoints": bool, "epoch_seed_offset": int}
_REQUIRED = ("stages", "seeds", "methods", "checkpoint_every")
_STAGE_KEYS = {"name": str, "epochs": int, "learn": bool, "presence": dict}
_TYPE_NAMES = {int: "an integer", bool: "true or false", str: "a string", dict: "a mapping", "number": "a number"}


def _type_ok(value, kind) -> bool:
    if kind == "number":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, kind)


def _expect(where: str, value, kind) -> None:
    if not _type_ok(value, kind):
        raise ProfileError(f"{where}: expected {_TYPE_NAMES[kind]}, got {value!r}")


def parse_overrides(items: list[str] | tuple[str, ...] | None) -> dict[str, Any]:
    """``--set key=value`` items as ``{dotted key: value}``; the value is read as YAML (``3``, ``0.1``,
    ``true``, ``[1, 2]``), a number in any notation Python reads (``3e-4``) as a float. Raises
    :class:`ProfileError` naming the item for one without ``=`` or with a key no profile has."""
    out: dict[str, Any] = {}
    for item in items or ():
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise ProfileError(f"--set {item!r}: expected key=value, e.g. --set seeds=3 or "
                               "--set agents.ddpg.ddpg.actor_lr=3e-4")
        top = key.split(".")[0]
        settable = sorted(_KEYS - {"extends"})
        if top not in settable:
            raise ProfileError(f"--set {item}: unknown key {top!r}; profile keys: {settable}")
        try:
            value = yaml.safe_load(text) if text.strip() else ""
        except yaml.YAMLError as exc:
            raise ProfileError(f"--set {item}: the value is not valid YAML ({yaml_problem(exc)})") from None
        if isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                pass
        if top in _TYPES and "." not in key:
            try:
                _expect(f"--set {item}: {key}", value, _TYPES[top])
            except ProfileError:
                raise
        elif top in _TYPES:
            raise ProfileError(f"--set {item}: {top} is {_TYPE_NAMES[_TYPES[top]]}, it has no keys inside")
        if top == "agents":
            parts = key.split(".")
            if len(parts) < 3 or parts[1] not in METHODS:
                raise ProfileError(f"--set {item}: expected agents.<method>.<setting>[.<setting>...] with a method "
                                   f"from {list(METHODS)}")
            nested: Any = value
            for part in reversed(parts[2:]):
                nested = {part: nested}
            try:
                agent_config(parts[1], nested)
            except ValueError as exc:
                raise ProfileError(f"--set {item}: {exc}") from None
        out[key] = value
    return out


def _apply_overrides(merged: dict, overrides: dict[str, Any]) -> dict:
    merged = copy.deepcopy(merged)
    for key, value in overrides.items():
        parts = key.split(".")
        node = merged
        for i, part in enumerate(parts[:-1]):
            nxt = node.get(part) if isinstance(node, dict) else None
            if isinstance(node, list) and part.isdigit() and int(part) < len(node):
                nxt = node[int(part)]
            elif isinstance(node, list):
                raise ProfileError(f"--set {key}={value}: {'.'.join(parts[:i + 1])}: no such item (the list has "
                                   f"{len(node)})")
            if nxt is None:
                nxt = {}
                node[part] = nxt
            node = nxt
        last = parts[-1]
        if isinstance(node, list):
            if not (last.isdigit() and int(last) < len(node)):
                raise ProfileError(f"--set {key}={value}: {key}: no such item (the list has {len(node)})")
            node[int(last)] = value
        else:
            node[last] = value
    return merged


def load_profile(name_or_path: str, overrides: list[str] | tuple[str, ...] | None = None) -> Profile:
    """The profile ``name_or_path`` (a name in experiments/profiles/ or a YAML file), with the ``--set
    key=value`` items of ``overrides`` put in (dotted paths into the profile, checked as a YAML value
    would be; recorded in the Profile's ``overrides``). Every problem is a :class:`ProfileError`, one line
    that names the file and the key."""
    sets = parse_overrides(overrides)
    profile = _load_profile(name_or_path, sets)
    if overrides:
        profile = replace(profile, overrides=tuple(overrides))
    return profile


def _load_profile(name_or_path: str, sets: dict[str, Any] | None = None) -> Profile:
    """The profile file (read, merged over the one it extends, ``sets`` put in), checked and made a Profile."""
    path, raw = _read_profile(name_or_path)
    merged = _extended(raw)
    if sets:
        merged = _apply_overrides(merged, sets)
    scale = _check_profile(path, merged)
    try:
        return _make_profile(path, merged, scale)
    except _AgentsError as exc:  # raised by Profile.__post_init__, which does not know the file
        raise ProfileError(f"{path}: {exc}") from None
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, ProfileError):
            raise
        raise ProfileError(f"{path}: malformed profile ({type(exc).__name__}: {exc})") from None


def _read_profile(name_or_path: str) -> tuple[Path, dict]:
    """The profile file's path and its own keys, each checked against its type (before a base profile's
    are merged in)."""
    path = Path(name_or_path)
    if not path.suffix:
        path = PROFILE_DIR / f"{name_or_path}.yaml"
    if not path.is_file():
        raise ProfileError(f"unknown profile {name_or_path!r}: choose one of {available_profiles()} or give a YAML file")
    try:
        raw = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ProfileError(f"{path}: not valid YAML ({yaml_problem(exc)})") from None
    if not isinstance(raw, dict):
        raise ProfileError(f"{path}: expected a mapping of profile keys ({sorted(_KEYS)}), got {type(raw).__name__}")
    if set(raw) - _KEYS:
        raise ProfileError(f"{path}: unknown key(s) {sorted(set(raw) - _KEYS)}; known: {sorted(_KEYS)}")
    for key, kind in _TYPES.items():
        if key in raw:
            _expect(f"{path}: {key}", raw[key], kind)
    return path, raw


def _extended(raw: dict) -> dict:
    """The profile's keys over those of the profile it ``extends`` (``agents`` merged per method,
    ``greedy_evals`` per key); a profile that extends none as it is."""
    if "extends" not in raw:
        return dict(raw)
    base = _load_profile(raw["extends"]).to_dict()
    base.pop("overrides", None)
    base["stages"] = [dict(s) for s in base["stages"]]
    merged = {**base, **{k: v for k, v in raw.items() if k != "extends"}}
    if isinstance(raw.get("agents"), dict):  # merged per method; anything else fails validation below
        merged["agents"] = {**base["agents"], **raw["agents"]}
    if isinstance(raw.get("greedy_evals"), dict) and base.get("greedy_evals"):  # merged per key
        merged["greedy_evals"] = {**base["greedy_evals"], **raw["greedy_evals"]}
    return merged


def _check_profile(path: Path, merged: dict) -> float:
    """Check the merged profile's keys, stages and methods; takes ``epoch_scale`` (returned) and ``name`` out."""
    missing = [k for k in _REQUIRED if k not in merged]
    if missing:
        raise ProfileError(f"{path}: missing key(s) {missing}; a profile names them or extends one that does "
                           "(e.g. `extends: full`)")
    scale = merged.pop("epoch_scale", 1.0)
    _expect(f"{path}: epoch_scale", scale, "number")
    if not scale > 0:
        raise ProfileError(f"{path}: epoch_scale: expected a number > 0, got {scale!r}")
    merged.pop("name", None)
    for key in ("seeds", "checkpoint_every", "max_steps"):
        if key in merged:
            _expect(f"{path}: {key}", merged[key], int)
            if merged[key] < 1:
                raise ProfileError(f"{path}: {key}: expected an integer >= 1, got {merged[key]!r}")
    _check_stages(path, merged["stages"])
    if not isinstance(merged["methods"], (list, tuple)) or not all(isinstance(m, str) for m in merged["methods"]):
        raise ProfileError(f"{path}: methods: expected a list of method names from {list(METHODS)}, "
                           f"got {merged['methods']!r}")
    return scale


def _check_stages(path: Path, stages) -> None:
    """Each stage a mapping with exactly the stage keys, each of its type."""
    if not isinstance(stages, list) or not stages:
        raise ProfileError(f"{path}: stages: expected a non-empty list of stages (name, epochs, learn, presence), "
                           f"got {stages!r}")
    for i, st in enumerate(stages):
        if not isinstance(st, dict):
            raise ProfileError(f"{path}: stages[{i}]: expected a mapping with keys {list(_STAGE_KEYS)}, got {st!r}")
        unknown, lacking = set(st) - set(_STAGE_KEYS), [k for k in _STAGE_KEYS if k not in st]
        if unknown or lacking:
            raise ProfileError(f"{path}: stages[{i}]: " + "; ".join(
                ([f"unknown key(s) {sorted(unknown)}"] if unknown else []) + ([f"missing {lacking}"] if lacking else []))
                + f"; keys: {list(_STAGE_KEYS)}")
        for k, kind in _STAGE_KEYS.items():
            _expect(f"{path}: stages[{i}].{k}", st[k], kind)
        for sub, pr in st["presence"].items():
            _expect(f"{path}: stages[{i}].presence.{sub}", pr, "number")


def _make_profile(path: Path, merged: dict, scale: float) -> Profile:
    """The Profile of a checked, merged profile, its stages' epochs scaled by ``scale``."""
    stages = tuple(Stage(name=str(s["name"]), epochs=max(1, math.ceil(int(s["epochs"]) * scale)),
                         learn=bool(s["learn"]), presence={k: float(v) for k, v in s["presence"].items()})
                   for s in merged["stages"])
    methods = tuple(merged["methods"])
    bad = set(methods) - set(METHODS)
    if bad:
        raise ProfileError(f"{path}: methods: unknown {sorted(bad)}; known: {list(METHODS)}")
    agents = _agents(path, merged.get("agents"))
    env = str(merged.get("env", DEFAULT_ENV))
    if env not in ENVS:
        raise ProfileError(f"{path}: env: unknown id {env!r}; known: {list(ENVS)}")
    probes = _probe_counts(path, merged)
    offset = int(merged.get("epoch_seed_offset", 0))
    if offset < 0:
        raise ProfileError(f"{path}: epoch_seed_offset must be >= 0, got {offset}")
    return Profile(name=path.stem, stages=stages, seeds=int(merged["seeds"]), methods=methods,
                   checkpoint_every=int(merged["checkpoint_every"]),
                   record_eval_episodes=int(merged.get("record_eval_episodes", 0)),
                   max_steps=int(merged.get("max_steps", 1000)), agents=agents, env=env,
                   keep_stage_checkpoints=bool(merged.get("keep_stage_checkpoints", False)),
                   greedy_evals=_greedy_evals(path, merged.get("greedy_evals")), epoch_seed_offset=offset,
                   **probes)


def _probe_counts(path: Path, merged: dict) -> dict:
    """The stage-end probes' episode counts: ``probe_episodes``, ``record_probe_episodes`` and
    ``probe_episodes_by_method``, each checked to be >= 0."""
    probes = {k: int(merged.get(k, 0)) for k in ("probe_episodes", "record_probe_episodes")}
    if min(probes.values()) < 0:
        raise ProfileError(f"{path}: probe_episodes and record_probe_episodes must be >= 0, got {probes}")
    by_method = merged.get("probe_episodes_by_method") or {}
    if not isinstance(by_method, dict) or set(by_method) - set(METHODS):
        raise ProfileError(f"{path}: probe_episodes_by_method: expected a mapping of method -> episodes "
                           f"with methods from {list(METHODS)}, got {by_method!r}")
    probes["probe_episodes_by_method"] = {str(m): int(n) for m, n in by_method.items()}
    if any(n < 0 for n in probes["probe_episodes_by_method"].values()):
        raise ProfileError(f"{path}: probe_episodes_by_method: episodes must be >= 0, got {by_method!r}")
    return probes


class _AgentsError(ProfileError):
    """An ``agents`` entry that its method's settings reject, found while the Profile is made."""


def _agents(path: Path, agents) -> dict:
    """A profile's ``agents`` mapping, checked to be one (Profile builds each method's settings from it)."""
    if not agents:
        return {}
    if not isinstance(agents, dict):
        raise ProfileError(f"{path}: agents: expected a mapping of method -> settings, got {type(agents).__name__}")
    return agents


def _agent_configs(agents: dict) -> dict[str, Any]:
    """Each method's settings dataclass from its ``agents`` overrides (``methods.agent_config``)."""
    configs = {}
    for method, overrides in agents.items():
        try:  # an unknown method fails here too (methods.default_config)
            configs[str(method)] = agent_config(method, overrides)
        except ValueError as exc:
            raise _AgentsError(f"agents: {exc}") from None
    return configs


def _greedy_evals(path: Path, raw) -> GreedyEvals | None:
    """Validate a profile's ``greedy_evals`` mapping (None or absent: off)."""
    if raw is None:
        return None
    where = f"{path}: greedy_evals"
    if not isinstance(raw, dict):
        raise ProfileError(f"{where}: expected a mapping with keys {list(_GREEDY_KEYS)} (or null), got {raw!r}")
    unknown, missing = set(raw) - set(_GREEDY_KEYS), {"every_test_epochs", "episodes"} - set(raw)
    if unknown or missing:
        raise ProfileError(f"{where}: " + "; ".join(
            ([f"unknown key(s) {sorted(unknown)}"] if unknown else []) + ([f"missing {sorted(missing)}"] if missing else []))
            + f"; keys: {list(_GREEDY_KEYS)}")

    def count(value, what: str, least: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ProfileError(f"{where}: {what} must be an integer >= {least}, got {value!r}")
        return value

    by_method = raw.get("episodes_by_method") or {}
    if not isinstance(by_method, dict) or set(by_method) - set(METHODS):
        raise ProfileError(f"{where}: episodes_by_method: expected a mapping of method -> episodes with methods "
                           f"from {list(METHODS)}, got {by_method!r}")
    return GreedyEvals(every_test_epochs=count(raw["every_test_epochs"], "every_test_epochs", 1),
                       episodes=count(raw["episodes"], "episodes", 0),
                       episodes_by_method={str(m): count(n, f"episodes_by_method.{m}", 0) for m, n in by_method.items()})
