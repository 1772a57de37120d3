"""The hierarchical agent's learning variants as strategies, chosen once per config from
:class:`~hmp.hrl.agent_config.HierarchicalConfig` instead of tested by string on every step.

* Where the fallback learns (``fallback_update_mode``): ``"uncovered"`` (the default; steps it drives, or
  whose state no MP covers: where it will drive, and what a new MP will be copied from) or ``"always"``.
* Which critic an MP's actor ascends (``mp_critic``): ``"own"`` (its DDPG's, learned from its memory) or
  ``"fallback"`` (the fallback's, learned from every step; the MP then takes actor steps only).
* Whether the fallback learns from the MPs (``cloning_margin``): never (``None``, the paper) or, in each of
  its updates, by a behaviour-cloning term towards the driving (else the first covering) MP's actions on a
  batch of that MP's memory, on the states where the fallback's critic values them above its own by more
  than the margin (issue 30, design 1: where a candidate beats the fallback, the fallback is pulled towards
  it, and the pull fades as it catches up; CUP, Zhang et al., NeurIPS 2022; the term as in TD3+BC,
  :meth:`hmp.rl.DDPG.update`).
* Whether an MP learns all its life (``mp_fit="none"``, the paper) or is fitted from what worked, then frozen
  (``"awr"``, issue 30, design 2): where a stage ends (:meth:`~hmp.hrl.agent.HierarchicalAgent.set_stage`),
  each MP created in it whose memory holds a batch is fitted to its memory's actions by advantage-weighted
  regression in the fallback's critic (Peng et al. 2019, :meth:`hmp.rl.DDPG.fit_advantage_weighted`; an
  ``mp_fitted`` event of the manager each), and an MP of an earlier stage than the current one takes no
  gradient steps (it still acts and receives transitions): what it learnt where it was made is kept, and
  the fallback goes on learning the new stage. Derived from ``option.created.stage``: no saved state.

Who drives where nothing runs, and when a running MP yields, are the deciders' (:mod:`hmp.hrl.deciders`).
Each strategy sees what it needs (the library, the fallback, a setting), never the agent;
:class:`ExecutionLearning` binds a config's choices and runs the execution layer's gradient steps.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np

from hmp.hrl.library import MPLibrary
from hmp.options.option import Option
from hmp.rl import DDPG, Batch
from hmp.rl.learners import BaseLearner
from hmp.rl.ddpg import CloningTargets

__all__ = ["FALLBACK_UPDATE_RULES", "MP_UPDATES", "STAGE_END_FITS", "MP_LEARNERS", "ExecutionLearning", "cloning_source",
           "fit_mp"]


def _fallback_learns_always(fallback_drives: bool, covered: bool) -> bool:
    return True


def _fallback_learns_where_uncovered(fallback_drives: bool, covered: bool) -> bool:
    return fallback_drives or not covered


def _mp_update_own_critic(option: Option, batch: Batch, fallback: BaseLearner) -> None:
    option.policy.update(batch)


def _mp_update_fallback_critic(option: Option, batch: Batch, fallback: DDPG) -> None:
    option.policy.update_actor_against(batch, fallback)


# Whether the fallback learns on a step (from: it drives; some MP covers the state), by fallback_update_mode
FALLBACK_UPDATE_RULES: dict[str, Callable[[bool, bool], bool]] = {
    "always": _fallback_learns_always, "uncovered": _fallback_learns_where_uncovered}
MP_UPDATES: dict[str, Callable[[Option, Batch, BaseLearner], None]] = {
    "own": _mp_update_own_critic, "fallback": _mp_update_fallback_critic}

CloningSource = Callable[[MPLibrary, BaseLearner, list[int]], "CloningTargets | None"]


def _no_cloning(library: MPLibrary, fallback: BaseLearner, receivers: list[int]) -> CloningTargets | None:
    return None


def _cloning_from_an_mp(margin: float, library: MPLibrary, fallback: DDPG, receivers: list[int]) -> CloningTargets | None:
    """The cloning targets of the MP that drives, or else of the first whose initiation set holds the state
    (``receivers[0]``), on a batch of its memory: its states where its actions beat the fallback's."""
    if not receivers:
        return None
    option = library[receivers[0]]
    bs = option.policy.config.batch_size
    if len(option.buffer) < bs:
        return None
    return fallback.cloning_targets(option.buffer.sample(bs), option.policy, margin)


def cloning_source(config) -> CloningSource:
    """Where the fallback's update finds its cloning targets (``cloning_margin``): nowhere, or an MP."""
    return _no_cloning if config.cloning_margin is None else partial(_cloning_from_an_mp, config.cloning_margin)


def _mps_learn_all_their_life(library: MPLibrary, fallback: DDPG, config, ended_stage: str) -> list[tuple[Option, dict]]:
    """``mp_fit="none"``: nothing happens to the MPs at a stage's end."""
    return []


