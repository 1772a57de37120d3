"""TD3, twin delayed DDPG (Fujimoto, van Hoof and Meger, ICML 2018): a reference flat learner, not one of
the paper's.

Three changes to :class:`hmp.rl.ddpg.DDPG`, whose acting, scaling, replay, actor step, optimiser and
soft-update code it reuses:

* **twin critics** ``Q1``, ``Q2`` (two :class:`~hmp.rl.networks.Critic`), both regressed on one target
  built from the smaller of the two target critics (clipped double Q-learning);
* **target-policy smoothing**: the target action is ``clip(pi'(s') + clip(eps, -c, c), -1, 1)`` with
  ``eps ~ N(0, target_noise)`` drawn afresh for every row of every update;
* **delayed policy updates**: the actor steps (ascending ``Q1``) and all three targets are soft-updated
  once every ``policy_delay`` critic updates, on the ``policy_delay``-th, ``2 * policy_delay``-th, ...
  (as Fujimoto's code and Stable-Baselines3 count).

Exploration is Gaussian: ``clip(pi(s) + N(0, exploration_noise), -1, 1)`` (:meth:`TD3.act`); the agent
(:class:`hmp.baselines.FlatTD3`) acts uniformly at random until learning starts, as Fujimoto's code
(``start_timesteps``) and Stable-Baselines3 (``learning_starts``) do.

The actor has no BatchNorm and the output layers keep PyTorch's default init (TD3's, and SB3's, so that
``experiments/td3_anchor.py`` compares like with like); :class:`TD3Config` says which setting comes from
where. Observations are scaled by the same :class:`~hmp.rl.torch_scaling.BoxScaler` as DDPG's.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from hmp.rl import lean
from hmp.rl.buffer import Batch, TensorBatch, as_tensors
from hmp.rl.ddpg import DDPG, SoftUpdate, make_adam, seeded_init
from hmp.rl.networks import Actor, Critic
from hmp.rl.torch_scaling import make_scaler

__all__ = ["TD3Config", "TD3"]


@dataclass(frozen=True)
class TD3Config:
    """TD3 hyperparameters: Table I (DESIGN §5) where the paper's DDPG has the setting, TD3's own
    (Fujimoto et al., 2018) otherwise, hmp's flat-DDPG choice where neither says."""

    actor_hidden: tuple[int, ...] = (400, 300)  # Table I (TD3's paper uses the same 400-300)
    critic_hidden: tuple[int, ...] = (400, 300)  # Table I, each of the twin critics
    actor_lr: float = 1e-4  # Table I, Adam (TD3: 1e-3)
    critic_lr: float = 1e-3  # Table I, Adam (TD3: 1e-3)
    batch_size: int = 64  # Table I (TD3: 100)
    gamma: float = 0.99  # Table I (TD3: 0.99)
    tau: float = 0.01  # Table I (TD3: 0.005), on the delayed steps only
    buffer_size: int = 100_000  # hmp's DDPG choice (TD3: 1e6; a run of the protocol has ~1e6 steps)
    learning_starts: int = 1_000  # hmp's DDPG choice (TD3: 10,000 random steps first)
    policy_delay: int = 2  # TD3: one actor and target step per 2 critic steps
    target_noise: float = 0.2  # TD3: std of the target-policy smoothing noise (actions in [-1, 1])
    target_noise_clip: float = 0.5  # TD3: the smoothing noise is clipped to +-0.5
    exploration_noise: float = 0.1  # TD3: std of the Gaussian exploration noise
    critic_weight_decay: float = 0.0  # TD3: none
    max_grad_norm: float | None = None  # TD3: none; clip each network's gradient norm if set
    final_init: float | None = None  # TD3: PyTorch's default init of every layer (DDPG: U(-3e-3, 3e-3))
    actor_batch_norm: bool = False  # TD3: plain ReLU actor (the paper's DDPG actor has BatchNorm, III.C(2))

    def __post_init__(self) -> None:
        if self.policy_delay < 1:
            raise ValueError("TD3Config.policy_delay must be >= 1")
        if min(self.target_noise, self.target_noise_clip, self.exploration_noise) < 0:
            raise ValueError("TD3Config: target_noise, target_noise_clip and exploration_noise must be >= 0")


