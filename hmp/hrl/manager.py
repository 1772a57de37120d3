"""The MP manager (paper II.A(1)): is the situation covered by a learned MP, or new?

The manager looks at the observed state only (never at a subtask label). A state is **covered** when
some MP of the library (phase TRAINING or TRAINED: its initiation classifier is fitted) contains it,
**uncovered** otherwise. It owns:

* the :class:`~hmp.hrl.library.MPLibrary` and the :class:`~hmp.options.chain.SkillChain` that builds MPs;
* the *fallback* (the DSC "global option"): a DDPG that drives wherever no MP is available, learns from
  every step, is the exploration policy that collects the chain's data, and is the donor copied into
  every new MP;
* the creation of MPs and their reuse (the novelty test, growth); the decision layer is the agent's decider
  (:mod:`hmp.hrl.deciders`), which hears of each MP added through :attr:`MPManager.on_mp_added`.

When a new MP is started (:meth:`MPManager.end_episode`, at episode ends; one MP gathers at a time):

1. **Chain** (paper II.D), while the start states are not covered (:attr:`SkillChain.complete` is
   False): the first MP terminates at the goal, each later one in the previous chain MP's initiation
   set. This is stage 0's job: after it the empty road is covered from start to goal.
2. **Novelty**, once the chain is complete. The **novelty test**: an episode is *novel* when at least
   ``novelty_min_steps`` of its states were uncovered; a new MP is started when at least
   ``novelty_min_episodes`` of the last ``novelty_window`` episodes were novel (debounce: a few stray
   uncovered states, e.g. where two initiation sets barely touch, start nothing). Its termination set
   is *any* other MP's initiation set (or the goal): it learns to get from the new situation back into
   known ones, and the data labelling is the chain's (positive = reached a covered state within K
   steps). If the new situation lasts longer than K steps, its earlier part stays uncovered and the
   test fires again: the new MPs chain back just as the stage-0 chain did.

Why this separates the intersection's subtasks: stage-0 MPs were fit on states whose "other vehicle" is
the virtual one 100 m ahead (relative features clipped to 50 m straight ahead, zero relative speed;
:mod:`hmp.options.features`). A real vehicle within ~20 m is several RBF length scales away from every
stage-0 sample, so those states are uncovered, episode after episode, while the subtask is on (so is
one up to ~40 m away).

A new MP enters the library (and the decider) only when its classifier is fit, i.e. after ``N`` positives
from ``min_hits`` episodes (or ``min_fit_samples`` by ``max_gathering_episodes``); a gathering MP that
gets neither is discarded. ``max_mps`` caps the library. The novelty window is cleared when an MP is
added or started, so each decision sees fresh evidence. ``novelty_cooldown_episodes`` (default 0; the
``mps-shared-critic`` profile's 80) rests the test for that many episodes after each new MP, so that the
decision layer learns to use it before the manager judges what is still uncovered: the runs of 2026-12-13
added a novelty MP every 5-20 episodes of stage 1 until the cap.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from hmp.hrl.library import MPLibrary
from hmp.options.chain import ChainConfig, SkillChain, Trajectory, label_trajectory
from hmp.options.option import CreationInfo, Option, TerminationKind, initiation_matrix
from hmp.rl import DDQNConfig, ReplayBuffer
from hmp.rl.learners import BaseLearner, Learner, make_learner

__all__ = ["ManagerConfig", "MPManager", "RETIRED", "LIBRARY_DESCRIPTION_FORMAT"]

LIBRARY_DESCRIPTION_FORMAT = "hmp.mplibrary-description/1"

# ManagerConfig fields of earlier versions whose pilot variant (novelty MPs that run while their situation
# lasts, with their own K) left the core in issue 29 -> their "not used" value
RETIRED = {"novelty_termination": "covered", "novelty_k_steps": None}


@dataclass(frozen=True)
class ManagerConfig:
    """MP manager settings (not in the paper; see the module docstring)."""

    max_mps: int = 20  # cap on the library size and DDQN outputs (stage 0 makes 3-4; each subtask a few)
    novelty_min_steps: int = 15  # uncovered states for an episode to count as novel (1.5 s)
    novelty_min_episodes: int = 3  # novel episodes in the window that start a new MP
    novelty_window: int = 10  # episodes
    novelty_cooldown_episodes: int = 0  # after an MP is added, episodes before the novelty test runs again
    # Grow before create (None: off): an episode's uncovered states that reach a novelty MP's termination
    # within its K and lie within grow_radius (feature units) of its positives become its positives; it
    # refits once grow_min_new have come in. Only the uncovered states left over count for the novelty test.
    grow_radius: float | None = None
    grow_min_new: int = 20
    ddqn: DDQNConfig = field(default_factory=DDQNConfig)  # the DDQN decider's network (Table I)
    # The global option / explorer, and through it every MP's policy (each starts as its copy): a base learner
    # (hmp.rl.learners), {kind: ddpg, ...} (the paper's, Table I nets; a mapping without kind) or {kind: td3, ...}
    fallback: Learner = field(default_factory=Learner)

    def __post_init__(self) -> None:
        if not isinstance(self.fallback, Learner):  # a config, a kind's name or a mapping (a saved config)
            object.__setattr__(self, "fallback", Learner(self.fallback))
        if self.max_mps < 1:
            raise ValueError("ManagerConfig.max_mps must be >= 1")
        if not 1 <= self.novelty_min_episodes <= self.novelty_window:
            raise ValueError("ManagerConfig: need 1 <= novelty_min_episodes <= novelty_window")
        if self.novelty_min_steps < 1:
            raise ValueError("ManagerConfig.novelty_min_steps must be >= 1")
        if self.novelty_cooldown_episodes < 0:
            raise ValueError("ManagerConfig.novelty_cooldown_episodes must be >= 0")
        if self.grow_radius is not None and not self.grow_radius > 0:
            raise ValueError("ManagerConfig.grow_radius must be > 0")
        if self.grow_min_new < 1:
            raise ValueError("ManagerConfig.grow_min_new must be >= 1")


class MPManager:
    """Library + chain + fallback, and the covered/new decision (module docstring).

    Args:
        config: manager settings.
        chain_config: skill-chaining settings (K, N, classifier, features).
        obs_dim, obs_low, obs_high: observation size and bounds (network input scaling).
        seed: base seed.
    """

    def __init__(
        self,
        config: ManagerConfig = ManagerConfig(),
        chain_config: ChainConfig = ChainConfig(),
        obs_dim: int = 8,
        obs_low: np.ndarray | None = None,
        obs_high: np.ndarray | None = None,
        seed: int = 0,
    ) -> None:
        self.config = config
        self.obs_dim = int(obs_dim)
        self.obs_low = None if obs_low is None else np.asarray(obs_low, dtype=np.float32)
        self.obs_high = None if obs_high is None else np.asarray(obs_high, dtype=np.float32)
        self.seed = int(seed)
        self.chain = SkillChain(chain_config, obs_dim, seed=seed)
        self.library = MPLibrary(self.chain.feature_map, chain_config.classifier)
        self.fallback: BaseLearner = make_learner(config.fallback, obs_dim, 1, self.obs_low, self.obs_high, seed=seed + 1)
        self.fallback_buffer: ReplayBuffer = self.fallback.make_buffer(seed=seed + 2)
        self.on_mp_added: Callable[[int], None] | None = None  # told the library's size after each MP added
        self.window: deque[bool] = deque(maxlen=config.novelty_window)
        self.stage = ""
        self.n_started = 0  # MPs begun (gathering)
        self.n_added = 0  # MPs added to the library
        self.n_discarded = 0
        self.cooldown_left = 0  # episodes until the novelty test runs again (novelty_cooldown_episodes)
        self.events: list[dict] = []  # every start / add / discard / phase change, with epoch and step

    # ------------------------------------------------------------------ the covered / new decision
    @property
    def n_mps(self) -> int:
        return len(self.library)

    def is_covered(self, state: np.ndarray) -> bool:
        """Some learned MP's initiation set contains ``state``."""
        return self.library.covered(state)

    def uncovered_steps(self, traj: Trajectory) -> int:
        """Number of states ``s_0 .. s_{T-1}`` of ``traj`` no MP covers."""
        if len(traj) == 0:
            return 0
        return int((~self.library.covered_batch(traj.obs[:-1])).sum())

    def novelty_triggered(self) -> bool:
        return sum(self.window) >= self.config.novelty_min_episodes

    # ------------------------------------------------------------------ MP lifecycle
    def begin(self, kind: str, reason: str, epoch: int, step: int) -> Option:
        """Start a GATHERING MP: ``kind="chain"`` (goal / previous chain MP) or ``"novelty"`` (covered)."""
        if kind == "chain":
            parent = self.chain.chain[-1] if self.chain.chain else None
            term = TerminationKind.GOAL if parent is None else TerminationKind.PARENT
        elif kind == "novelty":
            parent, term = None, (TerminationKind.COVERED if self.n_mps else TerminationKind.GOAL)
        else:
            raise ValueError(f"kind must be 'chain' or 'novelty', got {kind!r}")
        created = CreationInfo(epoch=int(epoch), step=int(step), reason=reason, kind=kind, stage=self.stage)
        option = self.chain.new_option(term, parent, created, donor=self.fallback)
        self.n_started += 1
        self.window.clear()
        self.record_event("started", option, epoch, step, reason=reason)
        return option

    def add_mp(self, option: Option, epoch: int = -1, step: int = -1) -> int:
        """Add an executable MP to the library (and tell :attr:`on_mp_added`); returns its index."""
        if self.n_mps >= self.config.max_mps:
            raise RuntimeError(f"the library is full (max_mps={self.config.max_mps})")
        index = self.library.add(option)
        if self.on_mp_added is not None:
            self.on_mp_added(self.n_mps)
        self.n_added += 1
        self.window.clear()
        self.cooldown_left = self.config.novelty_cooldown_episodes
        self.record_event("added", option, epoch, step, index=index)
        return index

    def record_execution(self, option: Option, states: np.ndarray, success: bool, epoch: int, step: int) -> dict:
        out = self.chain.record_execution(option, states, success, epoch)
        if out["trained"]:
            self.record_event("trained", option, epoch, step)
        return out

    def end_episode(self, traj: Trajectory, epoch: int, step: int) -> dict:
        """Episode-end bookkeeping: label for the gathering MP, fit/add it, update coverage, maybe start
        a new MP. Returns ``{"uncovered_steps", "novel", "added": [ids], "started": [ids], ...}``."""
        cfg = self.config
        out = {"uncovered_steps": 0, "novel": False, "added": [], "started": [], "discarded": []}
        if self.chain.gathering is None and not self.chain.complete and self.n_mps < cfg.max_mps:
            out["started"].append(self.begin("chain", self._chain_reason(), epoch, step).id)
        self._gather(traj, epoch, step, out)

        uncovered = self.uncovered_steps(traj)
        out["uncovered_steps"] = uncovered
        if cfg.grow_radius is not None and self.chain.complete and self.chain.gathering is None:
            out["grown"] = self._grow(traj, epoch, step)
            uncovered -= sum(out["grown"].values())
        was_complete = self.chain.complete
        self.chain.update_completion(traj.obs[0] if len(traj.obs) else None, self.library.options)
        if self.chain.complete and not was_complete:
            self.window.clear()
            self.events.append({"event": "chain_complete", "epoch": int(epoch), "step": int(step),
                                "n_mps": self.n_mps, "stage": self.stage})
        elif self.chain.complete and self.chain.gathering is None:
            if self.cooldown_left > 0:  # resting after a new MP (novelty_cooldown_episodes)
                self.cooldown_left -= 1
            else:
                novel = uncovered >= cfg.novelty_min_steps
                self.window.append(novel)
                out["novel"] = novel

        if self.chain.gathering is None and self.n_mps < cfg.max_mps:
            started = None
            if not self.chain.complete:
                started = self.begin("chain", self._chain_reason(), epoch, step)
            elif self.novelty_triggered():
                n = sum(self.window)
                reason = (f"novelty: {n} of the last {len(self.window)} episodes had >= "
                          f"{cfg.novelty_min_steps} uncovered states (last: {uncovered})")
                started = self.begin("novelty", reason, epoch, step)
            if started is not None:  # the episode just seen is data for the new MP too
                out["started"].append(started.id)
                self._gather(traj, epoch, step, out)
        out["n_mps"] = self.n_mps
        out["chain_complete"] = self.chain.complete
        out["gathering"] = None if self.chain.gathering is None else self.chain.gathering.id
        return out

    def _grow(self, traj: Trajectory, epoch: int, step: int) -> dict[int, int]:
        """Grow before create (``ManagerConfig.grow_radius``): give each uncovered state of ``traj`` that
        reaches some novelty MP's termination within that MP's K, and lies within ``grow_radius`` of its
        positives in feature space, to the nearest such MP as a positive. Returns ``{mp id: states}``."""
        options = self.library.options
        novelty = [o for o in options if o.created.kind == "novelty"]
        if not novelty or len(traj) == 0:
            return {}
        matrix = initiation_matrix(options, traj.obs)
        covered = matrix.any(axis=1)
        unc = np.flatnonzero(~covered[:-1])
        if not len(unc):
            return {}
        fmap = self.library.feature_map
        feats = fmap(traj.obs[unc])
        best = np.full(len(unc), np.inf)
        owner = np.full(len(unc), -1)
        for ci, o in enumerate(novelty):
            in_term = self.chain.termination_mask(o, traj.obs, options, matrix)
            labels = label_trajectory(in_term, traj.goal, covered[:-1], self.chain.config.k_steps)[unc]
            pos = np.flatnonzero(labels == 1)
            if not len(pos) or not len(o.positives):
                continue
            ref = fmap(o.positives.data)
            d = np.sqrt(((feats[pos, None, :] - ref[None, :, :]) ** 2).sum(-1).min(axis=1))
            closer = (d <= self.config.grow_radius) & (d < best[pos])
            best[pos[closer]], owner[pos[closer]] = d[closer], ci
        grown = {}
        for ci in np.unique(owner[owner >= 0]):
            o = novelty[int(ci)]
            states = traj.obs[unc[owner == ci]]
            o.positives.add(states)
            o.stats.grown_positives += len(states)
            o.stats.grow_pending += len(states)
            grown[o.id] = int(len(states))
            if o.stats.grow_pending >= self.config.grow_min_new and o.classifier.fit(o.positives.data):
                o.stats.grow_pending = 0
                o.stats.grow_refits += 1
                self.record_event("grown", o, epoch, step, positives=len(o.positives))
        return grown

    def _chain_reason(self) -> str:
        if not self.chain.chain:
            return "chain: first MP, terminates at the goal"
        cov = self.chain.start_coverage(self.library.options)
        return f"chain: start states not covered (coverage {cov:.2f})"

    def _gather(self, traj: Trajectory, epoch: int, step: int, out: dict) -> None:
        g = self.chain.gathering
        if g is None:
            return
        self.chain.gather(traj, self.library.options)
        ready, overdue = self.chain.ready(g), self.chain.overdue(g)
        if ready or (overdue and self.chain.can_fit_anyway(g)):
            res = self.chain.initialise(g, self.fallback, epoch)
            if res["fitted"]:
                self.add_mp(g, epoch, step)
                out["added"].append(g.id)
                return
        if overdue:
            dropped = self.chain.abandon()
            self.n_discarded += 1
            self.record_event("discarded", dropped, epoch, step, reason="not enough positives in time")
            out["discarded"].append(dropped.id)

    def record_event(self, what: str, option: Option, epoch: int, step: int, **extra) -> None:
        """One entry of :attr:`events` about ``option`` (the agent records its fits here too)."""
        ev = {"event": what, "mp": option.id, "name": option.name, "kind": option.created.kind,
              "termination": option.describe_termination(), "epoch": int(epoch), "step": int(step),
              "stage": self.stage}
        ev.update(extra)
        self.events.append(ev)

    def describe(self) -> dict:
        """The library without weights, and the events (a run's ``mp_library.json``)."""
        return {"format": LIBRARY_DESCRIPTION_FORMAT, "n_mps": self.n_mps, "mps": self.library.describe(),
                "events": self.events}

    # ------------------------------------------------------------------ persistence (counters only)
    def state(self) -> dict:
        """JSON-able counters and flags (networks and the library are saved by the agent)."""
        return {
            "n_started": self.n_started,
            "n_added": self.n_added,
            "n_discarded": self.n_discarded,
            "window": [bool(x) for x in self.window],
            "cooldown_left": self.cooldown_left,
            "stage": self.stage,
            "events": self.events,
            "chain_complete": self.chain.complete,
            "chain_ids": [o.id for o in self.chain.chain],
            "next_id": self.chain.next_id,
            "start_states": [s.tolist() for s in self.chain.start_states],
        }

    def load_state(self, d: dict) -> None:
        self.n_started = int(d["n_started"])
        self.n_added = int(d["n_added"])
        self.n_discarded = int(d["n_discarded"])
        self.window = deque((bool(x) for x in d["window"]), maxlen=self.config.novelty_window)
        self.cooldown_left = int(d.get("cooldown_left", 0))
        self.stage = str(d.get("stage", ""))
        self.events = list(d.get("events", []))
        self.chain.complete = bool(d["chain_complete"])
        self.chain.chain = [self.library.by_id(i) for i in d["chain_ids"] if i in self.library._index]
        self.chain.next_id = int(d["next_id"])
        self.chain.start_states.clear()
        for s in d.get("start_states", []):
            self.chain.start_states.append(np.asarray(s, dtype=np.float32))
