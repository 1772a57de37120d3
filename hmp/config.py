"""Frozen-dataclass configs <-> plain dicts (JSON), with unknown keys as errors (DESIGN §8).

Generic helpers for every layer's settings (the learners in ``hmp.rl``/``hmp.baselines``/``hmp.hrl``
save and load theirs with them; ``hmp.experiments`` applies a profile's ``agents`` overrides with
:func:`config_replace`). This module imports nothing from hmp, so any package may import it.
"""

from __future__ import annotations

import dataclasses
import json
import os
import typing
from typing import Any

import numpy as np

__all__ = ["check_choice", "config_to_dict", "config_from_dict", "config_replace", "drop_retired", "move_setting",
           "json_default", "yaml_problem", "Tagged", "ANY", "RETIRED_VARIANTS_COMMIT"]

# The last commit whose code runs every pilot variant that left the core (issue 29;
# experiments/results/pilots/README.md, "Variants that left the core")
RETIRED_VARIANTS_COMMIT = "ff75e50"
ANY = object()  # drop_retired: no value of this field did anything on its own


def check_choice(cfg: Any, name: str, choices: tuple[str, ...]) -> None:
    """Refuse a string setting outside ``choices``: ``ValueError("Cls.name must be 'a', 'b' or 'c'")``."""
    if getattr(cfg, name) not in choices:
        quoted = [f"'{c}'" for c in choices]
        allowed = quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]
        raise ValueError(f"{type(cfg).__name__}.{name} must be {allowed}")


def drop_retired(d: dict, retired: dict[str, Any], where: str) -> dict:
    """``d`` (a saved config) without the fields of ``retired``: each maps a field of an earlier version to
    the value that meant "variant not used" (or :data:`ANY`). Such a field is dropped where it holds that
    value; any other value is refused (``ValueError`` at ``where``, naming the commit whose code runs it)."""
    out = dict(d)
    for name, unused in retired.items():
        if name in out:
            value = out.pop(name)
            if unused is not ANY and value != unused:
                raise ValueError(f"{where}.{name} = {value!r}: a pilot variant that left hmp's core (issue 29); the "
                                 f"code of commit {RETIRED_VARIANTS_COMMIT} runs it (experiments/results/pilots/README.md)")
    return out


def move_setting(d: dict, old: str, new: tuple[str, ...], where: str) -> dict:
    """``d`` (a saved config or a profile's overrides) with its field ``old`` at ``new``, a path of field
    names into nested mappings (``("schedule", "train_every_steps")``): a setting that moved or was renamed.
    ``d`` is not changed. Both given with different values is a ``ValueError`` at ``where`` (one line)."""
    if old not in d:
        return d
    out = dict(d)
    value = out.pop(old)
    node = out
    for name in new[:-1]:
        node[name] = dict(node.get(name) or {})
        node = node[name]
    if new[-1] in node and node[new[-1]] != value:
        raise ValueError(f"{where}: {old} = {value!r} and {'.'.join(new)} = {node[new[-1]]!r}: one setting under its "
                         f"old and its new name; keep {'.'.join(new)}")
    node[new[-1]] = value
    return out


