"""The hierarchical agent (paper II.A, II.E): DDQN over motion primitives, DDPG inside each.

Acting (:meth:`HierarchicalAgent.act`): while an MP runs, its DDPG acts. When none runs, the decision
layer picks one among the MPs *available* in the state (``s in I`` and ``s not in beta``; the others
are masked out of the DDQN's argmax). When no MP is available the manager's *fallback* (the global
DDPG) drives until one is. An MP runs until its termination set, its timeout, the goal or the
episode's end; with ``interrupt_on_novel`` also when the state becomes uncovered (a new situation:
the fallback, which learns from every step, takes over and the MP manager sees the novelty); with
``interrupt_outside_own`` (an experiment, off by default) also when it has left its own initiation set
for a state that another MP covers (a hand-over: the DDQN chooses again there, so an MP learned for one
situation does not drive on through another's).

Learning (:meth:`HierarchicalAgent.observe`), every env step:

* the fallback stores every transition and takes ``fallback_updates_per_step`` DDPG steps: on every
  step (``fallback_update_mode="always"``) or, the default ``"uncovered"``, only on steps it drives or
  whose state no MP covers (where it will drive, and what a new MP will be copied from); once the
  chain covers the route this saves about a third of the per-step cost (3 x 400-300 updates -> 2);
  its critic bootstraps from its own actor at ``s'`` or (``critic_next_action="hierarchy"``, an
  experiment) from the driver the agent would have there, so that it values the hierarchy that drives;
* intra-option DDPGs learn off-policy: the transition goes to the running MP's replay memory and (with
  ``share_transitions``) to that of every MP whose initiation set contains ``s``; each of at most
  ``max_mp_updates_per_step`` of them (running MP first) takes ``mp_updates_per_step`` DDPG steps once
  its memory holds a batch (``mp_replay="fallback"``, an experiment: it samples the fallback's memory of
  every step instead; ``mp_critic="fallback"``, another: it takes policy steps only, ascending the
  fallback's critic; ``mp_learning``, another: an MP learns only during the stage it was created in, or
  only until its initiation period ends, and is frozen after). The intra-option reward is the env
  reward (eqs. 9-13); ``terminated`` is the env's (collision, goal): an MP's value bootstraps through
  its termination set;
* the DDQN takes ``ddqn_updates_per_step`` steps on SMDP transitions ``(s0, o, R, s', terminated, k,
  mask(s'))`` with ``R = sum_{i<k} gamma^i r_i``, one per finished MP run (eqs. 6-8; the target
  discounts by ``gamma**k``). Runs of the fallback are not DDQN transitions;
* at the episode's end the MP manager labels the episode for the gathering MP, adds finished MPs to
  the library and the DDQN, and applies the novelty test (:mod:`hmp.hrl.manager`).

Exploration, epsilon-greedy in both layers (the paper names no schedule; these are hmp's):

* decision layer, per decision: ``upper_epsilon`` 1.0 -> 0.05 over 2000 decisions; after each new MP
  epsilon is at least ``upper_epsilon_after_new_mp`` (0.5 -> 0.05 over 500 decisions since it was
  added), so the new node gets tried; with ``new_mp_exploration="newest"`` (an experiment) that raised
  share of the decisions goes to the MPs added last, where they are available, and the other choices
  stay at the base schedule, so that exploring a new MP does not re-randomise the MPs that work;
* intra-option DDPG, per env step of that MP: ``mp_epsilon`` 0.2 -> 0.02 over 10,000 steps (an MP
  starts as a copy of the trained fallback);
* fallback, per env step it drives: ``fallback_epsilon`` 0.5 -> 0.05 over 20,000 steps. This is the
  "random walk" of paper II.D: a uniform random throttle/brake walk barely moves the car.

``act(obs, explore=False)`` is greedy in both layers. Evaluation calls ``act`` only (no ``observe``):
MPs still end at their termination set / timeout, nothing is stored or learnt.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hmp.files import load_array, load_arrays, load_json, load_tensors
from hmp.agent_interface import Agent
from hmp.hrl.library import MPLibrary, load_option, save_option
from hmp.hrl.manager import ManagerConfig, MPManager
from hmp.config import check_choice, config_from_dict, config_to_dict, json_default
from hmp.options.chain import ChainConfig, TrajectoryRecorder
from hmp.options.option import Phase
from hmp.rl import DDQN, EpsilonConfig

__all__ = ["HierarchicalConfig", "HierarchicalAgent", "FALLBACK"]

FALLBACK = -1  # "option index" of the fallback / global DDPG
FORMAT = "hmp.hierarchical/1"
LIBRARY_DESCRIPTION_FORMAT = "hmp.mplibrary-description/1"


@dataclass(frozen=True)
class HierarchicalConfig:
    """Settings of :class:`HierarchicalAgent` (module docstring explains each)."""

    chain: ChainConfig = field(default_factory=ChainConfig)
    manager: ManagerConfig = field(default_factory=ManagerConfig)
    upper_epsilon: EpsilonConfig = EpsilonConfig("linear", 1.0, 0.05, 2_000)  # per decision
    upper_epsilon_after_new_mp: EpsilonConfig = EpsilonConfig("linear", 0.5, 0.05, 500)  # per decision
    # What the raised epsilon after a new MP does: "uniform" (the default) draws among all the available
    # MPs, "newest" (an experiment of issue 12) tries the MPs added last where they are available, and
    # elsewhere leaves the DDQN's choices among the MPs that already work at the base schedule
    new_mp_exploration: str = "uniform"
    mp_epsilon: EpsilonConfig = EpsilonConfig("linear", 0.2, 0.02, 10_000)  # per env step of that MP
    fallback_epsilon: EpsilonConfig = EpsilonConfig("linear", 0.5, 0.05, 20_000)  # per fallback step
    fallback_updates_per_step: int = 1
    fallback_update_mode: str = "uncovered"  # "always" | "uncovered" (module docstring)
    mp_updates_per_step: int = 1
    max_mp_updates_per_step: int = 2
    ddqn_updates_per_step: int = 1
    share_transitions: bool = True
    # Where an MP's DDPG samples its batches: "own" (its replay memory: its executions, and with
    # share_transitions every transition inside its set) or "fallback" (the fallback's memory of every
    # step; an experiment: an MP then learns from as much data as the fallback does)
    mp_replay: str = "own"
    # Which critic an MP's actor ascends: "own" (its DDPG's, learned from its memory) or "fallback" (an
    # experiment: the fallback's critic, learned from every step; the MP then takes policy steps only)
    mp_critic: str = "own"
    # When an MP's policy learns: "always" (every step it receives), "own_stage" (only during the experiment
    # stage it was created in; it is frozen after) or "until_trained" (only until its initiation period
    # ends, Phase.TRAINED, as deep skill chaining freezes the classifier). An experiment of issue 12 (does
    # freezing keep what an MP learned for its situation through the test stage?)
    mp_learning: str = "always"
    # Whose action at s' the fallback's critic bootstraps from: "fallback" (its own actor's: the critic is
    # the value of the fallback driving on) or "hierarchy" (an experiment of issue 12: the driver the
    # agent would have at s', the running MP if it goes on, else the DDQN's greedy MP among those available
    # there, else the fallback; with mp_critic="fallback" every MP then ascends the value of the whole
    # hierarchy, which is what drives, instead of the value of a fallback that drives a quarter of it)
    critic_next_action: str = "fallback"
    interrupt_on_novel: bool = True
    interrupt_outside_own: bool = False  # module docstring ("hand-over"); an experiment of issue 12
    # Learn every N env steps (every layer; the MPs and the DDQN unless their own rates below are set).
    # Not in the paper. 8, not flat DDPG's 4: the MP agent trains a fallback, MPs and a DDQN; at 4 its
    # full run took 48 min against DDPG's 34 and the sweep 3.5 h, at 8 27 min and 2.6 h, with the
    # evaluation goal 78% -> 75% over 5 seeds (experiments/results/).
    update_every_steps: int = 8
    # The MPs' and the DDQN's own learning rates, every N env steps (None: update_every_steps, the
    # default). An experiment of issue 12: the fallback, whose critic the MPs' actors ascend with
    # mp_critic="fallback", learning at flat DDPG's rate while the upper layers learn at half of it
    mp_update_every_steps: int | None = None
    ddqn_update_every_steps: int | None = None

    def __post_init__(self) -> None:
        check_choice(self, "fallback_update_mode", ("always", "uncovered"))
        for name in ("update_every_steps", "mp_update_every_steps", "ddqn_update_every_steps"):
            value = getattr(self, name)
            if value is None and name != "update_every_steps":
                continue
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"HierarchicalConfig.{name} must be >= 1 (an integer), got {value!r}")
        check_choice(self, "mp_replay", ("own", "fallback"))
        check_choice(self, "mp_critic", ("own", "fallback"))
        check_choice(self, "mp_learning", ("always", "own_stage", "until_trained"))
        check_choice(self, "critic_next_action", ("fallback", "hierarchy"))
        check_choice(self, "new_mp_exploration", ("uniform", "newest"))


class HierarchicalAgent(Agent):
    """MPs + MP manager + DDQN behind the :class:`~hmp.hrl.interface.Agent` interface.

    Args:
        obs_dim: state size (8).
        obs_low, obs_high: finite observation bounds used to scale network inputs (both or neither).
        config: settings.
        seed: seeds every network, buffer and exploration draw.
    """

    name = "mps"

    def __init__(
        self,
        obs_dim: int = 8,
        obs_low: np.ndarray | None = None,
        obs_high: np.ndarray | None = None,
        config: HierarchicalConfig = HierarchicalConfig(),
        seed: int = 0,
    ) -> None:
        self.obs_dim = int(obs_dim)
        self.obs_low = None if obs_low is None else np.asarray(obs_low, dtype=np.float32)
        self.obs_high = None if obs_high is None else np.asarray(obs_high, dtype=np.float32)
        self.config = config
        self.seed = int(seed)
        self.manager = MPManager(config.manager, config.chain, obs_dim, self.obs_low, self.obs_high, seed)
        self.rng = np.random.default_rng(seed + 7)
        self._upper_eps = config.upper_epsilon.make()
        self._upper_eps_new = config.upper_epsilon_after_new_mp.make()
        self._mp_eps = config.mp_epsilon.make()
        self._fb_eps = config.fallback_epsilon.make()
        self.gamma = config.manager.ddqn.gamma
        # counters
        self.epoch = 0  # learning episodes finished
        self.step = 0  # learning env steps observed
        self.n_decisions = 0  # exploring decisions of the DDQN (its epsilon counter)
        self.decisions_at_new_mp: int | None = None
        self.newest_mps: list[int] = []  # library indices of the MPs added last (new_mp_exploration="newest")
        self.fallback_steps = 0  # exploring steps of the fallback (its epsilon counter)
        self.fallback_next_driver: np.ndarray | None = None  # see _driver_memory
        self._reset_episode()

    @classmethod
    def from_env(cls, env, config: HierarchicalConfig = HierarchicalConfig(), seed: int = 0) -> HierarchicalAgent:
        """Bounds from ``env.observation_space`` (must be finite)."""
        space = env.observation_space
        return cls(int(np.prod(space.shape)), space.low, space.high, config, seed)

    # ------------------------------------------------------------------ conveniences
    @property
    def library(self) -> MPLibrary:
        return self.manager.library

    @property
    def ddqn(self) -> DDQN | None:
        return self.manager.ddqn

    def set_stage(self, stage: str) -> None:
        """Label recorded in the creation metadata of MPs made from now on."""
        self.manager.stage = str(stage)

    def _reset_episode(self) -> None:
        self._cur = None  # None: nothing running; FALLBACK; or a library index
        self._s0 = None
        self._R = 0.0
        self._k = 0
        self._exec_states: list[np.ndarray] = []
        self._pending = False  # act() was called and no observe() followed yet
        self._cache = None  # (obs, inside, avail, covered) of the latest next_obs
        self._rec = TrajectoryRecorder(self.obs_dim, 1)
        self._ep = {"mps_used": [], "decisions": 0, "fallback_steps": 0, "mp_steps": 0, "return": 0.0,
                    "interrupts": 0, "timeouts": 0, "terminations": 0}
        self._episode_open = False

    # ------------------------------------------------------------------ epsilon
    def upper_epsilon(self) -> float:
        """The decision layer's uniform epsilon (raised after a new MP unless ``new_mp_exploration="newest"``)."""
        eps = self._upper_eps(self.n_decisions)
        if self.config.new_mp_exploration == "uniform" and self.decisions_at_new_mp is not None:
            eps = max(eps, self._upper_eps_new(self.n_decisions - self.decisions_at_new_mp))
        return eps

    def new_mp_epsilon(self) -> float:
        """With ``new_mp_exploration="newest"``: the chance that a decision tries one of the newest MPs."""
        if self.config.new_mp_exploration != "newest" or self.decisions_at_new_mp is None:
            return 0.0
        return self._upper_eps_new(self.n_decisions - self.decisions_at_new_mp)

    def _evaluate(self, obs: np.ndarray):
        c = self._cache
        if c is not None and np.array_equal(c[0], obs):
            return c[1], c[2], c[3]
        inside, avail, covered = self.library.evaluate(obs)
        self._cache = (obs.copy(), inside, avail, covered)
        return inside, avail, covered

    # ------------------------------------------------------------------ acting
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32).reshape(self.obs_dim)
        if self._pending:  # no observe() since the last act(): advance the running MP without learning
            self._advance_unobserved(obs)
        if self._cur is None:
            self._decide(obs, explore)
        if self._cur == FALLBACK:
            eps = self._fb_eps(self.fallback_steps) if explore else 0.0
            if explore:
                self.fallback_steps += 1
            action = self.manager.fallback.act(obs, eps, self.rng)
        else:
            option = self.library[self._cur]
            eps = self._mp_eps(option.n_policy_steps) if explore else 0.0
            if explore:
                option.n_policy_steps += 1
            action = option.policy.act(obs, eps, self.rng)
        self._pending = True
        return np.asarray(action, dtype=np.float32).reshape(1)

    def _decide(self, obs: np.ndarray, explore: bool) -> None:
        _, avail, _ = self._evaluate(obs)
        if avail.any() and self.ddqn is not None:
            trying = explore and self.config.new_mp_exploration == "newest"
            newest = [i for i in self.newest_mps if avail[i]] if trying else []
            if newest and self.rng.random() < self.new_mp_epsilon():
                idx = newest[int(self.rng.integers(len(newest)))]
            else:
                eps = self.upper_epsilon() if explore else 0.0
                idx = self.ddqn.act(obs, avail, eps, self.rng)
            if explore:
                self.n_decisions += 1
            self._ep["decisions"] += 1
            mp_id = self.library[idx].id
            if mp_id not in self._ep["mps_used"]:
                self._ep["mps_used"].append(mp_id)
        else:
            idx = FALLBACK
        self._cur, self._s0, self._R, self._k = idx, obs.copy(), 0.0, 0
        self._exec_states = []

    def _end_reason(self, next_obs: np.ndarray, goal: bool, done: bool) -> str | None:
        inside, avail, covered = self._evaluate(next_obs)
        if self._cur == FALLBACK:
            if done:
                return "episode_end"
            return "mp_available" if avail.any() else None
        if goal:
            return "goal"
        if done:
            return "episode_end"
        if self.library.terminal_from_inside(self._cur, inside):
            return "termination"
        if self._k >= self.library[self._cur].timeout_steps:
            return "timeout"
        if self.config.interrupt_on_novel and not covered:
            return "novel"
        if self.config.interrupt_outside_own and covered and not inside[self._cur]:
            return "handover"
        return None

    def _advance_unobserved(self, obs: np.ndarray) -> None:
        self._pending = False
        if self._cur is None:
            return
        self._k += 1
        reason = self._end_reason(obs, False, False)
        if reason is not None:
            self._cur = None

    # ------------------------------------------------------------------ learning
    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        obs = np.asarray(obs, dtype=np.float32).reshape(self.obs_dim)
        next_obs = np.asarray(next_obs, dtype=np.float32).reshape(self.obs_dim)
        a = np.asarray(action, dtype=np.float32).reshape(1)
        r = float(reward)
        terminated, truncated = bool(terminated), bool(truncated)
        goal = bool(info.get("goal", False)) if info else False
        done = terminated or truncated
        cfg = self.config
        mgr = self.manager
        if self._cur is None:  # observe without act (e.g. replayed data): attribute it to a decision now
            self._decide(obs, explore=False)
        self._pending = False
        self._episode_open = True
        self._rec.append(obs, a, r, next_obs, terminated, goal)
        self.step += 1
        self._ep["return"] += r
        metrics: dict[str, float] = {}

        # 1) replay memories
        row = mgr.fallback_buffer.pos
        mgr.fallback_buffer.add(obs, a, r, next_obs, terminated)
        if cfg.critic_next_action == "hierarchy":
            self._driver_memory()[row] = FALLBACK  # until step 3 knows who drives at next_obs
        receivers: list[int] = [] if self._cur == FALLBACK else [self._cur]
        if cfg.share_transitions and len(self.library):
            inside, _, _ = self._evaluate(obs)
            receivers += [int(j) for j in np.flatnonzero(inside) if int(j) != self._cur]
        for j in receivers:
            self.library[j].buffer.add(obs, a, r, next_obs, terminated)

        # 2) learning (every ``update_every_steps`` env steps; the MPs and the DDQN at their own rates if set)
        fallback_learn_now = self.step % cfg.update_every_steps == 0
        mps_learn_now = self.step % (cfg.mp_update_every_steps or cfg.update_every_steps) == 0
        ddqn_learn_now = self.step % (cfg.ddqn_update_every_steps or cfg.update_every_steps) == 0
        fb = mgr.fallback
        fb_learns = (cfg.fallback_update_mode == "always" or self._cur == FALLBACK
                     or not self._evaluate(obs)[2])
        fb_ready = len(mgr.fallback_buffer) >= max(fb.config.learning_starts, fb.config.batch_size)
        if fallback_learn_now and fb_learns and fb_ready:
            for _ in range(cfg.fallback_updates_per_step):
                if cfg.critic_next_action == "hierarchy":
                    batch, rows = mgr.fallback_buffer.sample_rows(fb.config.batch_size)
                    m = fb.update(batch, self._hierarchy_next_action(batch, rows))
                else:
                    m = fb.update(mgr.fallback_buffer.sample(fb.config.batch_size))
                metrics.update({f"fallback_{k}": v for k, v in m.items()})  # critic_loss, actor_loss, q_mean
        learners = [j for j in receivers if self._mp_learns(self.library[j])] if mps_learn_now else []
        for j in learners[: cfg.max_mp_updates_per_step]:
            o = self.library[j]
            bs = o.policy.config.batch_size
            memory = mgr.fallback_buffer if cfg.mp_replay == "fallback" else o.buffer
            if len(memory) >= bs:
                for _ in range(cfg.mp_updates_per_step):
                    if cfg.mp_critic == "fallback":
                        o.policy.update_actor_against(memory.sample(bs), fb)
                    else:
                        o.policy.update(memory.sample(bs))
        if ddqn_learn_now and self.ddqn is not None and len(mgr.upper_buffer) >= max(self.ddqn.config.learning_starts, 1):
            for _ in range(cfg.ddqn_updates_per_step):
                m = self.ddqn.update(mgr.upper_buffer.sample(self.ddqn.config.batch_size))
                metrics.update(ddqn_loss=m["loss"], ddqn_q_mean=m["q_mean"])

        # 3) SMDP bookkeeping of the running option
        if self._cur == FALLBACK:
            self._ep["fallback_steps"] += 1
        else:
            self._R += (self.gamma ** self._k) * r
            self._exec_states.append(obs)
            self._ep["mp_steps"] += 1
        self._k += 1
        metrics["option"] = float(self._cur)
        reason = self._end_reason(next_obs, goal, done)
        if cfg.critic_next_action == "hierarchy" and not terminated:
            self._driver_memory()[row] = self._next_driver(next_obs, reason)
        if reason is not None:
            self._close_option(next_obs, terminated, truncated, goal, reason)
        if done:
            self._rec.truncated = truncated and not terminated
            self._finish_episode()
        return metrics

    def _driver_memory(self) -> np.ndarray:
        """Per row of the fallback's replay memory, the driver at its ``s'`` (``critic_next_action=
        "hierarchy"`` only; the default keeps none). Made at first use: rows stored before then bootstrap
        from the fallback, as in the default."""
        if self.fallback_next_driver is None:
            self.fallback_next_driver = np.full(self.manager.fallback_buffer.capacity, FALLBACK, dtype=np.int64)
        return self.fallback_next_driver

    def _next_driver(self, next_obs: np.ndarray, reason: str | None) -> int:
        """Who drives at ``next_obs`` when the agent acts greedily from there: the running option (an MP or
        the fallback) if it goes on (``reason`` None), else the DDQN's best MP among those available, else
        the fallback. Reads the DDQN's Q values, draws nothing."""
        if reason is None:
            return int(self._cur)
        _, avail, _ = self._evaluate(next_obs)
        if self.ddqn is None or not avail.any():
            return FALLBACK
        q = np.where(avail, self.ddqn.q_values(next_obs), -np.inf)
        return int(np.argmax(q))

    def _hierarchy_next_action(self, batch, rows: np.ndarray) -> torch.Tensor:
        """``a'`` of each sampled row of the fallback's memory: the target actor of the driver stored for
        its ``s'`` (:meth:`_next_driver`)."""
        next_obs = torch.from_numpy(np.ascontiguousarray(batch.next_obs))
        drivers = self._driver_memory()[rows]
        action = torch.empty(len(drivers), self.manager.fallback.act_dim)
        for d in np.unique(drivers):  # one target-actor pass per driver, on its rows only
            policy = self.manager.fallback if d == FALLBACK else self.library[int(d)].policy
            sel = torch.from_numpy(drivers == d)
            action[sel] = policy.target_action(next_obs[sel])
        return action

    def _mp_learns(self, option) -> bool:
        """Whether ``option``'s policy takes gradient steps now (``HierarchicalConfig.mp_learning``)."""
        rule = self.config.mp_learning
        if rule == "own_stage":
            return option.created.stage == self.manager.stage
        if rule == "until_trained":
            return option.phase is not Phase.TRAINED
        return True

    def _close_option(self, next_obs, terminated: bool, truncated: bool, goal: bool, reason: str) -> None:
        idx = self._cur
        self._cur = None
        if idx == FALLBACK or idx is None:
            return
        option = self.library[idx]
        option.stats.steps_executed += self._k
        _, avail, _ = self._evaluate(next_obs)
        self.manager.upper_buffer.add(self._s0, idx, self._R, next_obs, terminated, self._k,
                                      np.zeros_like(avail) if terminated else avail)
        if reason in ("goal", "termination"):
            success = True
            self._ep["terminations"] += 1
        elif reason == "timeout" or (reason == "episode_end" and terminated and not goal):
            success = False
            self._ep["timeouts"] += int(reason == "timeout")
        else:  # truncated episode, or interrupted (a novel state, a hand-over): no label
            success = None
            self._ep["interrupts"] += int(reason in ("novel", "handover"))
        if success is not None:
            self.manager.record_execution(option, np.asarray(self._exec_states), success, self.epoch, self.step)

    def _finish_episode(self) -> dict:
        traj = self._rec.finish()
        n_before = self.manager.n_mps
        summary = self.manager.end_episode(traj, self.epoch, self.step)
        if self.manager.n_mps > n_before and n_before > 0:
            self.decisions_at_new_mp = self.n_decisions
            self.newest_mps = list(range(n_before, self.manager.n_mps))
        out = {
            "epoch": self.epoch,
            "n_mps": self.manager.n_mps,
            "mps_used": list(self._ep["mps_used"]),
            "decisions": self._ep["decisions"],
            "fallback_steps": self._ep["fallback_steps"],
            "mp_steps": self._ep["mp_steps"],
            "mp_terminations": self._ep["terminations"],
            "mp_timeouts": self._ep["timeouts"],
            "mp_interrupts": self._ep["interrupts"],
            "uncovered_steps": summary["uncovered_steps"],
            "novel": summary["novel"],
            "mps_added": summary["added"],
            "mps_started": summary["started"],
            "mps_discarded": summary["discarded"],
            "chain_complete": summary["chain_complete"],
            "gathering": summary["gathering"],
            "upper_epsilon": self.upper_epsilon(),
            "fallback_epsilon": self._fb_eps(self.fallback_steps),
        }
        self.epoch += 1
        self._reset_episode()
        self._last_episode = out
        self._finished = True
        return out

    def end_episode(self) -> dict[str, Any]:
        if self._episode_open:  # the caller stopped before terminated/truncated: close as truncated
            self._close_option(self._rec._obs[-1] if self._rec._obs else np.zeros(self.obs_dim), False, True,
                               False, "episode_end")
            self._rec.truncated = True
            return self._finish_episode()
        if getattr(self, "_finished", False):  # observe() already finished it
            self._finished = False
            return self._last_episode
        out = {  # an episode without observe() (evaluation)
            "epoch": self.epoch,
            "n_mps": self.manager.n_mps,
            "mps_used": list(self._ep["mps_used"]),
            "decisions": self._ep["decisions"],
        }
        self._reset_episode()
        return out

    # ------------------------------------------------------------------ inspection
    def metrics(self) -> dict[str, Any]:
        cur = self._cur
        cur_id = -1 if cur is None or cur == FALLBACK else self.library[cur].id
        g = self.manager.chain.gathering
        return {
            "n_mps": self.manager.n_mps,
            "current_mp": cur_id,
            "current_mp_name": "fallback" if cur == FALLBACK else ("none" if cur is None else self.library[cur].name),
            "mps_used": list(self._ep["mps_used"]),
            "epoch": self.epoch,
            "step": self.step,
            "chain_complete": self.manager.chain.complete,
            "gathering": None if g is None else g.id,
            "ddqn_actions": 0 if self.ddqn is None else self.ddqn.n_actions,
            "upper_epsilon": self.upper_epsilon(),
        }

    def describe_library(self) -> dict:
        """The library as plain data, without weights (a run keeps it as ``mp_library.json``, which
        ``hmp mps list/show`` read where no checkpoint is): one row per MP and the manager's events."""
        return {"format": LIBRARY_DESCRIPTION_FORMAT, "n_mps": self.manager.n_mps, "mps": self.library.describe(),
                "events": self.manager.events}

    # ------------------------------------------------------------------ persistence
    def save(self, directory: str | Path, include_buffers: bool = False) -> None:
        """Library, fallback, DDQN, counters (and, with ``include_buffers``, every replay memory)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        mgr = self.manager
        self.library.save(d / "library", include_buffers)
        torch.save(mgr.fallback.state_dict(), d / "fallback.pt")
        if self.ddqn is not None:
            torch.save(self.ddqn.state_dict(), d / "ddqn.pt")
        g = mgr.chain.gathering
        gathering = save_option(g, d / "gathering", include_buffers) if g is not None else None
        if include_buffers:
            np.savez(d / "fallback_buffer.npz", **mgr.fallback_buffer.state_dict())
            if self.fallback_next_driver is not None:
                np.save(d / "fallback_next_driver.npy", self.fallback_next_driver[: len(mgr.fallback_buffer)])
            if mgr.upper_buffer is not None:
                np.savez(d / "upper_buffer.npz", **mgr.upper_buffer.state_dict())
        meta = {
            "format": FORMAT,
            "config": config_to_dict(self.config),
            "obs_dim": self.obs_dim,
            "obs_low": None if self.obs_low is None else self.obs_low.tolist(),
            "obs_high": None if self.obs_high is None else self.obs_high.tolist(),
            "seed": self.seed,
            "counters": {"epoch": self.epoch, "step": self.step, "n_decisions": self.n_decisions,
                         "decisions_at_new_mp": self.decisions_at_new_mp, "fallback_steps": self.fallback_steps,
                         "newest_mps": self.newest_mps},
            "rng_state": self.rng.bit_generator.state,
            "manager": mgr.state(),
            "gathering": gathering,
        }
        (d / "agent.json").write_text(json.dumps(meta, indent=2, default=json_default))

    def save_checkpoint(self, directory: str | Path) -> None:
        self.save(directory, include_buffers=True)

    @classmethod
    def load(cls, directory: str | Path) -> HierarchicalAgent:
        d = Path(directory)
        meta = load_json(d / "agent.json")
        if meta.get("format") != FORMAT:
            raise ValueError(f"{d / 'agent.json'}: format {meta.get('format')!r}, expected {FORMAT!r}")
        config = config_from_dict(HierarchicalConfig, meta["config"], "config")
        low = None if meta["obs_low"] is None else np.asarray(meta["obs_low"], dtype=np.float32)
        high = None if meta["obs_high"] is None else np.asarray(meta["obs_high"], dtype=np.float32)
        agent = cls(int(meta["obs_dim"]), low, high, config, int(meta["seed"]))
        mgr = agent.manager
        lib = MPLibrary.load(d / "library")
        lib.feature_map = mgr.chain.feature_map
        for o in lib:
            o.classifier.feature_map = mgr.chain.feature_map
            if o.optimistic is not None:
                o.optimistic.feature_map = mgr.chain.feature_map
        mgr.library = lib
        mgr.fallback.load_state_dict(load_tensors(d / "fallback.pt"))
        if (d / "ddqn.pt").exists():
            sd = load_tensors(d / "ddqn.pt")
            mgr.ddqn = DDQN(agent.obs_dim, int(sd["n_actions"]), config.manager.ddqn, low, high, seed=agent.seed + 3)
            mgr.ddqn.load_state_dict(sd)
            mgr.upper_buffer = mgr.ddqn.make_buffer(seed=agent.seed + 4)
            if (d / "upper_buffer.npz").exists():
                mgr.upper_buffer.load_state_dict(load_arrays(d / "upper_buffer.npz"))
        if (d / "fallback_buffer.npz").exists():
            mgr.fallback_buffer.load_state_dict(load_arrays(d / "fallback_buffer.npz"))
        if (d / "fallback_next_driver.npy").exists():
            drivers = load_array(d / "fallback_next_driver.npy")
            if drivers.shape != (len(mgr.fallback_buffer),) or drivers.min(initial=0) < FALLBACK \
                    or drivers.max(initial=0) >= len(lib):
                raise ValueError(f"{d / 'fallback_next_driver.npy'}: does not match the fallback's replay memory "
                                 f"({len(mgr.fallback_buffer)} rows) and library ({len(lib)} MPs)")
            agent._driver_memory()[: len(drivers)] = drivers
        mgr.load_state(meta["manager"])
        if meta.get("gathering") is not None:
            by_id = {o.id: o for o in lib}
            g = load_option(meta["gathering"], d / "gathering", mgr.chain.feature_map, config.chain.classifier, by_id)
            g.phase = Phase.GATHERING
            mgr.chain.gathering = g
        c = meta["counters"]
        agent.epoch, agent.step = int(c["epoch"]), int(c["step"])
        agent.n_decisions, agent.fallback_steps = int(c["n_decisions"]), int(c["fallback_steps"])
        agent.decisions_at_new_mp = c["decisions_at_new_mp"]
        agent.newest_mps = [int(i) for i in c.get("newest_mps", [])]  # absent in checkpoints before 2026-12-17
        agent.rng.bit_generator.state = meta["rng_state"]
        return agent

