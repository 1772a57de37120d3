"""A motion primitive as an option ``(I, pi, beta)`` (paper II.B), as explicit data.

* ``I``: :class:`~hmp.options.classifier.InitiationClassifier` (``option.classifier``);
* ``pi``: an intra-option :class:`~hmp.rl.DDPG` (``option.policy``) with its own replay memory
  (``option.buffer``);
* ``beta``: the termination set, :class:`TerminationKind` plus a reference to the parent option:

  - ``GOAL``: the environment's goal (``info["goal"]``); the first option of a chain;
  - ``PARENT``: the parent option's initiation set (paper II.D: "let the termination set of the second
    MP be equal to the initiation set of the first MP"); ``option.parent`` is that :class:`Option`;
  - ``COVERED``: the initiation set of any *other* executable option (an MP created by the MP manager
    for a new situation ends as soon as a known situation is back). ``option.parent`` is ``None``.

  Every option also ends at the goal, at its timeout (``timeout_steps``) and at the episode's end.

Lifecycle (:class:`Phase`): ``GATHERING`` (collecting labelled samples; no classifier yet, not
executable, not in the library) -> ``TRAINING`` (classifier fitted, executable, in the library; each
execution labels its start state positive or negative and the classifier is refit now and then) ->
``TRAINED`` (classifier frozen; the policy keeps learning). Creation metadata (:class:`CreationInfo`)
records when and why the option was made.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from enum import Enum

import numpy as np

from hmp.options.classifier import InitiationClassifier
from hmp.rl import ReplayBuffer
from hmp.rl.exploration import epsilon_greedy
from hmp.rl.learners import BaseLearner

__all__ = ["Phase", "TerminationKind", "CreationInfo", "OptionStats", "SampleStore", "Option", "initiation_matrix"]


class Phase(str, Enum):
    GATHERING = "gathering"
    TRAINING = "training"
    TRAINED = "trained"


class TerminationKind(str, Enum):
    GOAL = "goal"
    PARENT = "parent"
    COVERED = "covered"

    def ends(self, in_parent, in_others):
        """The termination rule, the one place it is written (the goal excluded: an event, not a state).

        Arguments are membership of the state(s): in the option's parent's initiation set and in any
        *other* executable option's; bools or equal-shape bool arrays (one per state). Returns
        whether each state is in ``beta`` (module docstring).
        """
        if self is TerminationKind.PARENT:
            return in_parent
        if self is TerminationKind.COVERED:
            return in_others
        return np.zeros_like(in_others)


@dataclass(frozen=True)
class CreationInfo:
    """When and why an option was created."""

    epoch: int  # agent episode counter at creation (0-based)
    step: int  # agent env-step counter at creation
    reason: str  # human-readable: why the MP was started
    kind: str  # "chain" (skill chaining back to the start) or "novelty" (MP manager: new situation)
    stage: str = ""  # experiment stage label, if the caller set one
    wall_time: str = field(default_factory=lambda: time.strftime("%Y-%m-%dT%H:%M:%S"))


@dataclass
class OptionStats:
    """Counters of an option's life (all plain ints; JSON-able)."""

    gathering_episodes: int = 0  # episodes labelled while GATHERING
    hits: int = 0  # trajectories that reached the termination set (with >= 1 positive sample)
    executions: int = 0  # runs that ended with a label (success or failure)
    successes: int = 0  # reached the termination set (or the goal) before the timeout
    failures: int = 0  # timed out, or the episode terminated without the goal (collision)
    refits: int = 0  # classifier fits after the first
    steps_executed: int = 0  # env steps run as the active option
    fitted_epoch: int = -1  # epoch of the first fit (GATHERING -> TRAINING)
    trained_epoch: int = -1  # epoch of TRAINING -> TRAINED
    init_gradient_steps: int = 0  # DDPG updates spent initialising (bounded by the chain config)
    grown_positives: int = 0  # positives added by the MP manager's growth (uncovered states near its data)
    grow_pending: int = 0  # of those, added since the last refit
    grow_refits: int = 0  # classifier refits after growth


class SampleStore:
    """A capped set of states; past ``cap`` rows a uniform reservoir sample is kept (seeded)."""

    def __init__(self, cap: int, dim: int = 8, seed: int = 0) -> None:
        self.cap = int(cap)
        self.dim = int(dim)
        self.rng = np.random.default_rng(seed)
        self._buf = np.zeros((self.cap, dim), dtype=np.float32)
        self.n = 0  # rows held
        self.seen = 0  # rows ever offered

    @property
    def data(self) -> np.ndarray:
        return self._buf[: self.n]

    def add(self, states: np.ndarray) -> None:
        states = np.asarray(states, dtype=np.float32).reshape(-1, self.dim)
        for row in states:  # reservoir sampling (Algorithm R)
            self.seen += 1
            if self.n < self.cap:
                self._buf[self.n] = row
                self.n += 1
            else:
                j = int(self.rng.integers(self.seen))
                if j < self.cap:
                    self._buf[j] = row

    def set(self, data: np.ndarray, seen: int | None = None) -> None:
        data = np.asarray(data, dtype=np.float32).reshape(-1, self.dim)[: self.cap]
        self.n = len(data)
        self._buf[: self.n] = data
        self.seen = max(int(seen if seen is not None else self.n), self.n)

    def __len__(self) -> int:
        return self.n


