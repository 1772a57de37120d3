"""Epsilon-greedy exploration over a continuous action (paper II.E(2)), apart from any learner: DDPG's
:meth:`~hmp.rl.ddpg.DDPG.act` and the MP agent's every driver, whichever base learner it is
(:mod:`hmp.rl.learners`), explore with it. And :class:`EZGreedy`, its temporally extended form (flat DDPG's
``ez`` setting, issue 41), and :class:`ParamNoise`, whose exploiting actions come from a perturbed copy of the
actor (flat DDPG's ``param_noise`` setting, issue 41)."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["EZGreedy", "EZGreedyConfig", "ParamNoise", "ParamNoiseConfig", "epsilon_greedy"]


def epsilon_greedy(learner, obs: np.ndarray, epsilon: float, rng: np.random.Generator) -> np.ndarray:
    """``(act_dim,)`` float32: with probability ``epsilon`` an action drawn uniformly from [-1, 1]^act_dim,
    else ``learner.act_batch(obs)[0]`` (the actor's ``pi(s)``). One ``rng.random()`` draw when
    ``epsilon > 0``, plus ``act_dim`` uniforms when exploring."""
    if epsilon > 0.0 and rng.random() < epsilon:
        return rng.uniform(-1.0, 1.0, size=learner.act_dim).astype(np.float32)
    return learner.act_batch(obs)[0]


@dataclass(frozen=True)
class EZGreedyConfig:
    """Temporally extended epsilon-greedy, "ez-greedy" (Dabney, Ostrovski and Barreto, ICLR 2021): with
    probability epsilon an exploring action is drawn uniformly, as in epsilon-greedy, and then held for ``n``
    steps, ``n`` drawn from a zeta distribution ``p(n) ~ n**-mu`` on ``1..max_steps``. Off by default (the
    paper's epsilon-greedy, II.E(2)); issue 41's exploration lever."""

    enabled: bool = False
    mu: float = 2.0  # Dabney et al.'s exponent
    max_steps: int = 10  # the longest hold: 1 s of 0.1 s steps (Dabney et al. cap it too, at 10,000 frames)

    def __post_init__(self) -> None:
        if self.mu <= 0:
            raise ValueError("EZGreedyConfig.mu must be > 0")
        if self.max_steps < 1:
            raise ValueError("EZGreedyConfig.max_steps must be >= 1")

    def durations(self) -> np.ndarray:
        """``p(n)`` for ``n = 1..max_steps``."""
        w = np.arange(1, self.max_steps + 1, dtype=np.float64) ** -self.mu
        return w / w.sum()


class EZGreedy:
    """ez-greedy's state within an episode: the held action and how many more steps it is held. Between an
    exploring draw and its last step the learner is not consulted; :meth:`reset` (at every episode's end)
    drops a hold, so nothing of it spans episodes and a checkpoint between episodes needs none of it."""

    def __init__(self, config: EZGreedyConfig, act_dim: int) -> None:
        self.config, self.act_dim = config, int(act_dim)
        self._p = config.durations()
        self.held: np.ndarray | None = None
        self.left = 0

    def act(self, learner, obs: np.ndarray, epsilon: float, rng: np.random.Generator) -> np.ndarray:
        """``(act_dim,)`` float32: the held action while a hold lasts; else, as :func:`epsilon_greedy`, one
        ``rng.random()`` draw and with probability ``epsilon`` a new hold (its duration, then ``act_dim``
        uniforms, from ``rng``), or the policy's action."""
        if self.left > 0:
            self.left -= 1
            return self.held.copy()
        if epsilon > 0.0 and rng.random() < epsilon:
            n = 1 + int(rng.choice(len(self._p), p=self._p))
            self.held = rng.uniform(-1.0, 1.0, size=self.act_dim).astype(np.float32)
            self.left = n - 1
            return self.held.copy()
        return learner.act_batch(obs)[0]

    def reset(self) -> None:
        self.held, self.left = None, 0


@dataclass(frozen=True)
class ParamNoiseConfig:
    """Adaptive parameter-space noise (Plappert et al., "Parameter space noise for exploration", ICLR 2018),
    on top of epsilon-greedy: each episode the actor's exploiting actions come from a copy of it whose
    output layer's weights and bias carry Gaussian noise of standard deviation ``std`` (:meth:`ParamNoise.perturb`
    says why that layer only), drawn once at the
    episode's first exploring step, so a deviation lasts the whole episode. Every ``adapt_every_steps``
    steps ``std`` is divided by ``adaptation`` where a fresh perturbation moves the actions of
    ``batch_size`` stored states by more than ``target_distance`` (root mean square), else multiplied by it.
    Defaults: OpenAI Baselines' ``AdaptiveParamNoiseSpec`` and DDPG's adaptation interval. Off by default
    (the paper's epsilon-greedy, II.E(2)); issue 41's exploration lever."""

    enabled: bool = False
    initial_std: float = 0.1
    target_distance: float = 0.2  # in action units ([-1, 1])
    adaptation: float = 1.01
    adapt_every_steps: int = 50
    batch_size: int = 64

    def __post_init__(self) -> None:
        for name in ("initial_std", "target_distance"):
            if not getattr(self, name) > 0:
                raise ValueError(f"ParamNoiseConfig.{name} must be > 0")
        if not self.adaptation > 1:
            raise ValueError("ParamNoiseConfig.adaptation must be > 1")
        for name in ("adapt_every_steps", "batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"ParamNoiseConfig.{name} must be >= 1")


class ParamNoise:
    """:class:`ParamNoiseConfig`'s state: the noise's ``std``, its own generator and the episode's perturbed
    actor. :meth:`reset` (at every episode's end) drops the perturbed actor, so a checkpoint between episodes
    holds only ``std`` and the generator (:meth:`state_dict`)."""

    def __init__(self, config: ParamNoiseConfig, seed: int) -> None:
        self.config, self.std = config, float(config.initial_std)
        self.rng = np.random.default_rng(seed)
        self.actor = None  # this episode's perturbed copy

    def perturb(self, actor):
        """A copy of ``actor`` (eval mode) with ``N(0, std**2)`` added to its output layer's weights and bias
        (the last Linear), drawn from this generator. Only the output layer: the paper's actor has BatchNorm
        after each hidden layer, whose running statistics (units with a variance near 0) amplify noise in the
        hidden weights far beyond the adaptation's reach (a probe: actions 1.1-1.8 apart at ``std`` 0.013, on
        [-1, 1]); Plappert et al. put LayerNorm there instead. The output layer's noise is a deviation of the
        policy that is a function of the state, the same through the episode."""
        import torch
        from torch import nn

        p = copy.deepcopy(actor).eval()
        p.__dict__.pop("_eval_plan", None)  # rebuilt for the copy's own layers on its first forward
        out = [m for m in p.modules() if isinstance(m, nn.Linear)][-1]
        with torch.no_grad():
            for t in (out.weight, out.bias):
                t.add_(torch.from_numpy(self.rng.normal(0.0, self.std, tuple(t.shape)).astype(np.float32)))
        return p

    def act(self, learner, obs: np.ndarray, epsilon: float, rng: np.random.Generator) -> np.ndarray:
        """As :func:`epsilon_greedy` (the same ``rng`` draws), with the episode's perturbed actor (made from
        ``learner.actor`` on the episode's first call) in place of the actor."""
        import torch

        if epsilon > 0.0 and rng.random() < epsilon:
            return rng.uniform(-1.0, 1.0, size=learner.act_dim).astype(np.float32)
        if self.actor is None:
            self.actor = self.perturb(learner.actor)
        x = torch.from_numpy(np.ascontiguousarray(obs, dtype=np.float32).reshape(1, -1))
        with torch.no_grad():
            return self.actor.forward_running_stats(learner._scale(x)).numpy()[0]

    def adapt(self, learner, states: np.ndarray) -> float:
        """Plappert et al.'s adaptation on raw ``states`` ``(B, obs_dim)``: the distance between the learner's
        actions and a fresh perturbation's (this ``std``), then ``std`` down or up; returns the distance."""
        import torch

        probe = self.perturb(learner.actor)
        x = learner._scale(torch.from_numpy(np.ascontiguousarray(states, dtype=np.float32)))
        with torch.no_grad():
            d = float(torch.sqrt(torch.mean((learner.actor.forward_running_stats(x) - probe.forward_running_stats(x)) ** 2)))
        self.std = self.std / self.config.adaptation if d > self.config.target_distance else self.std * self.config.adaptation
        return d

    def reset(self) -> None:
        self.actor = None

    def state_dict(self) -> dict:
        return {"std": self.std, "rng_state": self.rng.bit_generator.state}

    def load_state_dict(self, d: dict) -> None:
        std = float(d["std"])
        if not (math.isfinite(std) and std > 0):
            raise ValueError(f"param_noise std {std!r}")
        self.std = std
        self.rng.bit_generator.state = d["rng_state"]