class TD3(DDPG):
    """Twin delayed DDPG (module docstring), with :class:`DDPG`'s interface: :meth:`act_batch`,
    :meth:`make_buffer`, :meth:`train_from`, :meth:`state_dict`, :meth:`clone` work as there.

    Attributes beyond DDPG's: ``critic2``, ``critic2_target``; ``critic_optimizer`` is one Adam over both
    critics (Adam is per parameter: the same steps as two); ``target_rng`` draws the smoothing noise;
    ``n_updates`` counts critic updates.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int = 1,
        config: TD3Config = TD3Config(),
        obs_low: np.ndarray | None = None,
        obs_high: np.ndarray | None = None,
        seed: int = 0,
    ) -> None:  # DDPG.__init__ is not called: the networks and optimisers differ
        self.obs_dim = int(obs_dim)
        self.act_dim = int(act_dim)
        self.config = config
        self.seed = int(seed)
        self.scaler = make_scaler(self.obs_dim, obs_low, obs_high)
        with seeded_init(self.seed):
            self.actor = Actor(self.obs_dim, self.act_dim, config.actor_hidden, final_init=config.final_init,
                               batch_norm=config.actor_batch_norm)
            self.critic = Critic(self.obs_dim, self.act_dim, config.critic_hidden, final_init=config.final_init)
            self.critic2 = Critic(self.obs_dim, self.act_dim, config.critic_hidden, final_init=config.final_init)
        self.actor_target = copy.deepcopy(self.actor).eval()
        self.critic_target = copy.deepcopy(self.critic).eval()
        self.critic2_target = copy.deepcopy(self.critic2).eval()
        for net in (self.actor_target, self.critic_target, self.critic2_target):
            net.requires_grad_(False)
        self.actor_optimizer = make_adam(self.actor.parameters(), config.actor_lr)
        self.critic_optimizer = make_adam([*self.critic.parameters(), *self.critic2.parameters()], config.critic_lr,
                                          config.critic_weight_decay)
        self.rng = np.random.default_rng(self.seed)  # exploration noise
        self.target_rng = np.random.default_rng([self.seed, 1])  # target-policy smoothing noise
        self.n_updates = 0
        self._critic_params = list(self.critic.parameters())  # frozen during the actor step
        self._soft_critic = SoftUpdate(self.critic_target, self.critic)
        self._soft_critic2 = SoftUpdate(self.critic2_target, self.critic2)
        self._soft_actor = SoftUpdate(self.actor_target, self.actor)
        self.lean = self._lean_supported()

    def _lean_supported(self) -> bool:
        return lean.lean_supported(self.actor, [self.critic, self.critic2],
                                   [self.actor_optimizer, self.critic_optimizer], self.config.max_grad_norm)

    # ------------------------------------------------------------------ acting
    def act(self, obs: np.ndarray, noise_std: float = 0.0, rng: np.random.Generator | None = None) -> np.ndarray:
        """``clip(pi(s) + N(0, noise_std), -1, 1)`` ``(act_dim,)`` float32; ``noise_std = 0``: greedy.

        Randomness from ``rng`` or, if ``None``, ``self.rng``: ``act_dim`` normal draws when ``noise_std > 0``."""
        a = self.act_batch(obs)[0]
        if noise_std > 0.0:
            rng = self.rng if rng is None else rng
            a = np.clip(a + rng.normal(0.0, noise_std, self.act_dim), -1.0, 1.0).astype(np.float32)
        return a

    # ------------------------------------------------------------------ learning
    @torch.no_grad()
    def smoothed_target_action(self, scaled_next_obs: torch.Tensor, noise: torch.Tensor | None = None) -> torch.Tensor:
        """``clip(pi'(s') + clip(noise, -c, c), -1, 1)`` on scaled observations; ``noise`` ``(B, act_dim)``
        is the unclipped perturbation, drawn from ``N(0, target_noise)`` with ``target_rng`` if ``None``."""
        cfg = self.config
        a = self._target_policy(scaled_next_obs)
        if noise is None:
            noise = torch.from_numpy(self.target_rng.normal(0.0, cfg.target_noise, tuple(a.shape)).astype(np.float32))
        return (a + noise.reshape(a.shape).clamp(-cfg.target_noise_clip, cfg.target_noise_clip)).clamp(-1.0, 1.0)

    @torch.no_grad()
    def compute_targets(self, batch: Batch | TensorBatch, noise: torch.Tensor | None = None) -> torch.Tensor:
        """``y = r + gamma**k * (1 - terminated) * min(Q1'(s', a~), Q2'(s', a~))``, ``(B,)``, with the
        smoothed target action ``a~`` of :meth:`smoothed_target_action` (``noise`` as there)."""
        b = as_tensors(batch)
        next_obs = self._scale(b.next_obs)
        a_next = self.smoothed_target_action(next_obs, noise)
        q_next = torch.minimum(self.critic_target(next_obs, a_next), self.critic2_target(next_obs, a_next))
        discount = torch.pow(self.config.gamma, b.k.to(torch.float32))
        not_done = 1.0 - b.terminated.to(torch.float32)
        return b.reward + discount * not_done * q_next

    def update(self, batch: Batch | TensorBatch, noise: torch.Tensor | None = None) -> dict[str, float]:
        """:meth:`update_reference` through the lean path (:mod:`hmp.rl.lean`, bit for bit) where
        :attr:`lean` is set."""
        if not self.lean:
            return self.update_reference(batch, noise)
        cfg = self.config
        b = as_tensors(batch)
        obs = self._scale(b.obs)
        act = b.action.to(torch.float32).reshape(-1, self.act_dim)
        y = self._lean_targets(b, noise)
        critic_loss, q1, grads = lean.critic_step_grads([self.critic, self.critic2], obs, act, y)
        lean.adam_step(self.critic_optimizer, grads)
        self.n_updates += 1
        out = {"critic_loss": critic_loss.item(), "q_mean": q1.mean().item()}
        if self.n_updates % cfg.policy_delay == 0:
            if not self.actor.training:  # the reference leaves the actor in train mode
                self.actor.train()
            actor_loss, grads = lean.actor_step_grads(self.actor, self.critic, obs, obs)
            lean.adam_step(self.actor_optimizer, grads)
            out["actor_loss"] = actor_loss.item()
            self._soft_critic(cfg.tau)
            self._soft_critic2(cfg.tau)
            self._soft_actor(cfg.tau)
        return out

    @torch.no_grad()
    def _lean_targets(self, b: TensorBatch, noise: torch.Tensor | None) -> torch.Tensor:
        """:meth:`compute_targets` with the target critics' functional forward (the same kernels)."""
        next_obs = self._scale(b.next_obs)
        a_next = self.smoothed_target_action(next_obs, noise)
        q_next = torch.minimum(lean.mlp_q(self.critic_target, next_obs, a_next),
                               lean.mlp_q(self.critic2_target, next_obs, a_next))
        discount = torch.pow(self.config.gamma, b.k.to(torch.float32))
        not_done = 1.0 - b.terminated.to(torch.float32)
        return b.reward + discount * not_done * q_next

    def update_reference(self, batch: Batch | TensorBatch, noise: torch.Tensor | None = None) -> dict[str, float]:
        """The pinned autograd reference of :meth:`update`. One step of both critics on ``MSE(Q1, y) + MSE(Q2, y)``; on every ``policy_delay``-th call also
        one actor step (ascending ``Q1(s, pi(s))``) and the soft update of all three targets.

        Returns ``critic_loss`` (the sum of both MSEs), ``q_mean`` (``mean Q1(s, a)`` before the step)
        and, on an actor step, ``actor_loss``."""
        cfg = self.config
        b = as_tensors(batch)
        obs = self._scale(b.obs)
        act = b.action.to(torch.float32).reshape(-1, self.act_dim)
        y = self.compute_targets(b, noise)
        q1, q2 = self.critic(obs, act), self.critic2(obs, act)
        critic_loss = F.mse_loss(q1, y) + F.mse_loss(q2, y)
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        if cfg.max_grad_norm is not None:
            nn.utils.clip_grad_norm_(self.critic.parameters(), cfg.max_grad_norm)
            nn.utils.clip_grad_norm_(self.critic2.parameters(), cfg.max_grad_norm)
        self.critic_optimizer.step()
        self.n_updates += 1
        out = {"critic_loss": critic_loss.item(), "q_mean": q1.detach().mean().item()}
        if self.n_updates % cfg.policy_delay == 0:
            out["actor_loss"] = self._actor_step(obs, self.critic, self._critic_params, obs)[0].item()
            self._soft_critic(cfg.tau)
            self._soft_critic2(cfg.tau)
            self._soft_actor(cfg.tau)
        return out

    # The MP agent's DDPG-only variants (HierarchicalConfig refuses them with a TD3 execution layer)
    def update_actor_against(self, batch, other) -> dict[str, float]:
        raise NotImplementedError("TD3's actor follows its own Q1 (the MP agent's mp_critic 'fallback' is DDPG's)")

    def update_with_cloning(self, batch, cloning, cloning_weight) -> dict[str, float]:
        """:meth:`update` where ``cloning`` is None (the MP agent's fallback without ``cloning_margin``); TD3's
        actor loss has no cloning term."""
        if cloning is None:
            return self.update(batch)
        raise NotImplementedError("TD3's actor loss has no cloning term (the MP agent's cloning_margin is DDPG's)")

    def fit_advantage_weighted(self, *args, **kwargs):
        raise NotImplementedError("TD3 has no advantage-weighted fit (the MP agent's mp_fit 'awr' is DDPG's)")

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """:meth:`DDPG.state_dict` plus the second critic, its target and the smoothing-noise RNG
        (``torch.load(weights_only=True)`` reads it)."""
        d = super().state_dict()
        d.update(critic2=self.critic2.state_dict(), critic2_target=self.critic2_target.state_dict(),
                 target_rng_state=self.target_rng.bit_generator.state)
        return d

    def load_state_dict(self, d: dict) -> None:
        super().load_state_dict(d)
        self.critic2.load_state_dict(d["critic2"])
        self.critic2_target.load_state_dict(d["critic2_target"])
        self.target_rng.bit_generator.state = d["target_rng_state"]

    def clone(self, seed: int | None = None) -> TD3:
        other = super().clone(seed)
        if seed is not None:
            other.target_rng = np.random.default_rng([int(seed), 1])
        return other

    def __repr__(self) -> str:
        return f"TD3(obs_dim={self.obs_dim}, act_dim={self.act_dim}, n_updates={self.n_updates})"
