"""Settings of the hierarchical agent: :class:`HierarchicalConfig`, one :class:`~hmp.rl.schedules.LearnSchedule`
per learner.

The config holds the paper's method (II.A-E, Table I) with hmp's choices where the paper names none, and
the two variants a committed profile runs (``experiments/profiles/mps-shared-critic.yaml``):
``mp_critic`` and ``fallback_update_mode``, plus the manager's ``novelty_cooldown_episodes`` and
``grow_radius`` (:class:`~hmp.hrl.manager.ManagerConfig`).

The pilots' other variants left the core (issue 29). A saved config of an earlier version (a committed
run's ``agent.json`` or ``mp_policy.json``, or a profile's ``agents: {mps: ...}``) still loads through
:func:`upgrade_saved_config`: its timing fields become the schedules (a schedule's ``every_steps``, its
name before issue 43, is ``train_every_steps``), and a removed variant's field is dropped where it holds
its default (the run did not use the variant) and refused where it does not, naming the commit whose code
runs it (``experiments/results/pilots/README.md``, "Variants that left the core"). Issue 30's
``decision_margin`` is the critic decision's ``margin`` since issue 43 (``decision: {kind: critic, margin: M}``),
and the decision layer's ``upper_epsilon``, ``upper_epsilon_after_new_mp`` and ``ddqn_schedule`` are the
decider's ``epsilon``, ``epsilon_after_new_mp`` and ``schedule`` (``decision: {kind: ddqn, schedule: ...}``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hmp.config import RETIRED_VARIANTS_COMMIT, check_choice, drop_retired, move_setting
from hmp.hrl.deciders import Decision
from hmp.hrl.manager import RETIRED as MANAGER_RETIRED
from hmp.hrl.manager import ManagerConfig
from hmp.options.chain import ChainConfig, upgrade_saved_chain_config
from hmp.rl import EpsilonConfig, LearnSchedule

__all__ = ["HierarchicalConfig", "upgrade_saved_config", "VARIANTS_COMMIT"]

VARIANTS_COMMIT = RETIRED_VARIANTS_COMMIT  # the commit whose code runs every pilot variant


@dataclass(frozen=True)
class HierarchicalConfig:
    """Settings of :class:`~hmp.hrl.agent.HierarchicalAgent` (its module docstring explains each)."""

    chain: ChainConfig = field(default_factory=ChainConfig)
    manager: ManagerConfig = field(default_factory=ManagerConfig)
    # Exploration (hmp's schedules; the paper names none): each MP 0.2 -> 0.02 over 10,000 of its env steps;
    # the fallback 0.5 -> 0.05 over 20,000 of the steps it drives (the decision layer's: its own settings,
    # decision below)
    mp_epsilon: EpsilonConfig = EpsilonConfig("linear", 0.2, 0.02, 10_000)  # per env step of that MP
    fallback_epsilon: EpsilonConfig = EpsilonConfig("linear", 0.5, 0.05, 20_000)  # per fallback step
    # Where the fallback learns: "uncovered" (steps it drives, or whose state no MP covers) or "always"
    fallback_update_mode: str = "uncovered"
    # Which critic an MP's actor ascends: "own" (its DDPG's) or "fallback" (the fallback's, learned from
    # every step; the MP then takes actor steps only)
    mp_critic: str = "own"
    # Not in the paper. Every 8 env steps, not flat DDPG's 4: the MP agent trains a fallback, MPs and a DDQN;
    # at 4 its full run took 48 min against DDPG's 34 and the sweep 3.5 h, at 8 27 min and 2.6 h, with the
    # evaluation goal 78% -> 75% over 5 seeds (experiments/results/)
    fallback_schedule: LearnSchedule = LearnSchedule()
    mp_schedule: LearnSchedule = LearnSchedule()  # each learning MP (running MP first)
    max_mp_updates_per_step: int = 2  # MPs that learn on one step: the running MP, then others containing s
    # Not in the paper (one-step targets, eq. 2); issue 41: n-step returns in the fallback's and the MPs'
    # replay memories (hmp.hrl.replay, hmp.rl.nstep); the DDQN's SMDP transitions are unchanged
    n_step: int = 1
    # Who drives when nothing runs (hmp.hrl.deciders): a tagged mapping, {kind: ddqn} (the paper's decision
    # layer, with its epsilon, epsilon_after_new_mp and learn schedule) or {kind: critic, margin: M}
    # (critic-guided reuse, issue 30: the fallback or an available MP, whichever the fallback's critic values
    # highest, an MP only by more than M); a bare kind is the kind with its defaults. And the margin by which another candidate must beat a running MP for it to yield
    # (None: never)
    decision: Decision = field(default_factory=Decision)
    interrupt_margin: float | None = None
    # Where an MP drives better, the fallback learns from it (issue 30, design 1): each fallback update adds
    # a behaviour-cloning term towards the driving (else a covering) MP's actions, on that MP's states where
    # the fallback's critic values them above its own by more than the margin (None: never), with this
    # weight relative to the Q term (hmp.rl.DDPG.update: 0.4 is TD3+BC's balance, alpha = 2.5)
    cloning_margin: float | None = None
    cloning_weight: float = 0.4
    # MPs fitted from what worked, then frozen (issue 30, design 2; hmp.hrl.strategies): "none" (the paper: every
    # MP keeps learning) or "awr": at each stage change every MP created in the ended stage is fitted to the
    # actions of its memory by advantage-weighted regression in the fallback's critic (hmp.rl.DDPG.
    # fit_advantage_weighted), and from then on takes no gradient steps
    mp_fit: str = "none"
    mp_fit_beta: float = 1.0  # AWR's temperature, in standard deviations of the batch's advantages
    mp_fit_steps: int = 500  # gradient steps of each fit, on batches of the MP's memory
    mp_fit_max_weight: float = 20.0  # cap of a transition's weight exp(A / (beta * sd_A)) (Peng et al. use 20)

    def __post_init__(self) -> None:
        check_choice(self, "fallback_update_mode", ("always", "uncovered"))
        check_choice(self, "mp_critic", ("own", "fallback"))
        if not isinstance(self.decision, Decision):  # a kind's name or a mapping (a saved config, a profile)
            object.__setattr__(self, "decision", Decision(self.decision))
        if self.interrupt_margin is not None and not self.interrupt_margin >= 0:
            raise ValueError("HierarchicalConfig.interrupt_margin must be >= 0 (or None: never)")
        if self.cloning_margin is not None and not self.cloning_margin >= 0:
            raise ValueError("HierarchicalConfig.cloning_margin must be >= 0 (or None: never)")
        if not self.cloning_weight > 0:
            raise ValueError("HierarchicalConfig.cloning_weight must be > 0")
        check_choice(self, "mp_fit", ("none", "awr"))
        if not self.mp_fit_beta > 0:
            raise ValueError(f"HierarchicalConfig.mp_fit_beta must be > 0, got {self.mp_fit_beta!r}")
        steps = self.mp_fit_steps
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
            raise ValueError(f"HierarchicalConfig.mp_fit_steps must be an integer >= 1, got {steps!r}")
        if not self.mp_fit_max_weight >= 1:
            raise ValueError("HierarchicalConfig.mp_fit_max_weight must be >= 1 (a zero advantage weighs 1), "
                             f"got {self.mp_fit_max_weight!r}")
        if self.max_mp_updates_per_step < 0:
            raise ValueError("HierarchicalConfig.max_mp_updates_per_step must be >= 0")
        if isinstance(self.n_step, bool) or not isinstance(self.n_step, int) or self.n_step < 1:
            raise ValueError(f"HierarchicalConfig.n_step must be an integer >= 1, got {self.n_step!r}")
        learner = self.manager.fallback.kind
        ddpg_only = [name for name, used in (("mp_critic 'fallback'", self.mp_critic == "fallback"),
                                             ("cloning_margin", self.cloning_margin is not None),
                                             ("mp_fit 'awr'", self.mp_fit == "awr")) if used]
        if learner != "ddpg" and ddpg_only:  # each changes a DDPG actor's step
            raise ValueError(f"HierarchicalConfig: {', '.join(ddpg_only)} needs manager.fallback.kind 'ddpg', "
                             f"got {learner!r}")


# Fields of earlier versions whose variant left the core: the value that meant "not used"
_RETIRED = {
    "interrupt_outside_own": False, "mp_learning": "always", "critic_next_action": "fallback",
    "mp_update_every_steps": None, "ddqn_update_every_steps": None, "new_mp_exploration": "uniform",
    "mp_replay": "own", "share_transitions": True, "interrupt_on_novel": True,
}
# Timing fields of earlier versions -> (schedule, its field)
_SCHEDULES = ("fallback_schedule", "mp_schedule", "ddqn_schedule")
# The decision layer's settings before issue 43 (the agent's fields) -> the decider's (decision: {...})
_DECISION_MOVED = {"upper_epsilon": "epsilon", "upper_epsilon_after_new_mp": "epsilon_after_new_mp",
                   "ddqn_schedule": "schedule"}
_TIMING = {"update_every_steps": (_SCHEDULES, "train_every_steps"),
           "fallback_updates_per_step": (("fallback_schedule",), "gradient_steps"),
           "mp_updates_per_step": (("mp_schedule",), "gradient_steps"),
           "ddqn_updates_per_step": (("ddqn_schedule",), "gradient_steps")}


def upgrade_saved_config(d: dict, where: str = "config") -> dict:
    """A saved :class:`HierarchicalConfig` dict of any hmp version in this version's form (module docstring)."""
    out = drop_retired(d, _RETIRED, where)
    for old, (schedules, key) in _TIMING.items():
        if old in out:
            value = out.pop(old)
            for s in schedules:
                out[s] = {**out.get(s, {}), key: value}
    for s in _SCHEDULES:  # issue 43: every learner's LearnSchedule spells it train_every_steps
        if isinstance(out.get(s), dict):
            out[s] = move_setting(out[s], "every_steps", ("train_every_steps",), f"{where}.{s}")
    if any(old in out for old in _DECISION_MOVED):  # issue 43: the decision layer's settings are the decider's
        decision = out.get("decision")
        out = {**out, "decision": {"kind": decision} if isinstance(decision, str) else dict(decision or {})}
        for old, new in _DECISION_MOVED.items():
            out = move_setting(out, old, ("decision", new), where)
    if "decision_margin" in out:  # issue 43: the margin is the critic decision's own setting
        margin = out.pop("decision_margin")
        if margin:  # a margin under the DDQN decision is refused there, as it was
            out["decision"] = {**Decision(out.get("decision", "ddqn")), "margin": margin}
    if isinstance(out.get("manager"), dict):
        out["manager"] = drop_retired(out["manager"], MANAGER_RETIRED, f"{where}.manager")
    if isinstance(out.get("chain"), dict):
        out["chain"] = upgrade_saved_chain_config(out["chain"], f"{where}.chain")
    return out
