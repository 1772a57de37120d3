"""SAC, soft actor-critic (Haarnoja et al., ICML 2018; automatic entropy tuning from Haarnoja et al., 2018,
"Soft Actor-Critic Algorithms and Applications"): issue 41's exploration-and-stability candidate, a
reference flat learner, not one of the paper's.

What differs from :class:`hmp.rl.ddpg.DDPG`:

* a **stochastic, tanh-squashed Gaussian policy** (:class:`GaussianActor`): ``a = tanh(mu(s) + sigma(s) * eps)``,
  ``eps ~ N(0, I)``; its log-density is the Gaussian's minus ``sum log(1 - a**2 + 1e-6)`` (the change of
  variables through tanh, appendix C of the 2018 paper). It explores by sampling; greedy acting (the
  evaluation epochs, the probes) takes ``tanh(mu(s))``;
* **twin critics** regressed on the soft target ``y = r + gamma**k * (1 - terminated) * (min(Q1', Q2')(s', a')
  - alpha * log pi(a' | s'))`` with ``a' ~ pi(. | s')`` (no target actor);
* the actor minimises ``alpha * log pi(a | s) - min(Q1, Q2)(s, a)`` by the reparameterisation trick;
* the **temperature** ``alpha`` is learned (``autotune``) to hold the policy's entropy near
  ``target_entropy`` (``-act_dim``, the 2018 paper's heuristic), or fixed at ``alpha``.

The update follows CleanRL's ``sac_continuous_action.py`` (one critic step, then one actor and temperature
step, the targets soft-updated after every critic step) at Table I's sizes and rates where the paper's DDPG
has them (:class:`SACConfig` says which setting comes from where). The Gaussian draws come from two NumPy
generators (acting and updating), saved with the checkpoint, so a resumed run continues the same stream.
The update is plain autograd (no lean path, :mod:`hmp.rl.lean`, which is DDPG's and TD3's).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from hmp.rl.buffer import Batch, ReplayBuffer, TensorBatch, as_tensors, updates_from
from hmp.rl.ddpg import SoftUpdate, make_adam, seeded_init
from hmp.rl.networks import Critic, mlp
from hmp.rl.torch_scaling import BoxScaler, make_scaler

__all__ = ["GaussianActor", "SAC", "SACConfig", "squashed_log_prob"]

TANH_EPS = 1e-6  # inside log(1 - tanh(u)**2 + eps): the 2018 paper's and CleanRL's guard at |a| -> 1


@dataclass(frozen=True)
class SACConfig:
    """SAC hyperparameters: Table I (DESIGN §5) where the paper's DDPG has the setting, SAC's own
    (Haarnoja et al., 2018; CleanRL's defaults) otherwise, hmp's flat-DDPG choice where neither says."""

    actor_hidden: tuple[int, ...] = (400, 300)  # Table I (SAC: 256-256)
    critic_hidden: tuple[int, ...] = (400, 300)  # Table I, each of the twin critics (SAC: 256-256)
    actor_lr: float = 1e-4  # Table I, Adam (SAC: 3e-4)
    critic_lr: float = 1e-3  # Table I, Adam (SAC: 3e-4; CleanRL: 1e-3)
    alpha_lr: float = 1e-3  # CleanRL's q_lr for the temperature (SAC: 3e-4)
    batch_size: int = 64  # Table I (SAC: 256)
    gamma: float = 0.99  # Table I (SAC: 0.99)
    tau: float = 0.01  # Table I (SAC: 0.005)
    buffer_size: int = 100_000  # hmp's DDPG choice (SAC: 1e6)
    learning_starts: int = 1_000  # hmp's DDPG choice (CleanRL: 5,000 random steps first)
    alpha: float = 0.2  # the temperature, fixed (autotune false) or its start (CleanRL: 0.2)
    autotune: bool = True  # learn alpha towards target_entropy (the 2018 paper)
    target_entropy: float | None = None  # None: -act_dim (the 2018 paper's heuristic)
    log_std_min: float = -5.0  # CleanRL: the policy's log sigma is squashed into [min, max]
    log_std_max: float = 2.0
    critic_layer_norm: bool = False  # issue 41: LayerNorm in the critics' hidden layers, as DDPG's setting

    def __post_init__(self) -> None:
        if self.alpha <= 0:
            raise ValueError("SACConfig.alpha must be > 0")
        if not self.log_std_min < self.log_std_max:
            raise ValueError("SACConfig.log_std_min must be below log_std_max")


def squashed_log_prob(u: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """``log pi(tanh(u))`` ``(B,)`` of pre-squash samples ``u`` ``(B, act_dim)`` of ``N(mean, exp(log_std))``:
    the Gaussian's log-density minus ``sum log(1 - tanh(u)**2 + TANH_EPS)`` over the action's dimensions."""
    var = torch.exp(2.0 * log_std)
    gauss = -((u - mean) ** 2) / (2.0 * var) - log_std - 0.5 * math.log(2.0 * math.pi)
    return (gauss - torch.log(1.0 - torch.tanh(u) ** 2 + TANH_EPS)).sum(dim=1)


class GaussianActor(nn.Module):
    """``s -> (mu(s), log sigma(s))`` of a tanh-squashed Gaussian: one ReLU MLP of ``hidden`` widths whose
    last Linear has ``2 * act_dim`` outputs; ``log sigma = min + (max - min) * (tanh(raw) + 1) / 2``
    (CleanRL's bounded form)."""

    def __init__(self, obs_dim: int, act_dim: int = 1, hidden: Sequence[int] = (400, 300), *,
                 log_std_min: float = -5.0, log_std_max: float = 2.0) -> None:
        super().__init__()
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.log_std_min, self.log_std_max = float(log_std_min), float(log_std_max)
        self.net = mlp(self.obs_dim, tuple(hidden), 2 * self.act_dim)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean, raw = self.net(obs).split(self.act_dim, dim=1)
        log_std = self.log_std_min + 0.5 * (self.log_std_max - self.log_std_min) * (torch.tanh(raw) + 1.0)
        return mean, log_std

    def sample(self, obs: torch.Tensor, eps: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(a, log pi(a | s))`` for standard-normal ``eps`` ``(B, act_dim)``: ``a = tanh(mu + sigma * eps)``."""
        mean, log_std = self(obs)
        u = mean + torch.exp(log_std) * eps
        return torch.tanh(u), squashed_log_prob(u, mean, log_std)

    def greedy(self, obs: torch.Tensor) -> torch.Tensor:
        """``tanh(mu(s))``, the deterministic action of evaluation."""
        return torch.tanh(self(obs)[0])


class SAC:
    """Soft actor-critic (module docstring), with the base-learner interface DDPG and TD3 have
    (:class:`hmp.rl.learners.BaseLearner`): :meth:`act_batch` (greedy), :meth:`q_values`, :meth:`make_buffer`,
    :meth:`train_from`, :meth:`update`, :meth:`clone`, :meth:`state_dict`, :meth:`load_state_dict`;
    :meth:`sample_action` explores.

    Attributes: ``actor``, ``critic``, ``critic2``, ``critic_target``, ``critic2_target``, ``log_alpha``
    (a 1-element tensor), the optimisers, ``rng`` (acting draws), ``update_rng`` (the update's draws),
    ``n_updates``.
    """

    def __init__(self, obs_dim: int, act_dim: int = 1, config: SACConfig = SACConfig(),
                 obs_low: np.ndarray | None = None, obs_high: np.ndarray | None = None, seed: int = 0) -> None:
        self.obs_dim, self.act_dim, self.config, self.seed = int(obs_dim), int(act_dim), config, int(seed)
        self.scaler = make_scaler(self.obs_dim, obs_low, obs_high)
        with seeded_init(self.seed):
            self.actor = GaussianActor(self.obs_dim, self.act_dim, config.actor_hidden,
                                       log_std_min=config.log_std_min, log_std_max=config.log_std_max)
            self.critic = Critic(self.obs_dim, self.act_dim, config.critic_hidden, final_init=None,
                                 layer_norm=config.critic_layer_norm)
            self.critic2 = Critic(self.obs_dim, self.act_dim, config.critic_hidden, final_init=None,
                                  layer_norm=config.critic_layer_norm)
        self.critic_target = copy.deepcopy(self.critic).eval().requires_grad_(False)
        self.critic2_target = copy.deepcopy(self.critic2).eval().requires_grad_(False)
        self.log_alpha = torch.tensor([math.log(config.alpha)], requires_grad=config.autotune)
        self.target_entropy = -float(self.act_dim) if config.target_entropy is None else float(config.target_entropy)
        self.actor_optimizer = make_adam(self.actor.parameters(), config.actor_lr)
        self.critic_optimizer = make_adam([*self.critic.parameters(), *self.critic2.parameters()], config.critic_lr)
        self.alpha_optimizer = make_adam([self.log_alpha], config.alpha_lr) if config.autotune else None
        self.rng = np.random.default_rng(self.seed)  # acting
        self.update_rng = np.random.default_rng([self.seed, 2])  # the update's two draws per row
        self.n_updates = 0
        self._critic_params = [*self.critic.parameters(), *self.critic2.parameters()]
        self._soft = (SoftUpdate(self.critic_target, self.critic), SoftUpdate(self.critic2_target, self.critic2))

    @property
    def alpha(self) -> float:
        return float(self.log_alpha.detach().exp())

    def _scale(self, obs: torch.Tensor) -> torch.Tensor:
        return obs if self.scaler is None else self.scaler.torch(obs)

    def _obs(self, obs: np.ndarray) -> torch.Tensor:
        return self._scale(torch.from_numpy(np.ascontiguousarray(obs, dtype=np.float32).reshape(-1, self.obs_dim)))

    def make_buffer(self, seed: int | None = None) -> ReplayBuffer:
        """A continuous-action :class:`ReplayBuffer` of ``config.buffer_size`` rows."""
        return ReplayBuffer(self.config.buffer_size, self.obs_dim, self.act_dim, seed=seed)

    # ------------------------------------------------------------------ acting
    @torch.no_grad()
    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        """Greedy actions ``tanh(mu(s))``: ``(B, obs_dim) -> (B, act_dim)`` float32 in (-1, 1)."""
        return self.actor.greedy(self._obs(obs)).numpy()

    @torch.no_grad()
    def sample_action(self, obs: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """One exploring action ``(act_dim,)`` float32: ``tanh(mu + sigma * eps)``, ``eps`` ``act_dim``
        standard normals from ``rng`` (``None``: ``self.rng``)."""
        eps = (self.rng if rng is None else rng).standard_normal((1, self.act_dim)).astype(np.float32)
        return self.actor.sample(self._obs(obs), torch.from_numpy(eps))[0][0].numpy()

    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        """:meth:`sample_action` when exploring, else the greedy action, ``(act_dim,)``."""
        return self.sample_action(obs) if explore else self.act_batch(obs)[0]

    @torch.no_grad()
    def q_values(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """``Q1(s, a)`` of one state and several actions ``(n, act_dim)``: ``(n,)`` float32."""
        a = torch.from_numpy(np.ascontiguousarray(actions, dtype=np.float32).reshape(-1, self.act_dim))
        return self.critic(self._obs(obs).expand(len(a), -1), a).reshape(-1).numpy()

    # ------------------------------------------------------------------ learning
    def _draw(self, n: int) -> torch.Tensor:
        return torch.from_numpy(self.update_rng.standard_normal((n, self.act_dim)).astype(np.float32))

    @torch.no_grad()
    def compute_targets(self, batch: Batch | TensorBatch, eps: torch.Tensor | None = None) -> torch.Tensor:
        """The soft target ``y`` ``(B,)`` (module docstring) with ``a' = tanh(mu(s') + sigma(s') * eps)``;
        ``eps`` ``(B, act_dim)`` drawn from ``update_rng`` if ``None``."""
        b = as_tensors(batch)
        next_obs = self._scale(b.next_obs)
        a_next, logp_next = self.actor.sample(next_obs, self._draw(len(next_obs)) if eps is None else eps)
        q_next = torch.minimum(self.critic_target(next_obs, a_next), self.critic2_target(next_obs, a_next))
        discount = torch.pow(self.config.gamma, b.k.to(torch.float32))
        not_done = 1.0 - b.terminated.to(torch.float32)
        return b.reward + discount * not_done * (q_next - self.alpha * logp_next)

    def update(self, batch: Batch | TensorBatch) -> dict[str, float]:
        """One critic step on ``MSE(Q1, y) + MSE(Q2, y)``, one actor step on ``alpha * log pi - min(Q1, Q2)``
        (the critics frozen), one temperature step on ``-log_alpha * (log pi + target_entropy)`` (autotune),
        then the soft update of both target critics. Returns ``critic_loss``, ``q_mean`` (``mean Q1(s, a)``
        before the step), ``actor_loss``, ``alpha`` (after the step) and ``entropy`` (``-mean log pi``)."""
        cfg = self.config
        b = as_tensors(batch)
        obs = self._scale(b.obs)
        act = b.action.to(torch.float32).reshape(-1, self.act_dim)
        y = self.compute_targets(b)
        q1, q2 = self.critic(obs, act), self.critic2(obs, act)
        critic_loss = F.mse_loss(q1, y) + F.mse_loss(q2, y)
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optimizer.step()
        for p in self._critic_params:
            p.requires_grad_(False)
        try:
            a, logp = self.actor.sample(obs, self._draw(len(obs)))
            q_pi = torch.minimum(self.critic(obs, a), self.critic2(obs, a))
            actor_loss = (self.log_alpha.detach().exp() * logp - q_pi).mean()
            self.actor_optimizer.zero_grad(set_to_none=True)
            actor_loss.backward()
            self.actor_optimizer.step()
        finally:
            for p in self._critic_params:
                p.requires_grad_(True)
        if self.alpha_optimizer is not None:
            alpha_loss = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()
            self.alpha_optimizer.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_optimizer.step()
        for soft in self._soft:
            soft(cfg.tau)
        self.n_updates += 1
        return {"critic_loss": critic_loss.item(), "q_mean": q1.detach().mean().item(),
                "actor_loss": actor_loss.item(), "alpha": self.alpha, "entropy": -logp.detach().mean().item()}

    def train_from(self, buffer: ReplayBuffer, n_updates: int = 1) -> dict[str, float] | None:
        """``n_updates`` updates on batches of ``config.batch_size`` from ``buffer`` once it holds
        ``config.learning_starts`` rows; the last metrics or ``None``."""
        return updates_from(self, buffer, n_updates)

    # ------------------------------------------------------------------ checkpoints
    _MODULES = ("actor", "critic", "critic2", "critic_target", "critic2_target", "actor_optimizer", "critic_optimizer")

    def state_dict(self) -> dict:
        """Networks, targets, optimisers, temperature, counters, both RNGs and the scaler: tensors and plain
        data (``torch.load(weights_only=True)`` reads it)."""
        d = {name: getattr(self, name).state_dict() for name in self._MODULES}
        d.update(obs_dim=self.obs_dim, act_dim=self.act_dim, config=asdict(self.config),
                 log_alpha=self.log_alpha.detach().clone(), n_updates=self.n_updates,
                 alpha_optimizer=None if self.alpha_optimizer is None else self.alpha_optimizer.state_dict(),
                 rng_state=self.rng.bit_generator.state, update_rng_state=self.update_rng.bit_generator.state,
                 scaler=None if self.scaler is None else {"low": torch.from_numpy(self.scaler.low.copy()),
                                                          "high": torch.from_numpy(self.scaler.high.copy())})
        return d

    def load_state_dict(self, d: dict) -> None:
        """Restore :meth:`state_dict` into a learner built with the same sizes and config."""
        if (int(d["obs_dim"]), int(d["act_dim"])) != (self.obs_dim, self.act_dim):
            raise ValueError(f"SAC.load_state_dict: saved dims {(d['obs_dim'], d['act_dim'])} != "
                             f"{(self.obs_dim, self.act_dim)}")
        for name in self._MODULES:
            getattr(self, name).load_state_dict(d[name])
        with torch.no_grad():
            self.log_alpha.copy_(d["log_alpha"])
        if self.alpha_optimizer is not None:
            self.alpha_optimizer.load_state_dict(d["alpha_optimizer"])
        self.n_updates = int(d["n_updates"])
        self.rng.bit_generator.state = d["rng_state"]
        self.update_rng.bit_generator.state = d["update_rng_state"]
        sc = d.get("scaler")
        self.scaler = None if sc is None else BoxScaler(np.asarray(sc["low"]), np.asarray(sc["high"]))

    def clone(self, seed: int | None = None) -> SAC:
        """A deep copy; with ``seed`` it gets fresh acting and update RNGs."""
        other = copy.deepcopy(self)
        if seed is not None:
            other.seed = int(seed)
            other.rng, other.update_rng = np.random.default_rng(seed), np.random.default_rng([int(seed), 2])
        return other

    def __repr__(self) -> str:
        return f"SAC(obs_dim={self.obs_dim}, act_dim={self.act_dim}, n_updates={self.n_updates}, alpha={self.alpha:.4g})"