def json_default(o: Any) -> Any:
    """``json.dumps(..., default=json_default)``: NumPy scalars and arrays as Python values, paths as text."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, os.PathLike):
        return os.fspath(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


def config_to_dict(cfg: Any) -> dict:
    """``dataclasses.asdict`` with tuples as lists (JSON-friendly)."""

    def conv(v):
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [conv(x) for x in v]
        return v

    return conv(dataclasses.asdict(cfg))


def config_from_dict(cls: type, d: dict | None, where: str = "") -> Any:
    """Build dataclass ``cls`` from ``d`` (overrides only; missing keys keep defaults).

    Nested dataclass fields are built recursively; lists become tuples where the default is a tuple.
    Raises ``ValueError`` naming the path of an unknown key.
    """
    if d is None:
        return cls()
    if dataclasses.is_dataclass(d) and isinstance(d, cls):
        return d
    _check_mapping(cls, d, where)
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kwargs = {}
    for name, value in d.items():
        typ = hints.get(name)
        path = f"{where}.{name}" if where else name
        if isinstance(typ, type) and dataclasses.is_dataclass(typ):
            kwargs[name] = config_from_dict(typ, value, path)
            continue
        origin = typing.get_origin(typ)
        if isinstance(value, list) and (origin is tuple or typ is tuple):
            value = tuple(value)
        elif isinstance(value, list):
            f = fields[name]
            default = f.default if f.default is not dataclasses.MISSING else None
            if isinstance(default, tuple):
                value = tuple(value)
        kwargs[name] = value
    return cls(**kwargs)


def config_replace(cfg: Any, d: dict | None, where: str = "") -> Any:
    """``cfg`` with the values of ``d`` put in (``dataclasses.replace``, recursively).

    Unlike :func:`config_from_dict`, which starts from each class's defaults, a nested mapping changes
    only the keys it names and keeps the rest of ``cfg``'s value (a field whose default is a configured
    instance, e.g. an epsilon schedule, keeps its other numbers). Lists become tuples where ``cfg``
    holds a tuple. A value with a ``replaced(value, where)`` method (a tagged setting such as the MP agent's
    ``decision``) puts the change in itself. Raises ``ValueError`` naming the path of an unknown key, a
    non-mapping, or a value of another type than a number, flag or string it replaces (an int may stand for
    a float).
    """
    if not d:
        return cfg
    _check_mapping(type(cfg), d, where)
    changes = {}
    for name, value in d.items():
        path = f"{where}.{name}" if where else name
        current = getattr(cfg, name)
        if dataclasses.is_dataclass(current):
            changes[name] = config_replace(current, value, path)
        elif callable(getattr(current, "replaced", None)):
            changes[name] = current.replaced(value, path)
        elif isinstance(value, list) and isinstance(current, tuple):
            changes[name] = tuple(value)
        else:
            _check_scalar(current, value, path)
            changes[name] = value
    return dataclasses.replace(cfg, **changes)


def _check_mapping(cls: type, d: Any, where: str) -> None:
    """``d`` must be a mapping whose keys are fields of dataclass ``cls``; else a ``ValueError`` at ``where``."""
    if not isinstance(d, dict):
        raise ValueError(f"{where or cls.__name__}: expected a mapping, got {type(d).__name__}")
    known = sorted(f.name for f in dataclasses.fields(cls))
    unknown = sorted(set(d) - set(known))
    if unknown:
        raise ValueError(f"{where or cls.__name__}: unknown key(s) {unknown}; known: {known}")


def _check_scalar(current: Any, value: Any, path: str) -> None:
    kind = next((t for t in (bool, int, float, str) if isinstance(current, t)), None)
    if kind is None:
        return
    ok = isinstance(value, kind) and not (kind is int and isinstance(value, bool))
    ok = ok or (kind is float and isinstance(value, int) and not isinstance(value, bool))
    if not ok:
        raise ValueError(f"{path}: expected {kind.__name__}, got {value!r}")


def yaml_problem(exc: Exception) -> str:
    """One line for a YAML parse error (PyYAML's own message spans several lines with a code excerpt):
    ``line L, column C: problem``."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or " ".join(str(exc).split())
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return f"{where}{problem}"


class Tagged(dict):
    """A tagged setting, ``{"kind": ..., **that kind's settings}`` (the MP agent's ``decision``, its execution
    layer's ``learner``): read-only, and a plain mapping in a saved config. Built from a kind's name, a mapping
    or another of its class; a mapping without ``kind`` is the default kind's. An unknown kind or key, or a
    value the kind's settings dataclass refuses, is a ``ValueError`` naming ``where`` (default :attr:`where`).

    A subclass sets :attr:`where` (its field's name in messages), :attr:`default` (the kind a mapping without
    one is) and :meth:`settings_class` (``{kind: settings dataclass}``); ``.settings`` is the built dataclass.
    """

    where: typing.ClassVar[str] = "setting"
    default: typing.ClassVar[str] = ""

    @classmethod
    def settings_classes(cls) -> dict[str, type]:
        raise NotImplementedError

    def __init__(self, value: Any = None, where: str = "") -> None:
        d = {"kind": value} if isinstance(value, str) else dict(value or {})
        kind = d.pop("kind", self.default)
        classes, where = self.settings_classes(), where or self.where
        if kind not in classes:
            raise ValueError(f"{where}.kind must be one of {sorted(classes)}, got {kind!r}")
        settings = config_from_dict(classes[kind], d, f"{where} ({kind})")
        super().__init__({"kind": kind, **config_to_dict(settings)})
        object.__setattr__(self, "settings", settings)

    @property
    def kind(self) -> str:
        return self["kind"]

    def replaced(self, value: Any, where: str = "") -> Tagged:
        """This setting with a profile's ``value`` put in (:func:`config_replace`): a kind's name, or a mapping
        of another kind, is that kind with its defaults; a mapping of this kind, or without one, changes only
        the keys it names (nested mappings too)."""
        cls, where = type(self), where or self.where
        if isinstance(value, str) or (isinstance(value, dict) and value.get("kind", self.kind) != self.kind):
            return cls(value, where=where)
        if not isinstance(value, dict):
            raise ValueError(f"{where}: expected a kind's name or a mapping, got {type(value).__name__}")
        return cls(_merged(dict(self), value), where=where)

    def _read_only(self, *args, **kwargs):
        raise TypeError(f"a {type(self).__name__} is read-only: build another")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = __ior__ = _read_only  # type: ignore

    def __setattr__(self, name, value):
        self._read_only()

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(json.dumps(self, sort_keys=True))

    def __reduce__(self):
        return type(self), (dict(self),)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({dict(self)!r})"


def _merged(base: dict, changes: dict) -> dict:
    """``base`` with ``changes``, mapping into mapping."""
    out = dict(base)
    for k, v in changes.items():
        out[k] = _merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out
