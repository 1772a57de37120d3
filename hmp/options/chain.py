"""Deep skill chaining (paper II.D; Bagaria & Konidaris, ICLR 2020): motion primitives learned from the
goal back to the start.

Procedure (one option gathers data at a time, :attr:`SkillChain.gathering`):

1. The first option terminates at the goal (:attr:`TerminationKind.GOAL`).
2. Data collection. The paper collects samples "by random walk". A uniform random throttle/brake
   walk does not work here: with +3 / -6 m/s^2 limits its mean acceleration is -0.75 m/s^2 and the car
   barely leaves the start. As in the reference DSC code (its "global option"), the walk is the
   epsilon-greedy *exploration policy* of the agent: wherever no executable option covers the state,
   a global DDPG acts epsilon-greedily (uniform random action with probability epsilon) and learns
   from every step; where options cover the state, they act (epsilon-greedily too). Whatever drove,
   every finished episode is labelled for the gathering option (:func:`label_trajectory`): a state
   ``s_t`` outside the covered region is **positive** when the option's termination set is reached
   within ``K = k_steps`` steps, **negative** otherwise (reached later, or never: a collision, the
   episode's time limit).
3. When ``N = n_samples`` positives from at least ``min_hits`` distinct episodes are stored, the
   one-class SVM is fit on the positives (:class:`~hmp.options.classifier.InitiationClassifier`) and
   the option is *initialised* (:meth:`SkillChain.initialise`): its DDPG is a copy of the donor (the
   global DDPG, which has been driving there; a gathering option holds a copy of it from its start, as in
   deep skill chaining, so there are no intra-option DDPG settings of their own), then trained for at most
   ``init_gradient_steps`` gradient steps on the transitions of its positive samples. **This bound is
   fixed**: never one step per replayed transition of a large buffer (a known pitfall of the reference
   code). Phase GATHERING -> TRAINING.
4. TRAINING: each execution of the option ends in its termination set (success: its last ``K`` states
   are positives), or at its timeout ``timeout_steps`` / a collision (failure: its start state is a
   negative). Timeouts are what produce negatives (an option that never times out collects none, the
   other reference pitfall). The classifier is refit every ``refit_every`` executions on the positives
   (a refit with zero positives keeps the old set); after ``training_executions`` executions the
   option is TRAINED (classifier frozen).
5. The next option terminates in the previous option's initiation set (:attr:`TerminationKind.PARENT`);
   repeat until the start states are covered: :meth:`SkillChain.update_completion` (at least
   ``start_cover_fraction`` of the last ``start_window`` episode start states lie in an initiation set).

A gathering option that does not reach ``N`` positives within ``max_gathering_episodes`` episodes is
fit anyway if it has ``min_fit_samples`` positives, else discarded (``SkillChain.abandon``).

Defaults (:class:`ChainConfig`) target the intersection: a 150-180 m route driven at ~5 m/s, 0.1 s
steps. ``K = 120`` steps is 12 s, ~60 m at 5 m/s (~48 m at 4 m/s), so about 3-4 options cover the
route (K = 20 would make ~15). ``nu = 0.1``, ``gamma = 1`` on features with fixed scales (10 m,
5 m/s; :mod:`~hmp.options.features`). ``N = 300`` positives, ``min_hits = 3``: at least three
trajectories, about 2.5 K-windows of data. Measured on ``hmp/Intersection-v0`` with no traffic
(stage 0, default config, seeds 0 and 1): 3 and 4 MPs, the chain complete after 7 and 13 episodes,
then 1-6 uncovered states per episode (the novelty test needs 15).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hmp.config import ANY, drop_retired
from hmp.options.classifier import RETIRED as CLASSIFIER_RETIRED
from hmp.options.classifier import ClassifierConfig, InitiationClassifier
from hmp.options.features import RETIRED as FEATURES_RETIRED
from hmp.options.features import FeatureConfig, FeatureMap
from hmp.options.option import CreationInfo, Option, Phase, TerminationKind, initiation_matrix
from hmp.rl import ReplayBuffer
from hmp.rl.learners import BaseLearner

__all__ = ["ChainConfig", "Trajectory", "TrajectoryRecorder", "label_trajectory", "SkillChain",
           "upgrade_saved_chain_config"]

# ChainConfig fields of earlier versions whose pilot variant left the core (issue 29) -> their "not used" value;
# "ddpg" (issue 43) built each new MP's policy before initialise replaced it by a copy of the fallback: no value
# of it ever took effect
RETIRED = {"initiation": "one_class", "ddpg": ANY}


@dataclass(frozen=True)
class ChainConfig:
    """Skill-chaining settings (paper II.D names K, N; the values are hmp's, see the module doc)."""

    k_steps: int = 120  # K: positive when the termination set is reached within K env steps
    n_samples: int = 300  # N: positive samples needed before the first fit
    min_hits: int = 3  # distinct episodes that reached the termination set, before the first fit
    timeout_steps: int = 180  # an execution longer than this fails (1.5 K)
    training_executions: int = 30  # executions in TRAINING before TRAINED
    refit_every: int = 10  # TRAINING: refit the classifier every this many executions
    init_gradient_steps: int = 256  # bound on the DDPG updates spent initialising a new option
    max_gathering_episodes: int = 100  # give up gathering after this many episodes ...
    min_fit_samples: int = 30  # ... fitting anyway with at least this many positives, else discard
    start_window: int = 20  # episode start states remembered for the completion test
    start_cover_fraction: float = 0.9  # complete when this share of them is covered
    max_samples: int = 2000  # positives and negatives kept per option (reservoir)
    option_buffer_size: int = 50_000  # replay memory of each intra-option DDPG (transitions)
    classifier: ClassifierConfig = field(default_factory=ClassifierConfig)
    features: FeatureConfig = field(default_factory=FeatureConfig)

    def __post_init__(self) -> None:
        if self.k_steps < 1:
            raise ValueError("ChainConfig.k_steps must be >= 1")
        if self.timeout_steps < 1:
            raise ValueError("ChainConfig.timeout_steps must be >= 1")
        if self.n_samples < 1 or self.min_hits < 1:
            raise ValueError("ChainConfig.n_samples and min_hits must be >= 1")
        if self.init_gradient_steps < 0:
            raise ValueError("ChainConfig.init_gradient_steps must be >= 0")
        if self.refit_every < 1:
            raise ValueError("ChainConfig.refit_every must be >= 1")
        if not 0.0 < self.start_cover_fraction <= 1.0:
            raise ValueError("ChainConfig.start_cover_fraction must be in (0, 1]")


def upgrade_saved_chain_config(d: dict, where: str = "chain") -> dict:
    """A saved :class:`ChainConfig` dict of an earlier version without the fields of removed variants
    (:func:`hmp.config.drop_retired`; also those of its features and classifier)."""
    out = drop_retired(d, RETIRED, where)
    if isinstance(out.get("features"), dict):
        out["features"] = drop_retired(out["features"], FEATURES_RETIRED, f"{where}.features")
    if isinstance(out.get("classifier"), dict):
        out["classifier"] = drop_retired(out["classifier"], CLASSIFIER_RETIRED, f"{where}.classifier")
    return out


@dataclass
class Trajectory:
    """One episode: states ``obs[0..T]`` and the ``T`` transitions between them."""

    obs: np.ndarray  # (T + 1, obs_dim) float32
    actions: np.ndarray  # (T, act_dim) float32
    rewards: np.ndarray  # (T,) float32
    terminated: np.ndarray  # (T,) bool (gymnasium terminated: collision or goal)
    goal: np.ndarray  # (T,) bool: transition t reached the goal
    truncated: bool = False  # the episode ended by its time limit

    def __len__(self) -> int:
        return len(self.rewards)


class TrajectoryRecorder:
    """Accumulates one episode's transitions into a :class:`Trajectory`."""

    def __init__(self, obs_dim: int = 8, act_dim: int = 1) -> None:
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.reset()

    def reset(self) -> None:
        self._obs: list[np.ndarray] = []
        self._act: list[np.ndarray] = []
        self._rew: list[float] = []
        self._term: list[bool] = []
        self._goal: list[bool] = []
        self.truncated = False

    def __len__(self) -> int:
        return len(self._rew)

    def append(self, obs, action, reward, next_obs, terminated, goal) -> None:
        if not self._obs:
            self._obs.append(np.asarray(obs, dtype=np.float32).reshape(self.obs_dim).copy())
        self._obs.append(np.asarray(next_obs, dtype=np.float32).reshape(self.obs_dim).copy())
        self._act.append(np.asarray(action, dtype=np.float32).reshape(self.act_dim).copy())
        self._rew.append(float(reward))
        self._term.append(bool(terminated))
        self._goal.append(bool(goal))

    def finish(self) -> Trajectory:
        return Trajectory(
            obs=np.asarray(self._obs, dtype=np.float32).reshape(-1, self.obs_dim),
            actions=np.asarray(self._act, dtype=np.float32).reshape(-1, self.act_dim),
            rewards=np.asarray(self._rew, dtype=np.float32),
            terminated=np.asarray(self._term, dtype=bool),
            goal=np.asarray(self._goal, dtype=bool),
            truncated=self.truncated,
        )


def label_trajectory(in_term: np.ndarray, goal: np.ndarray, excluded: np.ndarray, k_steps: int) -> np.ndarray:
    """Paper II.D labelling of one episode's states ``s_0 .. s_{T-1}``.

    Args:
        in_term: ``(T + 1,)`` bool, ``s_t`` in the termination set.
        goal: ``(T,)`` bool, transition ``t`` reached the goal (always a termination).
        excluded: ``(T,)`` bool, states not to label (already covered / in the termination set).
        k_steps: K.

    Returns ``(T,)`` int8: 1 when the termination set is reached within ``K`` steps of ``s_t`` (i.e. the
    first ``t' >= t`` with ``s_{t'+1}`` in it or a goal at ``t'`` has ``t' + 1 - t <= K``), 0 otherwise,
    -1 for excluded states.
    """
    in_term = np.asarray(in_term, dtype=bool)
    goal = np.asarray(goal, dtype=bool)
    T = len(goal)
    if len(in_term) != T + 1:
        raise ValueError(f"in_term has {len(in_term)} entries for {T} transitions (need T + 1)")
    hit = goal | in_term[1:]
    labels = np.zeros(T, dtype=np.int8)
    next_hit = -1  # index of the first hit at or after t
    for t in range(T - 1, -1, -1):
        if hit[t]:
            next_hit = t
        if next_hit >= 0 and next_hit + 1 - t <= k_steps:
            labels[t] = 1
    labels[np.asarray(excluded, dtype=bool) | in_term[:T]] = -1
    return labels


class SkillChain:
    """Builds and trains options by skill chaining (module docstring).

    The chain does not own the library: methods take ``options``, the executable options in library
    order, and the caller (:class:`hmp.hrl.MPManager`) adds finished options to its library.

    Args:
        config: chaining settings.
        obs_dim: state size (8).
        seed: base seed (options get ``seed + 1000 * id``).
    """

    def __init__(
        self,
        config: ChainConfig = ChainConfig(),
        obs_dim: int = 8,
        seed: int = 0,
    ) -> None:
        self.config = config
        self.obs_dim = int(obs_dim)
        self.seed = int(seed)
        self.feature_map = FeatureMap(config.features)
        self.gathering: Option | None = None
        self.complete = False
        self.chain: list[Option] = []  # options created by chaining, goal first (explicit data)
        self.start_states: deque[np.ndarray] = deque(maxlen=config.start_window)
        self.next_id = 0

    # ------------------------------------------------------------------ creation
    def new_option(
        self,
        termination: TerminationKind,
        parent: Option | None,
        created: CreationInfo,
        donor: BaseLearner,
    ) -> Option:
        """A new GATHERING option (becomes :attr:`gathering`) whose policy is a copy of ``donor`` (the
        fallback; :meth:`initialise` copies it again as it is then)."""
        if self.gathering is not None:
            raise RuntimeError(f"{self.gathering.name} is still gathering; one option gathers at a time")
        oid = self.next_id
        self.next_id += 1
        seed = self.seed + 1000 * (oid + 1)
        option = Option(
            id=oid,
            classifier=InitiationClassifier(self.feature_map, self.config.classifier, seed=seed),
            policy=donor.clone(seed=seed),
            buffer=ReplayBuffer(self.config.option_buffer_size, self.obs_dim, 1, seed=seed),
            termination=termination,
            parent=parent,
            timeout_steps=self.config.timeout_steps,
            created=created,
            max_samples=self.config.max_samples,
        )
        self.gathering = option
        return option

    # ------------------------------------------------------------------ labelling
    def termination_mask(self, option: Option, states: np.ndarray, options: Sequence[Option],
                         matrix: np.ndarray | None = None) -> np.ndarray:
        """``(T,)`` bool: states in ``option``'s termination set (the goal is handled by the caller)."""
        if matrix is None:
            matrix = initiation_matrix(options, states)
        none = np.zeros(len(states), dtype=bool)
        parent = [j for j, o in enumerate(options) if o is option.parent]
        in_parent = matrix[:, parent[0]].copy() if parent else none  # a parent not executable: empty set
        others = [j for j, o in enumerate(options) if o is not option]
        in_others = matrix[:, others].any(axis=1) if others else none
        return option.termination.ends(in_parent, in_others)

    def gather(self, traj: Trajectory, options: Sequence[Option]) -> dict:
        """Label ``traj`` for the gathering option; store its samples and positive transitions.

        ``options``: the executable options (their union is the covered region, whose states are not
        labelled). Returns counts ``{"positives", "negatives", "ready"}``.
        """
        option = self.gathering
        if option is None or len(traj) == 0:
            return {"positives": 0, "negatives": 0, "ready": False}
        matrix = initiation_matrix(options, traj.obs)
        covered = matrix.any(axis=1)
        in_term = self.termination_mask(option, traj.obs, options, matrix)
        labels = label_trajectory(in_term, traj.goal, covered[:-1], self.config.k_steps)
        pos = np.flatnonzero(labels == 1)
        neg = np.flatnonzero(labels == 0)
        option.positives.add(traj.obs[pos])
        option.negatives.add(traj.obs[neg])
        option.stats.gathering_episodes += 1
        if len(pos):
            option.stats.hits += 1
            option.buffer.add_batch(traj.obs[pos], traj.actions[pos], traj.rewards[pos], traj.obs[pos + 1],
                                    traj.terminated[pos], 1)
        return {"positives": int(len(pos)), "negatives": int(len(neg)), "ready": self.ready(option)}

    def ready(self, option: Option) -> bool:
        return len(option.positives) >= self.config.n_samples and option.stats.hits >= self.config.min_hits

    def overdue(self, option: Option) -> bool:
        """Gathered for ``max_gathering_episodes`` without becoming ready."""
        return option.stats.gathering_episodes >= self.config.max_gathering_episodes

    def can_fit_anyway(self, option: Option) -> bool:
        return len(option.positives) >= self.config.min_fit_samples and option.stats.hits >= 1

    def abandon(self) -> Option | None:
        """Drop the gathering option (it never enters a library)."""
        option, self.gathering = self.gathering, None
        return option

    # ------------------------------------------------------------------ initialisation
    def initialise(self, option: Option, donor: BaseLearner | None, epoch: int) -> dict:
        """Fit the classifier, copy the donor policy, train at most ``init_gradient_steps`` steps.

        GATHERING -> TRAINING. Returns ``{"fitted", "init_gradient_steps"}``; if the fit fails (no
        finite positives) the option stays GATHERING.
        """
        if not option.classifier.fit(option.positives.data):
            return {"fitted": False, "init_gradient_steps": 0}
        if donor is not None:
            option.policy = donor.clone(seed=self.seed + 1000 * (option.id + 1))
        bs = option.policy.config.batch_size
        n_steps = self.config.init_gradient_steps if len(option.buffer) >= bs else 0
        for _ in range(n_steps):
            option.policy.update(option.buffer.sample(bs))
        option.stats.init_gradient_steps = n_steps
        option.stats.fitted_epoch = int(epoch)
        option.phase = Phase.TRAINING
        if option is self.gathering:
            self.gathering = None
        if option.created.kind == "chain":
            self.chain.append(option)
        return {"fitted": True, "init_gradient_steps": n_steps}

    # ------------------------------------------------------------------ executions
    def record_execution(self, option: Option, states: np.ndarray, success: bool, epoch: int) -> dict:
        """Label one finished execution (``states``: the states it acted in, first = start state).

        Success: the last ``K`` states are positives; failure: the start state is a negative.
        TRAINING options refit every ``refit_every`` executions and become TRAINED after
        ``training_executions``. Returns ``{"refit", "trained"}``.
        """
        states = np.asarray(states, dtype=np.float32).reshape(-1, self.obs_dim)
        st = option.stats
        st.executions += 1
        if success:
            st.successes += 1
            option.positives.add(states[-self.config.k_steps:])
        else:
            st.failures += 1
            if len(states):
                option.negatives.add(states[:1])
        out = {"refit": False, "trained": False}
        if option.phase is Phase.TRAINING:
            if st.executions % self.config.refit_every == 0 and len(option.positives):
                out["refit"] = option.classifier.fit(option.positives.data)
                st.refits += int(out["refit"])
            if st.executions >= self.config.training_executions:
                option.phase = Phase.TRAINED
                st.trained_epoch = int(epoch)
                out["trained"] = True
        return out

    # ------------------------------------------------------------------ completion
    def update_completion(self, start_state: np.ndarray | None, options: Sequence[Option]) -> bool:
        """Record an episode start state; set and return :attr:`complete` (paper II.D's stop rule)."""
        if start_state is not None:
            self.start_states.append(np.asarray(start_state, dtype=np.float32).copy())
        if self.complete or not self.start_states or not any(o.executable for o in options):
            return self.complete
        covered = initiation_matrix(options, np.asarray(self.start_states)).any(axis=1)
        self.complete = bool(covered.mean() >= self.config.start_cover_fraction)
        return self.complete

    def start_coverage(self, options: Sequence[Option]) -> float:
        if not self.start_states:
            return 0.0
        return float(initiation_matrix(options, np.asarray(self.start_states)).any(axis=1).mean())
