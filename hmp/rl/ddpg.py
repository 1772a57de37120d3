"""DDPG (paper II.C, eqs. 2-5; Lillicrap et al., 2016), the intra-option policy of a motion primitive and
the flat baseline.

The learner owns its networks and optimisers, not its replay memory: :meth:`DDPG.make_buffer` builds a
:class:`~hmp.rl.buffer.ReplayBuffer` of the configured size, and the caller's loop decides when to
update (``len(buffer) >= config.learning_starts``), e.g. with :meth:`DDPG.train_from`.

Observations are stored raw in the buffer; the learner scales them with a
:class:`~hmp.rl.torch_scaling.BoxScaler` (when ``obs_low``/``obs_high`` are given) in :meth:`act`,
:meth:`compute_targets` and :meth:`update` alike.

BatchNorm (actor only, paper III.C(2)):

* :meth:`act` / :meth:`act_batch` run the online actor in eval mode (running statistics; works for a
  single observation; acting does not change the statistics);
* :meth:`update` runs the online actor in train mode (batch statistics; the running statistics are
  updated) for the policy gradient;
* the target actor is always evaluated in eval mode, with running statistics that follow the online
  actor's by the same soft update as the weights (:func:`soft_update` blends floating-point buffers
  too). The target therefore tracks the policy as it acts.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from hmp.rl import lean
from hmp.rl.buffer import Batch, ReplayBuffer, TensorBatch, as_tensors, updates_from
from hmp.rl.exploration import epsilon_greedy
from hmp.rl.networks import DDPG_FINAL_INIT, Actor, Critic
from hmp.rl.torch_scaling import BoxScaler, make_scaler

__all__ = ["DDPGConfig", "DDPG", "SoftUpdate", "soft_update", "hard_update", "seeded_init", "make_adam"]

ADVANTAGE_SD_FLOOR = 1e-6  # AWR's normaliser of the advantages: a batch whose advantages are all equal gets weight 1


@dataclass(frozen=True)
class DDPGConfig:
    """DDPG hyperparameters. Defaults: paper Table I where it has a value, else as noted."""

    actor_hidden: tuple[int, ...] = (400, 300)  # Table I: 2 hidden layers, 400 and 300
    critic_hidden: tuple[int, ...] = (400, 300)  # Table I: 2 hidden layers, 400 and 300
    actor_lr: float = 1e-4  # Table I, Adam
    critic_lr: float = 1e-3  # Table I, Adam
    batch_size: int = 64  # Table I
    gamma: float = 0.99  # Table I, discount per env step
    tau: float = 0.01  # Table I, soft target update (eq. 5)
    buffer_size: int = 100_000  # not in the paper; transitions (~300 episodes of ~340 steps)
    learning_starts: int = 1_000  # not in the paper; transitions stored before the first update
    critic_weight_decay: float = 0.0  # not in the paper (Lillicrap et al. used 1e-2); L2 on the critic
    max_grad_norm: float | None = None  # not in the paper; clip each network's gradient norm if set
    final_init: float | None = DDPG_FINAL_INIT  # not in the paper; U(-3e-3, 3e-3) output layers (Lillicrap)
    critic_layer_norm: bool = False  # not in the paper; issue 41: LayerNorm in the critic's hidden layers
    actor_batch_norm: bool = True  # paper III.C(2); issue 41: false drops the actor's BatchNorm (TD3's actor)


class SoftUpdate:
    """Polyak update, eq. 5, of a fixed ``(target, source)`` pair: ``target <- tau * source + (1 - tau)
    * target`` in place, as ``target * (1 - tau) + tau * source`` in the parameters' dtype.

    Covers every parameter and every floating-point buffer (BatchNorm running mean/var); integer
    buffers (``num_batches_tracked``) are copied. The tensor lists are collected once, at construction
    (walking the module tree on every update cost ~5% of a learning step); build a new one when a module
    replaces a parameter (as :meth:`hmp.rl.networks.QNetwork.grow` does).
    """

    def __init__(self, target: nn.Module, source: nn.Module) -> None:
        t_params, s_params = list(target.parameters()), list(source.parameters())
        if len(t_params) != len(s_params):
            raise ValueError("soft_update: target and source have different parameter lists")
        t_buf, s_buf = list(target.buffers()), list(source.buffers())
        if len(t_buf) != len(s_buf):
            raise ValueError("soft_update: target and source have different buffers")
        self.t_all = t_params + [b for b in t_buf if b.is_floating_point()]
        self.s_all = s_params + [b for b in s_buf if b.is_floating_point()]
        self.t_int = [b for b in t_buf if not b.is_floating_point()]
        self.s_int = [b for b in s_buf if not b.is_floating_point()]

    @torch.no_grad()
    def __call__(self, tau: float) -> None:
        if self.t_all:
            torch._foreach_mul_(self.t_all, 1.0 - tau)
            torch._foreach_add_(self.t_all, self.s_all, alpha=tau)
        for tb, sb in zip(self.t_int, self.s_int):
            tb.copy_(sb)


def soft_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    """One Polyak update (eq. 5) of ``target`` towards ``source``: :class:`SoftUpdate` for one call."""
    SoftUpdate(target, source)(tau)


@torch.no_grad()
def hard_update(target: nn.Module, source: nn.Module) -> None:
    """``target <- source`` (parameters and buffers)."""
    target.load_state_dict(source.state_dict())


class seeded_init:
    """Context manager: seed torch's CPU RNG with ``seed`` for network construction, then restore it,
    so building a learner is deterministic and leaves the global torch RNG untouched."""

    def __init__(self, seed: int) -> None:
        self.seed = int(seed) % (2**63)
        self._fork = None

    def __enter__(self) -> None:
        self._fork = torch.random.fork_rng(devices=[])
        self._fork.__enter__()
        torch.manual_seed(self.seed)

    def __exit__(self, *exc) -> None:
        self._fork.__exit__(*exc)


def make_adam(params, lr: float, weight_decay: float = 0.0) -> torch.optim.Adam:
    """Adam (Table I: "all the networks are trained with Adam"), PyTorch defaults betas=(0.9, 0.999),
    eps=1e-8; the fused CPU kernel (about 2.5x faster on 400-300 nets) where this torch build has it."""
    params = list(params)
    try:
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay, fused=True)
    except (RuntimeError, TypeError, ValueError):  # pragma: no cover - older torch / unsupported device
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay)


def _np_rng_state(rng: np.random.Generator) -> dict:
    return rng.bit_generator.state


@dataclass(frozen=True)
class CloningTargets:
    """What :meth:`DDPG.update_with_cloning`'s term pulls the actor towards: scaled states ``obs`` ``(B_c,
    obs_dim)``, a teacher's actions there ``(B_c, act_dim)`` and the states where they are the better
    ones, ``better`` ``(B_c,)`` bool (:meth:`DDPG.cloning_targets`)."""

    obs: torch.Tensor
    action: torch.Tensor
    better: torch.Tensor


class DDPG:
    """Deep deterministic policy gradient with epsilon-greedy exploration.

    Args:
        obs_dim: observation size (8 in the paper's eq. 1).
        act_dim: action size (1: throttle > 0, brake < 0).
        config: hyperparameters.
        obs_low, obs_high: observation bounds for the :class:`BoxScaler`; both ``None`` = no scaling.
        seed: seeds network init (without touching torch's global RNG) and the exploration RNG.

    Attributes: ``actor``, ``actor_target``, ``critic``, ``critic_target`` (``nn.Module``),
    ``actor_optimizer``, ``critic_optimizer`` (Adam), ``scaler`` (``BoxScaler | None``), ``rng``
    (exploration ``np.random.Generator``), ``n_updates``.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int = 1,
        config: DDPGConfig = DDPGConfig(),
        obs_low: np.ndarray | None = None,
        obs_high: np.ndarray | None = None,
        seed: int = 0,
    ) -> None:
        self.obs_dim = int(obs_dim)
        self.act_dim = int(act_dim)
        self.config = config
        self.seed = int(seed)
        self.scaler = make_scaler(self.obs_dim, obs_low, obs_high)
        with seeded_init(self.seed):
            self.actor = Actor(self.obs_dim, self.act_dim, config.actor_hidden, final_init=config.final_init,
                               batch_norm=config.actor_batch_norm)
            self.critic = Critic(self.obs_dim, self.act_dim, config.critic_hidden, final_init=config.final_init,
                                 layer_norm=config.critic_layer_norm)
        self.actor_target = copy.deepcopy(self.actor).eval()
        self.critic_target = copy.deepcopy(self.critic).eval()
        for p in (*self.actor_target.parameters(), *self.critic_target.parameters()):
            p.requires_grad_(False)
        self.actor_optimizer = make_adam(self.actor.parameters(), config.actor_lr)
        self.critic_optimizer = make_adam(self.critic.parameters(), config.critic_lr, config.critic_weight_decay)
        self.rng = np.random.default_rng(self.seed)
        self.n_updates = 0
        self._critic_params = list(self.critic.parameters())  # frozen during the actor step
        self._soft_critic = SoftUpdate(self.critic_target, self.critic)
        self._soft_actor = SoftUpdate(self.actor_target, self.actor)
        self.lean = self._lean_supported()

    _NETS = frozenset({"actor", "critic", "actor_target", "critic_target", "critic2", "critic2_target",
                       "actor_optimizer", "critic_optimizer"})

    def __setattr__(self, name: str, value) -> None:
        # a network or optimiser put in after construction (tests, experiments) re-decides the path
        object.__setattr__(self, name, value)
        if name in DDPG._NETS and "lean" in self.__dict__:
            object.__setattr__(self, "lean", self._lean_supported())

    def _lean_supported(self) -> bool:
        """Whether :meth:`update` takes the lean path (:mod:`hmp.rl.lean`, the same bits as the autograd
        reference :meth:`update_reference`): decided once, from the config and the networks and optimisers
        built for it. Set ``lean = False`` to run the reference."""
        return lean.lean_supported(self.actor, [self.critic], [self.actor_optimizer, self.critic_optimizer],
                                   self.config.max_grad_norm)

    # ------------------------------------------------------------------ helpers
    def _scale(self, obs: torch.Tensor) -> torch.Tensor:
        return obs if self.scaler is None else self.scaler.torch(obs)

    def make_buffer(self, seed: int | None = None) -> ReplayBuffer:
        """A continuous-action :class:`ReplayBuffer` of ``config.buffer_size`` rows."""
        return ReplayBuffer(self.config.buffer_size, self.obs_dim, self.act_dim, seed=seed)

    # ------------------------------------------------------------------ acting
    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        """Greedy actions ``(B, obs_dim) -> (B, act_dim)`` float32 in [-1, 1] (BatchNorm running stats,
        as in eval mode; the actor's train/eval mode is left as it is)."""
        x = torch.from_numpy(np.ascontiguousarray(obs, dtype=np.float32).reshape(-1, self.obs_dim))
        if not self.lean:
            return self._act_batch_reference(x)
        with torch.no_grad():  # inference_mode's context costs more than it saves on one row
            return self.actor.forward_running_stats(self._scale(x)).numpy()

    @torch.inference_mode()
    def _act_batch_reference(self, x: torch.Tensor) -> np.ndarray:
        """The acting path before issue 42 (the pinned reference of :meth:`act_batch`)."""
        return self.actor.forward_running_stats_reference(self._scale(x)).numpy()

    def act(self, obs: np.ndarray, epsilon: float = 0.0, rng: np.random.Generator | None = None) -> np.ndarray:
        """Epsilon-greedy action ``(act_dim,)`` float32 in [-1, 1] (paper II.E(2)).

        With probability ``epsilon`` an action drawn uniformly from [-1, 1]^act_dim, else the actor's
        action ``pi(s)`` (eval mode). Randomness comes from ``rng`` or, if ``None``, ``self.rng``: one
        ``random()`` draw per call, plus ``act_dim`` uniforms when exploring.
        """
        return epsilon_greedy(self, obs, epsilon, self.rng if rng is None else rng)

    @torch.inference_mode()
    def q_values(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """The online critic's ``Q(s, a)`` of one state ``(obs_dim,)`` and several actions ``(n, act_dim)``:
        ``(n,)`` float32 (the MP agent's critic-guided decision compares its candidates' actions with it)."""
        a = torch.from_numpy(np.ascontiguousarray(actions, dtype=np.float32).reshape(-1, self.act_dim))
        x = torch.from_numpy(np.ascontiguousarray(obs, dtype=np.float32).reshape(1, self.obs_dim)).expand(len(a), -1)
        return self.critic(self._scale(x), a).reshape(-1).numpy()

    # ------------------------------------------------------------------ learning
    @torch.no_grad()
    def target_action(self, next_obs: torch.Tensor) -> torch.Tensor:
        """``pi'(s')`` of raw ``(B, obs_dim)`` observations: the target actor, eval mode."""
        return self._target_policy(self._scale(next_obs))

    def _target_policy(self, scaled_obs: torch.Tensor) -> torch.Tensor:
        """The target actor on already scaled observations, with BatchNorm's running statistics (eval mode,
        bit-identical to ``actor_target.eval()(x)``, without walking the module tree on every update)."""
        return self.actor_target.forward_running_stats(scaled_obs)

    @torch.no_grad()
    def compute_targets(self, batch: Batch | TensorBatch) -> torch.Tensor:
        """Eq. 2 with SMDP duration: ``y = r + gamma**k * (1 - terminated) * Q'(s', pi'(s'))``, ``(B,)``."""
        b = as_tensors(batch)
        next_obs = self._scale(b.next_obs)
        q_next = self.critic_target(next_obs, self._target_policy(next_obs))
        discount = torch.pow(self.config.gamma, b.k.to(torch.float32))
        not_done = 1.0 - b.terminated.to(torch.float32)
        return b.reward + discount * not_done * q_next

    @torch.no_grad()
    def cloning_targets(self, batch: Batch | TensorBatch, teacher: DDPG, margin: float) -> CloningTargets | None:
        """Where ``teacher`` drives better than this actor, in this learner's critic: the states of ``batch``
        whose ``Q(s, pi_teacher(s))`` exceeds ``Q(s, pi(s))`` by more than ``margin``, with the teacher's
        greedy actions there, for :meth:`update_with_cloning`; ``None`` where no state qualifies."""
        b = as_tensors(batch)
        obs = self._scale(b.obs)
        teacher_action = teacher.actor.forward_running_stats(teacher._scale(b.obs))
        own_action = self.actor.forward_running_stats(obs)
        gain = self.critic(obs, teacher_action).reshape(-1) - self.critic(obs, own_action).reshape(-1)
        better = gain > margin
        if not bool(better.any()):
            return None
        return CloningTargets(obs, teacher_action, better)

    @torch.no_grad()
    def own_action_targets(self, batch: Batch | TensorBatch, margin: float = 0.0) -> CloningTargets | None:
        """The Q-filter of Nair et al. (ICRA 2018): the states of ``batch`` whose stored action this learner's
        critic rates above its actor's own, ``Q(s, a) > Q(s, pi(s)) + margin``, with those actions, for
        :meth:`update_with_cloning` (flat DDPG's demonstrations, ``hmp.baselines.demonstrations``); ``None``
        where no state qualifies."""
        b = as_tensors(batch)
        obs = self._scale(b.obs)
        action = b.action.to(torch.float32).reshape(-1, self.act_dim)
        gain = self.critic(obs, action).reshape(-1) - self.critic(obs, self.actor.forward_running_stats(obs)).reshape(-1)
        better = gain > margin
        if not bool(better.any()):
            return None
        return CloningTargets(obs, action, better)

    def update(self, batch: Batch | TensorBatch) -> dict[str, float]:
        """One gradient step on critic (eq. 3) and actor (eq. 4), then soft target updates (eq. 5):
        :meth:`update_reference`, through the lean path (:mod:`hmp.rl.lean`: the same numbers, bit for bit)
        where :attr:`lean` is set."""
        if self.lean:
            return self._update_lean(batch)
        return self.update_reference(batch)

    def _update_lean(self, batch: Batch | TensorBatch) -> dict[str, float]:
        """:meth:`update_reference` by :mod:`hmp.rl.lean`'s hand-written backward."""
        cfg = self.config
        b = as_tensors(batch)
        obs = self._scale(b.obs)
        act = b.action.to(torch.float32).reshape(-1, self.act_dim)
        y = self._lean_targets(b)
        critic_loss, q, grads = lean.critic_step_grads([self.critic], obs, act, y)
        lean.adam_step(self.critic_optimizer, grads)
        if not self.actor.training:  # the reference leaves the actor in train mode
            self.actor.train()
        actor_loss, grads = lean.actor_step_grads(self.actor, self.critic, obs, obs)
        lean.adam_step(self.actor_optimizer, grads)
        self._soft_critic(cfg.tau)
        self._soft_actor(cfg.tau)
        self.n_updates += 1
        return {"critic_loss": critic_loss.item(), "actor_loss": actor_loss.item(), "q_mean": q.mean().item()}

    @torch.no_grad()
    def _lean_targets(self, b: TensorBatch) -> torch.Tensor:
        """:meth:`compute_targets` with the target critic's functional forward (the same kernels)."""
        next_obs = self._scale(b.next_obs)
        q_next = lean.mlp_q(self.critic_target, next_obs, self._target_policy(next_obs))
        discount = torch.pow(self.config.gamma, b.k.to(torch.float32))
        not_done = 1.0 - b.terminated.to(torch.float32)
        return b.reward + discount * not_done * q_next

    def update_reference(self, batch: Batch | TensorBatch) -> dict[str, float]:
        """The pinned autograd reference of :meth:`update` (kept for the equality tests, ``hmp bench learn``
        and what the lean path does not cover).

        Returns ``critic_loss`` (MSE), ``actor_loss`` (``-mean Q(s, pi(s))``) and ``q_mean`` (``mean Q(s, a)``
        of the batch actions, before the step)."""
        return self._autograd_update(batch, None, 0.0)

    def update_with_cloning(self, batch: Batch | TensorBatch, cloning: CloningTargets | None,
                            cloning_weight: float) -> dict[str, float]:
        """:meth:`update` with a behaviour-cloning term in the actor's loss (the MP agent's ``cloning_margin``),
        by autograd; without ``cloning`` (``None``: :meth:`cloning_targets` found no state) it is :meth:`update`.

        ``cloning`` (from :meth:`cloning_targets`) adds the term as TD3+BC does (Fujimoto & Gu, NeurIPS 2021):
        ``-mean Q(s, pi(s)) + cloning_weight * mean|Q| * sum_better (pi(s_c) - a_c)^2 / B_c``. Scaling by the
        batch's ``mean |Q|`` (detached) keeps the balance whatever the scale of the rewards (``cloning_weight``
        0.4 is TD3+BC's alpha of 2.5), and dividing by all ``B_c`` states, not only the better ones, makes the
        pull fade as the actor catches up (fewer states qualify).

        Returns :meth:`update_reference`'s metrics and ``cloning_loss`` (the cloning term before its weight)
        and ``cloned_share`` (the better states' share of ``B_c``)."""
        if cloning is None:
            return self.update(batch)
        return self._autograd_update(batch, cloning, cloning_weight)

    def _autograd_update(self, batch: Batch | TensorBatch, cloning: CloningTargets | None,
                         cloning_weight: float) -> dict[str, float]:
        """:meth:`update_reference`, with :meth:`update_with_cloning`'s term where ``cloning`` is given."""
        cfg = self.config
        b = as_tensors(batch)
        obs = self._scale(b.obs)
        act = b.action.to(torch.float32).reshape(-1, self.act_dim)
        y = self.compute_targets(b)

        # Critic: minimise (y - Q(s, a))^2 (eq. 3).
        q = self.critic(obs, act)
        critic_loss = F.mse_loss(q, y)
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        if cfg.max_grad_norm is not None:
            nn.utils.clip_grad_norm_(self.critic.parameters(), cfg.max_grad_norm)
        self.critic_optimizer.step()

        # Actor: ascend Q(s, pi(s)) (eq. 4), with the cloning term where given.
        actor_loss, cloning_loss = self._actor_step(obs, self.critic, self._critic_params, obs, cloning, cloning_weight)

        self._soft_critic(cfg.tau)
        self._soft_actor(cfg.tau)
        self.n_updates += 1
        out = {
            "critic_loss": critic_loss.item(),
            "actor_loss": actor_loss.item(),
            "q_mean": q.detach().mean().item(),
        }
        if cloning is not None:
            out.update(cloning_loss=cloning_loss.item(), cloned_share=cloning.better.float().mean().item())
        return out

    def update_weighted(self, batch: Batch | TensorBatch, weights) -> tuple[dict[str, float], np.ndarray]:
        """:meth:`update_reference` with each row's squared TD error weighted (prioritized replay's importance
        weights ``(B,)``, :mod:`hmp.rl.prioritized`): critic loss ``mean_i w_i (y_i - Q(s_i, a_i))**2``, the
        actor's step unchanged. Returns the metrics and each row's ``|y - Q(s, a)|`` before the step (its new
        priority)."""
        b = as_tensors(batch)
        obs = self._scale(b.obs)
        act = b.action.to(torch.float32).reshape(-1, self.act_dim)
        y = self.compute_targets(b)
        q = self.critic(obs, act)
        td = y - q
        critic_loss = (torch.as_tensor(weights, dtype=torch.float32).reshape(-1) * td.pow(2)).mean()
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        if self.config.max_grad_norm is not None:
            nn.utils.clip_grad_norm_(self.critic.parameters(), self.config.max_grad_norm)
        self.critic_optimizer.step()
        actor_loss, _ = self._actor_step(obs, self.critic, self._critic_params, obs)
        self._soft_critic(self.config.tau)
        self._soft_actor(self.config.tau)
        self.n_updates += 1
        return ({"critic_loss": critic_loss.item(), "actor_loss": actor_loss.item(), "q_mean": q.detach().mean().item()},
                td.detach().abs().numpy())

    def _actor_step(self, obs: torch.Tensor, critic: nn.Module, critic_params: list, critic_obs: torch.Tensor,
                    cloning: CloningTargets | None = None, cloning_weight: float = 0.0
                    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """One policy-gradient step ascending ``critic(critic_obs, pi(obs))`` (plus :meth:`update_with_cloning`'s
        term); the critic is frozen for this pass (no weight grads). Returns the policy loss and the cloning
        term (``None`` without ``cloning``). With cloning the actor sees both sets of states in one pass
        (one set of BatchNorm statistics)."""
        self.actor.train()
        for p in critic_params:
            p.requires_grad_(False)
        try:
            if cloning is None:
                actor_loss, cloning_loss = -critic(critic_obs, self.actor(obs)).mean(), None
                loss = actor_loss
            else:
                both = self.actor(torch.cat([obs, cloning.obs]))
                q = critic(critic_obs, both[: len(obs)])
                actor_loss = -q.mean()
                gap = both[len(obs):][cloning.better] - cloning.action[cloning.better]
                cloning_loss = gap.pow(2).sum() / len(cloning.obs)
                loss = actor_loss + cloning_weight * q.detach().abs().mean() * cloning_loss
            self._actor_descent(loss)
        finally:
            for p in critic_params:
                p.requires_grad_(True)
        return actor_loss, cloning_loss

    def _actor_descent(self, loss: torch.Tensor) -> None:
        """One optimiser step of the actor down ``loss`` (gradient norm clipped where configured)."""
        self.actor_optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.config.max_grad_norm is not None:
            nn.utils.clip_grad_norm_(self.actor.parameters(), self.config.max_grad_norm)
        self.actor_optimizer.step()

    def update_actor_against(self, batch: Batch | TensorBatch, other: DDPG) -> dict[str, float]:
        """A policy step only (eq. 4), ascending ``other``'s critic instead of this learner's own, then the
        soft update of this actor's target. An experiment of the MP agent (``mp_critic="fallback"``): an
        MP's actor improves on the fallback's value of every step instead of a critic learned from the
        MP's own, narrow data. ``other``'s networks are not changed."""
        b = as_tensors(batch)
        if self.lean and type(other.critic) is Critic:
            if not self.actor.training:
                self.actor.train()
            actor_loss, grads = lean.actor_step_grads(self.actor, other.critic, self._scale(b.obs), other._scale(b.obs))
            lean.adam_step(self.actor_optimizer, grads)
        else:
            actor_loss, _ = self._actor_step(self._scale(b.obs), other.critic, other._critic_params,
                                             other._scale(b.obs))
        self._soft_actor(self.config.tau)
        self.n_updates += 1
        return {"actor_loss": actor_loss.item()}

    def fit_advantage_weighted(self, batch: Batch | TensorBatch, critic_owner: DDPG, beta: float,
                               max_weight: float) -> dict[str, float]:
        """One step of advantage-weighted regression (AWR, Peng et al. 2019) of this actor onto the batch's
        actions, then the soft update of this actor's target: an MP fitted to what worked in its memory
        (the MP agent's ``mp_fit="awr"``, issue 30 design 2).

        Loss ``mean_i w_i * ||pi(s_i) - a_i||^2`` with ``w_i = min(exp(A_i / (beta * sd_A)), max_weight)``,
        ``A_i = Q(s_i, a_i) - Q(s_i, pi_o(s_i))`` in ``critic_owner``'s critic against its own greedy action
        ``pi_o`` (running BatchNorm statistics), and ``sd_A`` the batch's standard deviation of ``A`` (floored
        at ``ADVANTAGE_SD_FLOOR``: the weights do not depend on the rewards' scale). ``critic_owner``'s
        networks are not changed. Returns ``awr_loss`` (before the step) and ``awr_mean_weight``.
        """
        b = as_tensors(batch)
        act = b.action.to(torch.float32).reshape(-1, self.act_dim)
        weight = critic_owner.advantage_weights(b.obs, act, beta, max_weight)
        self.actor.train()
        loss = (weight * (self.actor(self._scale(b.obs)) - act).pow(2).sum(dim=1)).mean()
        self._actor_descent(loss)
        self._soft_actor(self.config.tau)
        self.n_updates += 1
        return {"awr_loss": loss.item(), "awr_mean_weight": weight.mean().item()}

    @torch.no_grad()
    def advantage_weights(self, obs: torch.Tensor, action: torch.Tensor, beta: float, max_weight: float
                          ) -> torch.Tensor:
        """AWR's weights ``(B,)`` of raw states ``obs`` and actions ``action`` in this learner's critic:
        ``min(exp(A / (beta * sd_A)), max_weight)``, ``A = Q(s, a) - Q(s, pi(s))`` (:meth:`fit_advantage_weighted`).
        The exponent is capped at ``log(max_weight)`` before ``exp``, so no weight overflows."""
        x = self._scale(obs)
        advantage = (self.critic(x, action) - self.critic(x, self.actor.forward_running_stats(x))).reshape(-1)
        sd = advantage.std(correction=0).clamp_min(ADVANTAGE_SD_FLOOR)
        return torch.exp((advantage / (beta * sd)).clamp_max(float(np.log(max_weight))))

    def train_from(self, buffer: ReplayBuffer, n_updates: int = 1) -> dict[str, float] | None:
        """``n_updates`` updates on batches of ``config.batch_size`` sampled from ``buffer`` (its RNG),
        if it holds at least ``config.learning_starts`` rows; returns the last metrics or ``None``."""
        return updates_from(self, buffer, n_updates)

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """Everything needed to resume: networks, targets, optimiser states, counters, RNG, scaler.

        Values are tensors, plain Python containers and numbers: ``torch.save`` / ``torch.load``
        (``weights_only=True``) round-trip it.
        """
        return {
            "obs_dim": self.obs_dim,
            "act_dim": self.act_dim,
            "config": asdict(self.config),
            "actor": self.actor.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic": self.critic.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_optimizer": self.actor_optimizer.state_dict(),
            "critic_optimizer": self.critic_optimizer.state_dict(),
            "n_updates": self.n_updates,
            "rng_state": _np_rng_state(self.rng),
            "scaler": None if self.scaler is None else {
                "low": torch.from_numpy(self.scaler.low.copy()),
                "high": torch.from_numpy(self.scaler.high.copy()),
            },
        }

    def load_state_dict(self, d: dict) -> None:
        """Restore :meth:`state_dict` into a learner built with the same sizes and config."""
        if (int(d["obs_dim"]), int(d["act_dim"])) != (self.obs_dim, self.act_dim):
            raise ValueError(
                f"DDPG.load_state_dict: saved dims {(d['obs_dim'], d['act_dim'])} != "
                f"{(self.obs_dim, self.act_dim)}"
            )
        self.actor.load_state_dict(d["actor"])
        self.actor_target.load_state_dict(d["actor_target"])
        self.critic.load_state_dict(d["critic"])
        self.critic_target.load_state_dict(d["critic_target"])
        self.actor_optimizer.load_state_dict(d["actor_optimizer"])
        self.critic_optimizer.load_state_dict(d["critic_optimizer"])
        self.n_updates = int(d["n_updates"])
        self.rng.bit_generator.state = d["rng_state"]
        sc = d.get("scaler")
        self.scaler = None if sc is None else BoxScaler(np.asarray(sc["low"]), np.asarray(sc["high"]))

    def clone(self, seed: int | None = None) -> DDPG:
        """Deep copy (networks, targets, optimiser states, scaler). With ``seed`` the copy gets a fresh
        exploration RNG; otherwise it continues an identical copy of this one's RNG stream."""
        other = copy.deepcopy(self)
        if seed is not None:
            other.seed = int(seed)
            other.rng = np.random.default_rng(seed)
        return other

    def __repr__(self) -> str:
        return f"DDPG(obs_dim={self.obs_dim}, act_dim={self.act_dim}, n_updates={self.n_updates})"