class Option:
    """One motion primitive. See the module docstring for the fields' meaning.

    Args:
        id: unique integer id (stable across save/load; the DDQN index is the position in the library).
        classifier, policy, buffer: ``I``, ``pi`` and its replay memory.
        termination, parent: ``beta`` (``parent`` required for ``PARENT``).
        timeout_steps: an execution longer than this ends as a failure (a negative sample).
        created: creation metadata.
        max_samples: cap of the stored positive and negative samples each.
    """

    def __init__(
        self,
        id: int,
        classifier: InitiationClassifier,
        policy: BaseLearner,
        buffer: ReplayBuffer,
        termination: TerminationKind,
        parent: Option | None,
        timeout_steps: int,
        created: CreationInfo,
        phase: Phase = Phase.GATHERING,
        name: str | None = None,
        max_samples: int = 2000,
    ) -> None:
        termination = TerminationKind(termination)
        if termination is TerminationKind.PARENT and parent is None:
            raise ValueError("a PARENT termination needs a parent option")
        if timeout_steps < 1:
            raise ValueError("timeout_steps must be >= 1")
        self.id = int(id)
        self.name = name or f"mp_{self.id}"
        self.classifier = classifier
        self.policy = policy
        self.buffer = buffer
        self.termination = termination
        self.parent = parent if termination is TerminationKind.PARENT else None
        self.timeout_steps = int(timeout_steps)
        self.created = created
        self.phase = Phase(phase)
        self.stats = OptionStats()
        self.positives = SampleStore(max_samples, seed=self.id * 2 + 1)
        self.negatives = SampleStore(max_samples, seed=self.id * 2 + 2)
        self.n_policy_steps = 0  # env steps this option's epsilon schedule has counted

    # ------------------------------------------------------------------ sets
    @property
    def executable(self) -> bool:
        return self.phase is not Phase.GATHERING and self.classifier.fitted

    def initiation(self, state: np.ndarray) -> bool:
        """``s in I`` (False while GATHERING)."""
        return self.executable and self.classifier.contains(state)

    def is_terminal(self, state: np.ndarray, goal: bool = False, others: Sequence[Option] = ()) -> bool:
        """``s in beta``: the goal, or the parent's / another executable option's initiation set."""
        if goal:
            return True
        kind = self.termination
        in_parent = kind is TerminationKind.PARENT and bool(self.parent.initiation(state))
        in_others = kind is TerminationKind.COVERED and any(o is not self and o.initiation(state) for o in others)
        return bool(kind.ends(in_parent, in_others))

    def can_start(self, state: np.ndarray, others: Sequence[Option] = ()) -> bool:
        """Available in ``s``: ``s in I`` and ``s not in beta`` (an option never starts where it ends)."""
        return self.initiation(state) and not self.is_terminal(state, False, others)

    # ------------------------------------------------------------------ acting
    def act(self, obs: np.ndarray, epsilon: float = 0.0, rng: np.random.Generator | None = None) -> np.ndarray:
        return epsilon_greedy(self.policy, obs, epsilon, self.policy.rng if rng is None else rng)

    # ------------------------------------------------------------------ inspection
    def metadata(self) -> dict:
        """JSON-able description (no arrays)."""
        return {
            "id": self.id,
            "name": self.name,
            "phase": self.phase.value,
            "termination": self.termination.value,
            "parent_id": None if self.parent is None else self.parent.id,
            "timeout_steps": self.timeout_steps,
            "created": asdict(self.created),
            "stats": asdict(self.stats),
            "classifier": {"mode": self.classifier.mode, "n_support": self.classifier.n_support,
                           "n_fit_samples": self.classifier.n_fit_samples},
            "n_positives": len(self.positives),
            "n_negatives": len(self.negatives),
            "n_policy_steps": self.n_policy_steps,
            "ddpg_updates": self.policy.n_updates,
        }

    def describe_termination(self) -> str:
        if self.termination is TerminationKind.PARENT:
            return f"I({self.parent.name})"
        if self.termination is TerminationKind.COVERED:
            return "I(any other MP)"
        return "goal"

    def __repr__(self) -> str:
        return (f"Option({self.name}, phase={self.phase.value}, beta={self.describe_termination()}, "
                f"{self.classifier!r})")


def initiation_matrix(options: Sequence[Option], states: np.ndarray) -> np.ndarray:
    """``(T, n_options)`` bool: ``states[t] in I(options[j])`` (False for non-executable options)."""
    states = np.asarray(states, dtype=np.float64).reshape(-1, 8)
    out = np.zeros((len(states), len(options)), dtype=bool)
    if len(states) == 0:
        return out
    for j, o in enumerate(options):
        if o.executable:
            out[:, j] = o.classifier.predict(states)
    return out
