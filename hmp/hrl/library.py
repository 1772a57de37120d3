"""The MP library (paper II.A(1)): the executable motion primitives, in DDQN order, with persistence.

Index ``i`` of an option in the library is its DDQN action (node) ``i``; options are only appended.

Directory layout written by :meth:`MPLibrary.save` (no pickle anywhere; each MP's part is
:mod:`hmp.hrl.mp_format`'s)::

    library.json              format, feature map, classifier config, one entry per MP: id, name,
                              phase, termination, parent_id, timeout, creation metadata (epoch, step,
                              stage, reason, kind, wall time), counters, DDPG constructor arguments
    mp_<id>/classifier.npz    support vectors, dual coefficients, offset, threshold (InitiationClassifier)
    mp_<id>/samples.npz       stored positive / negative samples
    mp_<id>/policy.pt         DDPG.state_dict() (torch.save; loads with weights_only=True)
    mp_<id>/buffer.npz        replay memory (only with include_buffers=True)
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from hmp.config import config_from_dict, config_to_dict, drop_retired
from hmp.files import load_json
from hmp.hrl.mp_format import load_option, save_option
from hmp.options.classifier import RETIRED as CLASSIFIER_RETIRED
from hmp.options.classifier import ClassifierConfig, DecisionStack
from hmp.options.features import FeatureMap
from hmp.options.option import Option, TerminationKind

__all__ = ["MPLibrary", "describe_table"]

FORMAT = "hmp.mplibrary/1"


class MPLibrary:
    """Ordered collection of executable options sharing one :class:`FeatureMap`."""

    def __init__(self, feature_map: FeatureMap, classifier_config: ClassifierConfig = ClassifierConfig()) -> None:
        self.feature_map = feature_map
        self.classifier_config = classifier_config
        self.options: list[Option] = []
        self._index: dict[int, int] = {}  # option id -> library index
        self._stack: DecisionStack | None = None  # all initiation sets at once (rebuilt when one changes)

    # ------------------------------------------------------------------ container
    def add(self, option: Option) -> int:
        """Append an executable option; returns its index (= its DDQN action)."""
        if not option.executable:
            raise ValueError(f"{option.name} is not executable (phase {option.phase.value}, not fitted)")
        if option.id in self._index:
            raise ValueError(f"an option with id {option.id} is already in the library")
        self._index[option.id] = len(self.options)
        self.options.append(option)
        return len(self.options) - 1

    def __len__(self) -> int:
        return len(self.options)

    def __iter__(self) -> Iterator[Option]:
        return iter(self.options)

    def __getitem__(self, index: int) -> Option:
        return self.options[index]

    def index_of(self, option: Option) -> int:
        return self._index[option.id]

    def by_id(self, option_id: int) -> Option:
        return self.options[self._index[int(option_id)]]

    # ------------------------------------------------------------------ sets
    def inside(self, state: np.ndarray) -> np.ndarray:
        """``(n,)`` bool: ``state`` in each option's initiation set ``I``. Features computed once, all sets
        in one :class:`DecisionStack` pass."""
        if not self.options:
            return np.zeros(0, dtype=bool)
        classifiers = [o.classifier for o in self.options]
        key = tuple(c.version for c in classifiers)
        if self._stack is None or self._stack.key != key:
            self._stack = DecisionStack(classifiers)
        return self._stack.decisions(self.feature_map.one(state)) >= 0.0

    def terminal_from_inside(self, i: int, inside: np.ndarray) -> bool:
        """Whether the state whose membership vector is ``inside`` is in option ``i``'s termination set
        (the goal excluded: that is an event, not a state test)."""
        o = self.options[i]
        in_parent = False
        if o.termination is TerminationKind.PARENT:
            j = self._index.get(o.parent.id)
            in_parent = j is not None and bool(inside[j])
        in_others = bool(inside.sum() - int(inside[i]) > 0)
        return bool(o.termination.ends(in_parent, in_others))

    def evaluate(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """``(inside, available, covered)`` for one state: membership of ``I`` per option, the mask of
        options that may start here (``s in I`` and ``s not in beta``), and whether any ``I`` contains ``s``."""
        inside = self.inside(state)
        avail = inside.copy()
        for i in np.flatnonzero(inside):
            if self.terminal_from_inside(int(i), inside):
                avail[i] = False
        return inside, avail, bool(inside.any())

    def availability(self, state: np.ndarray) -> np.ndarray:
        return self.evaluate(state)[1]

    def covered(self, state: np.ndarray) -> bool:
        """Some option's initiation set contains ``state``."""
        return bool(self.inside(state).any())

    def covered_batch(self, states: np.ndarray) -> np.ndarray:
        """``(B,)`` bool, vectorised."""
        states = np.asarray(states, dtype=np.float64).reshape(-1, 8)
        out = np.zeros(len(states), dtype=bool)
        if not self.options or not len(states):
            return out
        feats = self.feature_map(states)
        for o in self.options:
            out |= o.classifier._decision(feats) >= 0.0
        return out

    # ------------------------------------------------------------------ acting / inspection
    def act(self, index: int, obs: np.ndarray) -> np.ndarray:
        """Greedy action of option ``index``."""
        return self.options[index].policy.act(obs, 0.0)

    def describe(self) -> list[dict]:
        """One row per MP (for a table): identity, phase, termination, when/why created, set size, use."""
        rows = []
        for i, o in enumerate(self.options):
            st = o.stats
            neg = o.negatives.data
            neg_inside = float(o.classifier.predict(neg).mean()) if len(neg) else float("nan")
            rows.append({
                "index": i,
                "id": o.id,
                "name": o.name,
                "phase": o.phase.value,
                "termination": o.describe_termination(),
                "kind": o.created.kind,
                "created_epoch": o.created.epoch,
                "created_step": o.created.step,
                "stage": o.created.stage,
                "reason": o.created.reason,
                "classifier": o.classifier.mode,
                "n_support": o.classifier.n_support,
                "n_positives": len(o.positives),
                "n_negatives": len(o.negatives),
                "negatives_inside": neg_inside,
                "executions": st.executions,
                "success_rate": (st.successes / st.executions) if st.executions else float("nan"),
                "steps_executed": st.steps_executed,
                "ddpg_updates": o.policy.n_updates,
                "init_gradient_steps": st.init_gradient_steps,
                "grown_positives": st.grown_positives,
            })
        return rows

    def table(self) -> str:
        """:meth:`describe` as a Markdown table."""
        return describe_table(self.describe())

    # ------------------------------------------------------------------ persistence
    def save(self, directory: str | Path, include_buffers: bool = False) -> None:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        entries = [save_option(o, directory / f"mp_{o.id:03d}", include_buffers) for o in self.options]
        meta = {
            "format": FORMAT,
            "features": self.feature_map.to_dict(),
            "classifier": config_to_dict(self.classifier_config),
            "options": entries,
        }
        (directory / "library.json").write_text(json.dumps(meta, indent=2))

    @classmethod
    def load(cls, directory: str | Path, include_buffers: bool = True) -> MPLibrary:
        directory = Path(directory)
        meta = load_json(directory / "library.json")
        if meta.get("format") != FORMAT:
            raise ValueError(f"{directory / 'library.json'}: format {meta.get('format')!r}, expected {FORMAT!r}")
        fmap = FeatureMap.from_dict(meta["features"])
        ccfg = config_from_dict(ClassifierConfig, drop_retired(meta["classifier"], CLASSIFIER_RETIRED, "classifier"),
                                "classifier")
        lib = cls(fmap, ccfg)
        by_id: dict[int, Option] = {}
        for entry in meta["options"]:
            o = load_option(entry, directory / f"mp_{int(entry['id']):03d}", fmap, ccfg, by_id, include_buffers)
            by_id[o.id] = o
            lib.add(o)
        return lib



def describe_table(rows: list[dict]) -> str:
    """Rows of :meth:`MPLibrary.describe` (or of a run's ``mp_library.json``) as a Markdown table."""
    if not rows:
        return "(empty MP library)"
    cols = ["index", "name", "phase", "termination", "kind", "stage", "created_epoch", "reason", "n_support",
            "n_positives", "executions", "success_rate"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        vals = [f"{r.get(c):.2f}" if isinstance(r.get(c), float) else str(r.get(c, "")) for c in cols]
        lines.append("| " + " | ".join(vals) + " |")
    return "\n".join(lines)
