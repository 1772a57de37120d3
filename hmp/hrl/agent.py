"""The hierarchical agent (paper II.A, II.E): a decider chooses among motion primitives, a DDPG drives each.

The paper's loop, one env step at a time (:meth:`HierarchicalAgent.act`, then :meth:`~HierarchicalAgent.observe`):

1. **Decide** (:meth:`_decide`), when nothing runs: the config's *decider* (:mod:`hmp.hrl.deciders`) picks.
   The paper's DDQN picks epsilon-greedily one of the MPs *available* in the state (``s in I`` and ``s not
   in beta``; the others masked out of its argmax); where none is available the manager's *fallback* (the
   global DDPG) drives until one is. (With ``decision: {kind: critic}``, issue 30, the fallback is a
   candidate too, and the fallback's critic chooses.)
2. **Execute**: the running MP's policy or the fallback (a base learner, :mod:`hmp.rl.learners`) acts.
3. **Store, learn, advance** (:meth:`observe`, split as SB3 splits collection from training):
   * :meth:`_store`: the transition goes to the fallback's replay memory and to that of the running MP and
     of every MP whose initiation set contains ``s`` (an MP learns off-policy from what happens inside it);
   * :meth:`_learn`: each learner takes its gradient steps when its :class:`~hmp.rl.schedules.LearnSchedule`
     is due: the fallback and at most ``max_mp_updates_per_step`` MPs (running MP first) as the config's
     strategies say (:class:`~hmp.hrl.strategies.ExecutionLearning`), then the decider (the DDQN from SMDP
     transitions ``(s0, o, R, s', terminated, k, mask(s'))``, ``R = sum_{i<k} gamma^i r_i``, one per
     finished MP run, eqs. 6-8; the fallback's runs are not DDQN transitions);
   * :meth:`_advance`: the SMDP return accumulates; the run ends by the rules of :mod:`hmp.hrl.execution`
     (an MP **terminates** in its termination set, at its timeout, the goal or the episode's end, and is
     interrupted where the state is uncovered or the decider's ``should_yield`` says), and a finished MP
     run is labelled for its initiation classifier.
4. At the episode's end the MP manager labels the episode for the gathering MP, adds finished MPs to the
   library (and the decider), and applies the novelty test (:mod:`hmp.hrl.manager`). The intra-option
   reward is the env reward (eqs. 9-13); ``terminated`` is the env's (collision, goal).
5. At a stage's end (:meth:`set_stage`) ``mp_fit`` acts on its MPs (``"awr"``: fitted, then frozen; issue 30).

Exploration is epsilon-greedy in both layers, whatever the learner (the fallback's is the "random walk" of paper
II.D; the schedules are hmp's, :class:`~hmp.hrl.agent_config.HierarchicalConfig`); ``act(obs, explore=False)`` is
greedy in both. Evaluation calls ``act`` only: MPs end at their termination set / timeout, nothing is learnt.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hmp.agent_interface import Agent
from hmp.hrl.agent_config import HierarchicalConfig
from hmp.hrl.checkpoint import load_agent, save_agent
from hmp.hrl.deciders import FALLBACK, Decider, DecisionView, make_decider  # FALLBACK: the fallback's "index"
from hmp.hrl.execution import EPISODE_COUNTS, end_reason, episode_summary, execution_label
from hmp.hrl.library import MPLibrary
from hmp.hrl.manager import MPManager
from hmp.hrl.replay import ExecutionReplay
from hmp.hrl.strategies import ExecutionLearning
from hmp.options.chain import TrajectoryRecorder
from hmp.rl.exploration import epsilon_greedy

__all__ = ["HierarchicalConfig", "HierarchicalAgent", "FALLBACK"]


class HierarchicalAgent(Agent):
    """MPs + MP manager + a decider behind the :class:`~hmp.agent_interface.Agent` interface. ``obs_low``/``obs_high``:
    finite bounds that scale network inputs (both or neither); ``seed`` seeds every network, buffer and draw."""

    name = "mps"

    def __init__(self, obs_dim: int = 8, obs_low: np.ndarray | None = None, obs_high: np.ndarray | None = None,
                 config: HierarchicalConfig = HierarchicalConfig(), seed: int = 0) -> None:
        self.obs_dim = int(obs_dim)
        self.obs_low = None if obs_low is None else np.asarray(obs_low, dtype=np.float32)
        self.obs_high = None if obs_high is None else np.asarray(obs_high, dtype=np.float32)
        self.seed = int(seed)
        self.manager = MPManager(config.manager, config.chain, obs_dim, self.obs_low, self.obs_high, seed)
        self.rng = np.random.default_rng(seed + 7)
        self.view = DecisionView(self.manager, self.rng)
        self.decider: Decider | None = None
        self.config = config  # chooses the strategies and the decider (the setter below)
        self._mp_eps = config.mp_epsilon.make()
        self._fb_eps = config.fallback_epsilon.make()
        self.gamma = config.manager.ddqn.gamma
        # learning episodes finished, learning env steps observed, the fallback's exploring steps (its epsilon's)
        self.epoch, self.step, self.fallback_steps = 0, 0, 0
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
        self.learning, self.replay = ExecutionLearning(config), ExecutionReplay(config.n_step, config.manager.fallback.settings.gamma)
        previous, self.decider = self.decider, make_decider(config, self.obs_dim, self.obs_low, self.obs_high, self.seed)
        if previous is not None:
            self.decider.adopt(previous)
        self.manager.on_mp_added = self.decider.on_mp_added  # a bound method: an agent's deep copy keeps its own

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
        """Label recorded in the creation metadata of MPs made from now on. A new label after a set one ends that
        stage: first ``mp_fit`` acts on its MPs. Saved, so a run resumed from a stage's last checkpoint fits too."""
        stage, ended = str(stage), self.manager.stage
        if ended and stage != ended:
            self.learning.end_stage(self.manager, ended, self.epoch, self.step)
        self.manager.stage = stage

    def _reset_episode(self) -> None:
        self._cur = None  # None: nothing running; FALLBACK; or a library index
        self._s0, self._R, self._k, self._exec_states = None, 0.0, 0, []  # the run's start, return, steps, states
        self._pending = False  # act() was called and no observe() followed yet
        self._cache = None  # (obs, inside, avail, covered) of the latest state evaluated
        self._rec = TrajectoryRecorder(self.obs_dim, 1)
        self._ep = {"mps_used": [], "return": 0.0, **dict.fromkeys(EPISODE_COUNTS, 0)}
        self._episode_open = False

    def _evaluate(self, obs: np.ndarray):
        """``(inside, available, covered)`` of ``obs`` (:meth:`MPLibrary.evaluate`), cached for the latest state."""
        c = self._cache
        if c is not None and np.array_equal(c[0], obs):
            return c[1:]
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
        if self._cur == FALLBACK:  # each driver's epsilon counts the exploring steps it drove
            policy, eps = self.manager.fallback, self._fb_eps(self.fallback_steps) if explore else 0.0
            self.fallback_steps += int(explore)
        else:
            option = self.library[self._cur]
            policy, eps = option.policy, self._mp_eps(option.n_policy_steps) if explore else 0.0
            option.n_policy_steps += int(explore)
        action = epsilon_greedy(policy, obs, eps, self.rng)
        self._pending = True
        return np.asarray(action, dtype=np.float32).reshape(1)

    def _decide(self, obs: np.ndarray, explore: bool) -> None:
        """The decider picks who drives from ``obs`` on."""
        idx = self.decider.choose(self.view, obs, self._evaluate(obs)[1], explore)
        if idx is None:  # nothing to choose: the fallback drives
            idx = FALLBACK
        else:
            self._ep["decisions"] += 1
            if idx != FALLBACK and self.library[idx].id not in self._ep["mps_used"]:
                self._ep["mps_used"].append(self.library[idx].id)
        self._cur, self._s0, self._R, self._k = idx, obs.copy(), 0.0, 0
        self._exec_states = []

    def _end_reason(self, next_obs: np.ndarray, goal: bool, done: bool) -> str | None:
        """Why the running option ends at ``next_obs``, or None while it goes on (:func:`end_reason`)."""
        def yields(avail: np.ndarray) -> bool:
            return self.decider.should_yield(self.view, next_obs, self._cur, avail)
        return end_reason(self.library, self._cur, self._k, self._evaluate(next_obs), goal, done, yields)

    def _advance_unobserved(self, obs: np.ndarray) -> None:
        """``act`` twice without ``observe`` (evaluation): the running MP counts the step and may end."""
        self._pending = False
        if self._cur is not None:
            self._k += 1
            if self._end_reason(obs, False, False) is not None:
                self._cur = None

    # ------------------------------------------------------------------ 3. store, learn, advance
    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        obs = np.asarray(obs, dtype=np.float32).reshape(self.obs_dim)
        next_obs = np.asarray(next_obs, dtype=np.float32).reshape(self.obs_dim)
        a = np.asarray(action, dtype=np.float32).reshape(1)
        r, terminated, truncated = float(reward), bool(terminated), bool(truncated)
        goal = bool(info.get("goal", False)) if info else False
        if self._cur is None:  # observe without act (e.g. replayed data): attribute it to a decision now
            self._decide(obs, explore=False)
        self._pending, self._episode_open = False, True
        self._rec.append(obs, a, r, next_obs, terminated, goal)
        self.step += 1
        self._ep["return"] += r
        receivers = self._store(obs, a, r, next_obs, terminated, truncated)
        metrics = self._learn(obs, receivers)
        metrics["option"] = float(self._cur)
        self._advance(obs, r, next_obs, terminated, truncated, goal)
        return metrics

    def _store(self, obs, a, r, next_obs, terminated, truncated) -> list[int]:
        """The transition into the fallback's memory and every receiving MP's (:mod:`hmp.hrl.replay`); returns
        the receivers (library indices: the running MP first, then every other MP whose initiation set contains ``obs``)."""
        receivers: list[int] = [] if self._cur == FALLBACK else [self._cur]
        if len(self.library):
            receivers += [int(j) for j in np.flatnonzero(self._evaluate(obs)[0]) if int(j) != self._cur]
        self.replay.store(self.manager.fallback_buffer, [self.library[j] for j in receivers], obs, a, r, next_obs,
                          terminated, truncated)
        return receivers

    def _learn(self, obs: np.ndarray, receivers: list[int]) -> dict[str, float]:
        """Each learner's gradient steps where its schedule is due (the decider's last); their metrics."""
        fallback_drives, covered = self._cur == FALLBACK, self._evaluate(obs)[2]
        metrics = self.learning.learn(self.step, self.manager, receivers, fallback_drives, covered)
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
        idx, self._cur = self._cur, None
        if idx == FALLBACK or idx is None:
            return
        option = self.library[idx]
        option.stats.steps_executed += self._k
        _, avail, _ = self._evaluate(next_obs)
        self.decider.on_option_end(self._s0, idx, self._R, next_obs, terminated, self._k, avail)
        success, count = execution_label(reason, terminated, goal)
        if count is not None:
            self._ep[count] += 1
        if success is not None:
            self.manager.record_execution(option, np.asarray(self._exec_states), success, self.epoch, self.step)

    # ------------------------------------------------------------------ 4. the episode's end
    def _finish_episode(self) -> dict:
        self.replay.end_episode()  # n-step rows still pending (none where the episode ended in observe)
        traj = self._rec.finish()
        n_before = self.manager.n_mps
        summary = self.manager.end_episode(traj, self.epoch, self.step)
        if self.manager.n_mps > n_before and n_before > 0:
            self.decider.on_library_grown()
        out = episode_summary(self.epoch, self.manager.n_mps, self._ep, summary, self.decider.epsilon(),
                              self._fb_eps(self.fallback_steps))
        self.epoch += 1
        self._reset_episode()
        self._last_episode, self._finished = out, True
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
        cur, g = self._cur, self.manager.chain.gathering
        cur_id = -1 if cur is None or cur == FALLBACK else self.library[cur].id
        name = "fallback" if cur == FALLBACK else ("none" if cur is None else self.library[cur].name)
        return {"n_mps": self.manager.n_mps, "current_mp": cur_id, "current_mp_name": name,
                "mps_used": list(self._ep["mps_used"]), "epoch": self.epoch, "step": self.step,
                "chain_complete": self.manager.chain.complete, "gathering": None if g is None else g.id,
                **self.decider.metrics()}

    def describe_library(self) -> dict:
        """The library without weights, and the manager's events (a run's ``mp_library.json``)."""
        return self.manager.describe()

    # ------------------------------------------------------------------ persistence (hmp.hrl.checkpoint)
    save = save_agent  # save(directory, include_buffers=False): library, fallback, DDQN, counters (+ memories)
    load = classmethod(load_agent)

    def save_checkpoint(self, directory: str | Path) -> None:
        save_agent(self, directory, include_buffers=True)