def _fit_the_ended_stages_mps(library: MPLibrary, fallback: DDPG, config, ended_stage: str) -> list[tuple[Option, dict]]:
    """``mp_fit="awr"``: every MP created in ``ended_stage`` is fitted (:func:`fit_mp`) before it freezes;
    returns each fitted MP with its fit's summary."""
    fits = ((option, fit_mp(option, fallback, config)) for option in library if option.created.stage == ended_stage)
    return [(option, fit) for option, fit in fits if fit is not None]


def fit_mp(option: Option, fallback: DDPG, config) -> dict | None:
    """``config.mp_fit_steps`` AWR steps of ``option``'s actor on batches of its memory (its buffer's own
    sampling) against the fallback's critic; returns the fit's summary (the steps, the mean weight over them
    and the last step's loss: an ``mp_fitted`` event's fields), or ``None`` where the memory holds less than
    a batch (an acting-only policy has none): the MP is not fitted."""
    policy, batch_size = option.policy, option.policy.config.batch_size
    if len(option.buffer) < batch_size:
        return None
    steps = [policy.fit_advantage_weighted(option.buffer.sample(batch_size), fallback, config.mp_fit_beta,
                                           config.mp_fit_max_weight) for _ in range(config.mp_fit_steps)]
    return {"fit_steps": len(steps), "mean_weight": float(np.mean([m["awr_mean_weight"] for m in steps])),
            "final_loss": steps[-1]["awr_loss"]}


def _every_receiver_learns(library: MPLibrary, stage: str, receivers: list[int]) -> list[int]:
    return receivers


def _receivers_of_this_stage(library: MPLibrary, stage: str, receivers: list[int]) -> list[int]:
    """The receivers not frozen: those created in the current stage (an earlier stage's MP was fitted and kept)."""
    return [j for j in receivers if library[j].created.stage == stage]


# What a stage's end does to the MPs (called by set_stage with the ended stage's label), and which of a step's
# receivers (library indices, the running MP first) may learn on it in the current stage, by ``mp_fit``
STAGE_END_FITS: dict[str, Callable[[MPLibrary, DDPG, object, str], list[tuple[Option, dict]]]] = {
    "none": _mps_learn_all_their_life, "awr": _fit_the_ended_stages_mps}
MP_LEARNERS: dict[str, Callable[[MPLibrary, str, list[int]], list[int]]] = {
    "none": _every_receiver_learns, "awr": _receivers_of_this_stage}


class ExecutionLearning:
    """The execution layer's learning under ``config`` (a :class:`~hmp.hrl.agent_config.HierarchicalConfig`),
    its strategies chosen once: the fallback's and the MPs' gradient steps on a step, and the MPs' fits at a
    stage's end. It reads the manager's library, fallback and memory, never the agent."""

    def __init__(self, config) -> None:
        self.config = config
        self._fallback_learns = FALLBACK_UPDATE_RULES[config.fallback_update_mode]
        self._mp_update = MP_UPDATES[config.mp_critic]
        self._cloning_targets = cloning_source(config)
        self._fit_at_stage_end = STAGE_END_FITS[config.mp_fit]
        self._learning_mps = MP_LEARNERS[config.mp_fit]

    def learn(self, step: int, manager, receivers: list[int], fallback_drives: bool, covered: bool) -> dict[str, float]:
        """Each learner's gradient steps where its schedule is due at env step ``step`` (``receivers``: the
        library indices that received the transition, the running MP first); the fallback's metrics."""
        cfg, fb, lib = self.config, manager.fallback, manager.library
        metrics: dict[str, float] = {}
        fb_ready = len(manager.fallback_buffer) >= max(fb.config.learning_starts, fb.config.batch_size)
        if cfg.fallback_schedule.due(step) and self._fallback_learns(fallback_drives, covered) and fb_ready:
            for _ in range(cfg.fallback_schedule.gradient_steps):
                batch = manager.fallback_buffer.sample(fb.config.batch_size)
                m = fb.update_with_cloning(batch, self._cloning_targets(lib, fb, receivers), cfg.cloning_weight)
                metrics.update({f"fallback_{k}": v for k, v in m.items()})  # critic_loss, actor_loss, q_mean
        if cfg.mp_schedule.due(step):
            for j in self._learning_mps(lib, manager.stage, receivers)[: cfg.max_mp_updates_per_step]:
                option = lib[j]
                bs = option.policy.config.batch_size
                if len(option.buffer) >= bs:
                    for _ in range(cfg.mp_schedule.gradient_steps):
                        self._mp_update(option, option.buffer.sample(bs), fb)
        return metrics

    def end_stage(self, manager, ended_stage: str, epoch: int, step: int) -> None:
        """What ``mp_fit`` does to the ended stage's MPs, each fit an ``mp_fitted`` event of the manager."""
        for option, fit in self._fit_at_stage_end(manager.library, manager.fallback, self.config, ended_stage):
            manager.record_event("mp_fitted", option, epoch, step, **fit)
