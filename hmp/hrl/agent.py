"""The hierarchical agent (paper II.A, II.E): a DDQN chooses among motion primitives, a DDPG drives inside each.

The paper's loop, one env step at a time (:meth:`HierarchicalAgent.act`, then :meth:`~HierarchicalAgent.observe`):

1. **Decide** (:meth:`_decide`), when nothing runs: the config's *decider* (:mod:`hmp.hrl.deciders`) picks.
   The paper's, the DDQN, picks epsilon-greedily one of the MPs *available* in the state (``s in I`` and
   ``s not in beta``; the others are masked out of its argmax); where no MP is available the manager's
   *fallback* (the global DDPG) drives until one is. (With ``decision: {kind: critic}``, issue 30, the
   fallback is a candidate too, and the fallback's critic chooses.)
2. **Execute**: the running MP's DDPG (or the fallback) chooses throttle/brake.
3. **Store, learn, advance** (:meth:`observe`, split as SB3 splits collection from training):
   * :meth:`_store`: the transition goes to the fallback's replay memory, to the running MP's, and to that
     of every MP whose initiation set contains ``s`` (an MP learns off-policy from what happens inside it);
   * :meth:`_learn`: each learner takes its gradient steps when its :class:`~hmp.hrl.agent_config.LearnSchedule`
     is due. The fallback learns where it drives or no MP covers the state (``fallback_update_mode=
     "uncovered"``, the default: once the chain covers the route this saves a third of the per-step cost)
     or everywhere (``"always"``). At most ``max_mp_updates_per_step`` MPs learn (running MP first), each
     from its own memory once it holds a batch, against its own critic (``mp_critic="own"``) or the
     fallback's (``"fallback"``: actor steps only). With ``cloning_margin`` (issue 30) the fallback's actor
     loss gains a cloning term towards an MP's actions where they are the better ones. With
     ``mp_fit="awr"`` an MP of an earlier stage than the current one takes no steps (it was fitted and
     frozen, 5.). The decider learns last (the DDQN from SMDP transitions ``(s0, o, R, s', terminated, k,
     mask(s'))``, ``R = sum_{i<k} gamma^i r_i``, one per finished MP run, eqs. 6-8; the fallback's runs are
     not DDQN transitions);
   * :meth:`_advance`: the SMDP return accumulates; the MP **terminates** in its termination set, at its
     timeout, the goal or the episode's end, and is interrupted where the state is uncovered (a new
     situation: the fallback takes over and the MP manager sees the novelty), and with ``interrupt_margin``
     where another candidate's value beats its own by the margin (the decider's ``should_yield``). A
     finished execution is labelled for the MP's initiation classifier (success or failure).
4. At the episode's end the MP manager labels the episode for the gathering MP, adds finished MPs to the
   library (and the decider), and applies the novelty test (:mod:`hmp.hrl.manager`). The intra-option reward is
   the env reward (eqs. 9-13); ``terminated`` is the env's (collision, goal).
5. At a stage's end (:meth:`set_stage` with a new label after a set one), with ``mp_fit="awr"`` (issue 30,
   design 2), each MP created in the ended stage whose memory holds a batch is fitted to what worked there:
   advantage-weighted regression onto its memory's actions in the fallback's critic (an ``mp_fitted`` event of
   the manager each); from then on it only acts (:mod:`hmp.hrl.strategies`). By default (``"none"``) nothing.

Exploration is epsilon-greedy in both layers: the decider's per decision, each MP's per env step it drives (an MP starts as a copy of the trained
fallback), the fallback's per step it drives: the "random walk" of paper II.D (a uniform random
throttle/brake walk barely moves the car). The paper names no schedule; hmp's are in
:class:`~hmp.hrl.agent_config.HierarchicalConfig`.
``act(obs, explore=False)`` is greedy in both layers. Evaluation calls ``act`` only (no ``observe``):
MPs still end at their termination set / timeout, nothing is stored or learnt.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hmp.agent_interface import Agent
from hmp.hrl.agent_config import HierarchicalConfig
from hmp.hrl.checkpoint import load_agent, save_agent
from hmp.hrl.deciders import FALLBACK, Decider, DecisionView, make_decider  # FALLBACK: the fallback's "index"
from hmp.hrl.library import MPLibrary
from hmp.hrl.manager import MPManager
from hmp.hrl.strategies import FALLBACK_UPDATE_RULES, MP_LEARNERS, MP_UPDATES, STAGE_END_FITS, cloning_source
from hmp.options.chain import TrajectoryRecorder

__all__ = ["HierarchicalConfig", "HierarchicalAgent", "FALLBACK"]

LIBRARY_DESCRIPTION_FORMAT = "hmp.mplibrary-description/1"
_EPISODE_COUNTS = ("decisions", "fallback_steps", "mp_steps", "interrupts", "timeouts", "terminations")


class HierarchicalAgent(Agent):
    """MPs + MP manager + a decider behind the :class:`~hmp.agent_interface.Agent` interface.
    ``obs_low``/``obs_high``: finite observation bounds that scale network inputs (both or neither); ``seed``
    seeds every network, buffer and exploration draw."""

    name = "mps"

    def __init__(self, obs_dim: int = 8, obs_low: np.ndarray | None = None, obs_high: np.ndarray | None = None,
                 config: HierarchicalConfig = HierarchicalConfig(), seed: int = 0) -> None:
        self.obs_dim = int(obs_dim)
        self.obs_low = None if obs_low is None else np.asarray(obs_low, dtype=np.float32)
        self.obs_high = None if obs_high is None else np.asarray(obs_high, dtype=np.float32)
        self.seed = int(seed)
        self.manager = MPManager(config.manager, config.chain, obs_dim, self.obs_low, self.obs_high, seed)
        self.manager.on_mp_added = lambda n_mps: self.decider.on_mp_added(n_mps)
        self.rng = np.random.default_rng(seed + 7)
        self.view = DecisionView(self.manager, self.rng)
        self.decider: Decider | None = None
        self.config = config  # chooses the strategies and the decider (the setter below)
        self._mp_eps = config.mp_epsilon.make()
        self._fb_eps = config.fallback_epsilon.make()
        self.gamma = config.manager.ddqn.gamma
        self.epoch = 0  # learning episodes finished
        self.step = 0  # learning env steps observed
        self.fallback_steps = 0  # exploring steps of the fallback (its epsilon counter)
        self._reset_episode()

    @classmethod
    def from_env(cls, env, config: HierarchicalConfig = HierarchicalConfig(), seed: int = 0) -> HierarchicalAgent:
        """Bounds from ``env.observation_space`` (must be finite)."""
        space = env.observation_space
        return cls(int(np.prod(space.shape)), space.low, space.high, config, seed)

    @property
    def config(self) -> HierarchicalConfig:
        return self._config

    @config.setter
    def config(self, config: HierarchicalConfig) -> None:
        """A new config chooses the kept variants' strategies (:mod:`hmp.hrl.strategies`) and the decider
        (:mod:`hmp.hrl.deciders`, which takes over what the earlier one learnt where it can) once, here."""
        self._config = config
        self._fallback_learns = FALLBACK_UPDATE_RULES[config.fallback_update_mode]
        self._mp_update = MP_UPDATES[config.mp_critic]
        self._cloning_targets = cloning_source(config)
        self._fit_at_stage_end = STAGE_END_FITS[config.mp_fit]
        self._learning_mps = MP_LEARNERS[config.mp_fit]
        previous, self.decider = self.decider, make_decider(config, self.obs_dim, self.obs_low, self.obs_high, self.seed)
        if previous is not None:
            self.decider.adopt(previous)

    @property
    def library(self) -> MPLibrary:
        return self.manager.library

    @property
    def ddqn(self):
        """The decider's DDQN, where it has one (the paper's decision layer), else None."""
        return getattr(self.decider, "ddqn", None)

    @property
    def running(self) -> int | None:
        """Who drives now: a library index, ``FALLBACK``, or None (nothing runs: the next act decides)."""
        return self._cur

    def set_stage(self, stage: str) -> None:
        """Label recorded in the creation metadata of MPs made from now on. A new label after a set one ends
        that stage: first the config's ``mp_fit`` acts on its MPs (with ``"awr"`` they are fitted, then
        frozen). The label is saved, so a run resumed from a stage's last checkpoint fits where it would have."""
        stage, ended, mgr = str(stage), self.manager.stage, self.manager
        if ended and stage != ended:
            for option, fit in self._fit_at_stage_end(self.library, mgr.fallback, self.config, ended):
                mgr.record_event("mp_fitted", option, self.epoch, self.step, **fit)
        mgr.stage = stage

    def _reset_episode(self) -> None:
        self._cur = None  # None: nothing running; FALLBACK; or a library index
        self._s0 = None
        self._R = 0.0
        self._k = 0
        self._exec_states: list[np.ndarray] = []
        self._pending = False  # act() was called and no observe() followed yet
        self._cache = None  # (obs, inside, avail, covered) of the latest state evaluated
        self._rec = TrajectoryRecorder(self.obs_dim, 1)
        self._ep = {"mps_used": [], "return": 0.0, **dict.fromkeys(_EPISODE_COUNTS, 0)}
        self._episode_open = False

    def _evaluate(self, obs: np.ndarray):
        """``(inside, available, covered)`` of ``obs`` (:meth:`MPLibrary.evaluate`), cached for the latest state."""
        c = self._cache
        if c is not None and np.array_equal(c[0], obs):
            return c[1], c[2], c[3]
        inside, avail, covered = self.library.evaluate(obs)
        self._cache = (obs.copy(), inside, avail, covered)
        return inside, avail, covered

    # ------------------------------------------------------------------ 1-2. decide and execute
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
        """The decider picks who drives from ``obs`` on."""
        _, avail, _ = self._evaluate(obs)
        idx = self.decider.choose(self.view, obs, avail, explore)
        if idx is None:  # nothing to choose: the fallback drives
            idx = FALLBACK
        else:
            self._ep["decisions"] += 1
            if idx != FALLBACK and self.library[idx].id not in self._ep["mps_used"]:
                self._ep["mps_used"].append(self.library[idx].id)
        self._cur, self._s0, self._R, self._k = idx, obs.copy(), 0.0, 0
        self._exec_states = []

    def _end_reason(self, next_obs: np.ndarray, goal: bool, done: bool) -> str | None:
        """Why the running option ends at ``next_obs``, or None while it goes on."""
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
        if not covered:
            return "novel"
        if self.decider.should_yield(self.view, next_obs, self._cur, avail):
            return "yield"
        return None

    def _advance_unobserved(self, obs: np.ndarray) -> None:
        """``act`` twice without ``observe`` (evaluation): the running MP counts the step and may end."""
        self._pending = False
        if self._cur is None:
            return
        self._k += 1
        if self._end_reason(obs, False, False) is not None:
            self._cur = None

    # ------------------------------------------------------------------ 3. store, learn, advance
    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        obs = np.asarray(obs, dtype=np.float32).reshape(self.obs_dim)
        next_obs = np.asarray(next_obs, dtype=np.float32).reshape(self.obs_dim)
        a = np.asarray(action, dtype=np.float32).reshape(1)
        r = float(reward)
        terminated, truncated = bool(terminated), bool(truncated)
        goal = bool(info.get("goal", False)) if info else False
        if self._cur is None:  # observe without act (e.g. replayed data): attribute it to a decision now
            self._decide(obs, explore=False)
        self._pending = False
        self._episode_open = True
        self._rec.append(obs, a, r, next_obs, terminated, goal)
        self.step += 1
        self._ep["return"] += r
        receivers = self._store(obs, a, r, next_obs, terminated)
        metrics = self._learn(obs, receivers)
        metrics["option"] = float(self._cur)
        self._advance(obs, r, next_obs, terminated, truncated, goal)
        return metrics

    def _store(self, obs, a, r, next_obs, terminated) -> list[int]:
        """The transition into the fallback's memory and every receiving MP's; returns the receivers
        (library indices: the running MP first, then every other MP whose initiation set contains ``obs``)."""
        self.manager.fallback_buffer.add(obs, a, r, next_obs, terminated)
        receivers: list[int] = [] if self._cur == FALLBACK else [self._cur]
        if len(self.library):
            inside, _, _ = self._evaluate(obs)
            receivers += [int(j) for j in np.flatnonzero(inside) if int(j) != self._cur]
        for j in receivers:
            self.library[j].buffer.add(obs, a, r, next_obs, terminated)
        return receivers

    def _learn(self, obs: np.ndarray, receivers: list[int]) -> dict[str, float]:
        """Each learner's gradient steps where its schedule is due (the decider's last); their metrics."""
        cfg, mgr, fb, lib = self.config, self.manager, self.manager.fallback, self.library
        metrics: dict[str, float] = {}
        fb_learns = self._fallback_learns(self._cur == FALLBACK, self._evaluate(obs)[2])
        fb_ready = len(mgr.fallback_buffer) >= max(fb.config.learning_starts, fb.config.batch_size)
        if cfg.fallback_schedule.due(self.step) and fb_learns and fb_ready:
            for _ in range(cfg.fallback_schedule.gradient_steps):
                batch = mgr.fallback_buffer.sample(fb.config.batch_size)
                m = fb.update(batch, cloning=self._cloning_targets(lib, fb, receivers), cloning_weight=cfg.cloning_weight)
                metrics.update({f"fallback_{k}": v for k, v in m.items()})  # critic_loss, actor_loss, q_mean
        if cfg.mp_schedule.due(self.step):
            for j in self._learning_mps(lib, mgr.stage, receivers)[: cfg.max_mp_updates_per_step]:
                option = lib[j]
                bs = option.policy.config.batch_size
                if len(option.buffer) >= bs:
                    for _ in range(cfg.mp_schedule.gradient_steps):
                        self._mp_update(option, option.buffer.sample(bs), fb)
        metrics.update(self.decider.learn(self.step))
        return metrics

    def _advance(self, obs, r: float, next_obs, terminated: bool, truncated: bool, goal: bool) -> None:
        """SMDP bookkeeping of the running option; close it where it ends, and the episode where it ends."""
        if self._cur == FALLBACK:
            self._ep["fallback_steps"] += 1
        else:
            self._R += (self.gamma ** self._k) * r
            self._exec_states.append(obs)
            self._ep["mp_steps"] += 1
        self._k += 1
        done = terminated or truncated
        reason = self._end_reason(next_obs, goal, done)
        if reason is not None:
            self._close_option(next_obs, terminated, truncated, goal, reason)
        if done:
            self._rec.truncated = truncated and not terminated
            self._finish_episode()

    def _close_option(self, next_obs, terminated: bool, truncated: bool, goal: bool, reason: str) -> None:
        """A finished MP run to the decider (its SMDP transition), and its label for the MP's classifier."""
        idx = self._cur
        self._cur = None
        if idx == FALLBACK or idx is None:
            return
        option = self.library[idx]
        option.stats.steps_executed += self._k
        _, avail, _ = self._evaluate(next_obs)
        self.decider.on_option_end(self._s0, idx, self._R, next_obs, terminated, self._k, avail)
        if reason in ("goal", "termination"):
            success = True
            self._ep["terminations"] += 1
        elif reason == "timeout" or (reason == "episode_end" and terminated and not goal):
            success = False
            self._ep["timeouts"] += int(reason == "timeout")
        else:  # truncated episode, or interrupted (a novel state, yielding to a better candidate): no label
            success = None
            self._ep["interrupts"] += int(reason in ("novel", "yield"))
        if success is not None:
            self.manager.record_execution(option, np.asarray(self._exec_states), success, self.epoch, self.step)

    # ------------------------------------------------------------------ 4. the episode's end
    def _finish_episode(self) -> dict:
        traj = self._rec.finish()
        n_before = self.manager.n_mps
        summary = self.manager.end_episode(traj, self.epoch, self.step)
        if self.manager.n_mps > n_before and n_before > 0:
            self.decider.on_library_grown()
        ep, s = self._ep, summary
        out = {"epoch": self.epoch, "n_mps": self.manager.n_mps, "mps_used": list(ep["mps_used"]),
               "decisions": ep["decisions"], "fallback_steps": ep["fallback_steps"], "mp_steps": ep["mp_steps"],
               "mp_terminations": ep["terminations"], "mp_timeouts": ep["timeouts"], "mp_interrupts": ep["interrupts"],
               "uncovered_steps": s["uncovered_steps"], "novel": s["novel"], "mps_added": s["added"],
               "mps_started": s["started"], "mps_discarded": s["discarded"], "chain_complete": s["chain_complete"],
               "gathering": s["gathering"], "upper_epsilon": self.decider.epsilon(),
               "fallback_epsilon": self._fb_eps(self.fallback_steps)}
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
        out = {"epoch": self.epoch, "n_mps": self.manager.n_mps, "mps_used": list(self._ep["mps_used"]),
               "decisions": self._ep["decisions"]}  # an episode without observe() (evaluation)
        self._reset_episode()
        return out

    # ------------------------------------------------------------------ inspection
    def metrics(self) -> dict[str, Any]:
        cur = self._cur
        cur_id = -1 if cur is None or cur == FALLBACK else self.library[cur].id
        g = self.manager.chain.gathering
        name = "fallback" if cur == FALLBACK else ("none" if cur is None else self.library[cur].name)
        return {"n_mps": self.manager.n_mps, "current_mp": cur_id, "current_mp_name": name,
                "mps_used": list(self._ep["mps_used"]), "epoch": self.epoch, "step": self.step,
                "chain_complete": self.manager.chain.complete, "gathering": None if g is None else g.id,
                **self.decider.metrics()}

    def describe_library(self) -> dict:
        """The library without weights, and the manager's events (a run's ``mp_library.json``)."""
        return {"format": LIBRARY_DESCRIPTION_FORMAT, "n_mps": self.manager.n_mps, "mps": self.library.describe(),
                "events": self.manager.events}

    # ------------------------------------------------------------------ persistence (hmp.hrl.checkpoint)
    save = save_agent  # save(directory, include_buffers=False): library, fallback, DDQN, counters (+ memories)
    load = classmethod(load_agent)

    def save_checkpoint(self, directory: str | Path) -> None:
        save_agent(self, directory, include_buffers=True)
