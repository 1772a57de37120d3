"""Double DQN over options (paper II.E, eqs. 6-8; van Hasselt et al., 2016), the decision layer.

SMDP transitions: an option ``o`` chosen in ``s`` runs ``k`` env steps and ends in ``s'``; the buffer
stores ``r = sum_{i<k} gamma**i r_i`` (the caller sums), ``k`` and the mask of options available in
``s'``. The target (eqs. 7, 8 with the SMDP discount of eq. 6)::

    o* = argmax_{o' available in s'} Q_online(s', o')
    y  = r + gamma**k * (1 - terminated) * Q_target(s', o*)

Unavailable options get ``-inf`` before the argmax. A row whose mask has no True entry (e.g. a
terminal ``s'``) falls back to all options (its bootstrap is zeroed anyway when terminated).

Loss: MSE by default (eq. 8, read as the squared error of eq. 3; with Adam the scale of the gradient
matters little); ``loss="huber"`` gives the smooth-L1 loss of Mnih et al. Target network: soft update
with ``tau`` after every gradient step ("a soft update rule, similar to DDPG, is also used").

Growing (a new motion primitive was added): :meth:`DDQN.grow` adds output nodes to the online and the
target network, keeping every old weight exactly; the new rows start equal in both networks.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from hmp.rl.buffer import Batch, ReplayBuffer, TensorBatch, as_tensors, updates_from
from hmp.rl.ddpg import make_adam, seeded_init, soft_update
from hmp.rl.networks import QNetwork
from hmp.rl.torch_scaling import BoxScaler, make_scaler

__all__ = ["DDQNConfig", "DDQN"]


@dataclass(frozen=True)
class DDQNConfig:
    """DDQN hyperparameters. Defaults: paper Table I where it has a value, else as noted."""

    hidden: tuple[int, ...] = (256, 128)  # Table I: 2 hidden layers, 256 and 128
    lr: float = 1e-4  # Table I, Adam
    batch_size: int = 64  # Table I
    gamma: float = 0.99  # Table I, per env step (an option of k steps discounts by gamma**k)
    tau: float = 1e-3  # Table I, soft target update after every gradient step
    buffer_size: int = 100_000  # not in the paper; decision transitions (one per option run)
    learning_starts: int = 128  # not in the paper; decisions stored before the first update
    loss: Literal["mse", "huber"] = "mse"  # not in the paper (eq. 8 lacks the square); see module doc
    huber_delta: float = 1.0  # used only with loss="huber"
    max_grad_norm: float | None = None  # not in the paper; clip the gradient norm if set


class DDQN:
    """Double DQN with a growable output layer and action masks.

    Args:
        obs_dim: observation size.
        n_actions: initial number of options (>= 1).
        config: hyperparameters.
        obs_low, obs_high: observation bounds for the :class:`BoxScaler`; both ``None`` = no scaling.
        seed: seeds network init (without touching torch's global RNG), later growth, and exploration.

    Attributes: ``q_net`` (online), ``q_target``, ``optimizer`` (Adam), ``scaler``, ``rng``,
    ``n_updates``.
    """

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        config: DDQNConfig = DDQNConfig(),
        obs_low: np.ndarray | None = None,
        obs_high: np.ndarray | None = None,
        seed: int = 0,
    ) -> None:
        if config.loss not in ("mse", "huber"):
            raise ValueError(f"DDQNConfig.loss must be 'mse' or 'huber', got {config.loss!r}")
        self.obs_dim = int(obs_dim)
        self.config = config
        self.seed = int(seed)
        self.scaler = make_scaler(self.obs_dim, obs_low, obs_high)
        self._build(int(n_actions))
        self.rng = np.random.default_rng(self.seed)
        self.n_updates = 0

    def _build(self, n_actions: int) -> None:
        with seeded_init(self._init_seed(0)):
            self.q_net = QNetwork(self.obs_dim, n_actions, self.config.hidden)
        self.q_target = QNetwork(self.obs_dim, n_actions, self.config.hidden)
        self.q_target.load_state_dict(self.q_net.state_dict())
        self.q_target.requires_grad_(False)
        self.optimizer = make_adam(self.q_net.parameters(), self.config.lr)

    def _init_seed(self, n_before: int) -> int:
        """Torch seed for building (``n_before=0``) or for growing from ``n_before`` actions."""
        return int(np.random.SeedSequence([self.seed, n_before]).generate_state(1)[0])

    @property
    def n_actions(self) -> int:
        return self.q_net.n_actions

    def _scale(self, obs: torch.Tensor) -> torch.Tensor:
        return obs if self.scaler is None else self.scaler.torch(obs)

    def make_buffer(self, seed: int | None = None) -> ReplayBuffer:
        """A discrete :class:`ReplayBuffer` of ``config.buffer_size`` rows with ``n_actions``-wide masks."""
        return ReplayBuffer(self.config.buffer_size, self.obs_dim, 1, discrete=True,
                            mask_dim=self.n_actions, seed=seed)

    # ------------------------------------------------------------------ acting
    @torch.no_grad()
    def q_values_batch(self, obs: np.ndarray) -> np.ndarray:
        """``(B, obs_dim) -> (B, n_actions)`` float32 online Q values."""
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32).reshape(-1, self.obs_dim))
        return self.q_net(self._scale(x)).numpy()

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        """``(obs_dim,) -> (n_actions,)`` float32 online Q values."""
        return self.q_values_batch(obs)[0]

    def _check_mask(self, mask: np.ndarray | None) -> np.ndarray | None:
        if mask is None:
            return None
        mask = np.asarray(mask, dtype=bool).reshape(-1)
        if mask.shape != (self.n_actions,):
            raise ValueError(f"mask has shape {mask.shape}, expected ({self.n_actions},)")
        if not mask.any():
            raise ValueError("mask has no available action")
        return mask

    def act(
        self,
        obs: np.ndarray,
        mask: np.ndarray | None = None,
        epsilon: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> int:
        """Epsilon-greedy option index among the available ones (paper II.E(2)).

        With probability ``epsilon`` an available option drawn uniformly, else
        ``argmax_{o available} Q(s, o)`` (ties: lowest index). ``mask=None``: all available.

        Raises:
            ValueError: if ``mask`` has the wrong shape or no True entry.
        """
        mask = self._check_mask(mask)
        rng = self.rng if rng is None else rng
        if epsilon > 0.0 and rng.random() < epsilon:
            choices = np.arange(self.n_actions) if mask is None else np.flatnonzero(mask)
            return int(choices[rng.integers(len(choices))])
        q = self.q_values(obs)
        if mask is not None:
            q = np.where(mask, q, -np.inf)
        return int(np.argmax(q))

    # ------------------------------------------------------------------ learning
    @torch.no_grad()
    def compute_targets(self, batch: Batch | TensorBatch) -> torch.Tensor:
        """Double-DQN SMDP target ``(B,)`` (module docstring; eqs. 7, 8)."""
        b = as_tensors(batch)
        next_obs = self._scale(b.next_obs)
        q_online = self.q_net(next_obs)
        if b.next_mask is not None:
            mask = b.next_mask
            if mask.shape[1] != self.n_actions:
                raise ValueError(
                    f"batch next_mask has {mask.shape[1]} columns, DDQN has {self.n_actions} actions "
                    "(call ReplayBuffer.grow_mask after DDQN.grow)"
                )
            mask = mask | ~mask.any(dim=1, keepdim=True)  # empty mask -> all available
            q_online = q_online.masked_fill(~mask, float("-inf"))
        best = q_online.argmax(dim=1, keepdim=True)
        q_next = self.q_target(next_obs).gather(1, best).squeeze(1)
        discount = torch.pow(self.config.gamma, b.k.to(torch.float32))
        not_done = 1.0 - b.terminated.to(torch.float32)
        return b.reward + discount * not_done * q_next

    def update(self, batch: Batch | TensorBatch) -> dict[str, float]:
        """One gradient step on ``loss(Q(s, o), y)`` then a soft target update with ``tau``.

        Returns ``loss``, ``q_mean`` (mean ``Q(s, o)`` of the batch options, before the step) and
        ``target_mean``.
        """
        cfg = self.config
        b = as_tensors(batch)
        y = self.compute_targets(b)
        action = b.action.reshape(-1, 1).to(torch.int64)
        q = self.q_net(self._scale(b.obs)).gather(1, action).squeeze(1)
        if cfg.loss == "huber":
            loss = F.smooth_l1_loss(q, y, beta=cfg.huber_delta)
        else:
            loss = F.mse_loss(q, y)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if cfg.max_grad_norm is not None:
            nn.utils.clip_grad_norm_(self.q_net.parameters(), cfg.max_grad_norm)
        self.optimizer.step()
        soft_update(self.q_target, self.q_net, cfg.tau)
        self.n_updates += 1
        return {"loss": loss.item(), "q_mean": q.detach().mean().item(), "target_mean": y.mean().item()}

    def train_from(self, buffer: ReplayBuffer, n_updates: int = 1) -> dict[str, float] | None:
        """``n_updates`` updates on batches of ``config.batch_size`` from ``buffer`` once it holds
        ``config.learning_starts`` rows; returns the last metrics or ``None``."""
        return updates_from(self, buffer, n_updates)

    # ------------------------------------------------------------------ growing
    def grow(self, n_new: int = 1, *, copy_from: int | None = None) -> int:
        """Add ``n_new`` options to the online and the target network; return the first new index.

        Old rows of both heads are kept bit for bit, so the Q values of old options do not change.
        The new rows are drawn once (PyTorch's default ``nn.Linear`` init, seeded from ``seed`` and the
        old number of actions, or a copy of row ``copy_from``) and written to both networks, so the new
        option starts with online == target.

        The optimiser is rebuilt over the new parameters. Adam state is carried over: hidden layers
        keep their moments and step count; the head keeps the old rows' first and second moments,
        and the new rows start with zero moments (under the head's existing step count, so their
        first steps are a few times ``lr`` before the averages fill; with ``lr = 1e-4`` this is small).
        """
        n_old = self.n_actions
        with seeded_init(self._init_seed(n_old)):
            self.q_net.grow(n_new, copy_from=copy_from)
            self.q_target.grow(n_new)  # new rows overwritten below
        with torch.no_grad():
            self.q_target.head.weight[n_old:].copy_(self.q_net.head.weight[n_old:])
            self.q_target.head.bias[n_old:].copy_(self.q_net.head.bias[n_old:])
        self.q_target.requires_grad_(False)

        old_state = self.optimizer.state_dict()
        self.optimizer = make_adam(self.q_net.parameters(), self.config.lr)
        n_params = len(list(self.q_net.parameters()))
        head_ids = {n_params - 2, n_params - 1}  # head.weight, head.bias come last
        for pid, st in old_state["state"].items():
            if pid in head_ids:
                for key, val in list(st.items()):
                    if isinstance(val, torch.Tensor) and val.dim() >= 1:
                        pad = torch.zeros((n_new, *val.shape[1:]), dtype=val.dtype)
                        st[key] = torch.cat((val, pad), dim=0)
        self.optimizer.load_state_dict(old_state)
        return n_old

    def add_action(self, *, copy_from: int | None = None) -> int:
        """``grow(1)``; returns the new option's index."""
        return self.grow(1, copy_from=copy_from)

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """Networks, optimiser, counters, RNG, scaler and ``n_actions`` (``torch.save``-able)."""
        return {
            "obs_dim": self.obs_dim,
            "n_actions": self.n_actions,
            "config": asdict(self.config),
            "q_net": self.q_net.state_dict(),
            "q_target": self.q_target.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "n_updates": self.n_updates,
            "rng_state": self.rng.bit_generator.state,
            "scaler": None if self.scaler is None else {
                "low": torch.from_numpy(self.scaler.low.copy()),
                "high": torch.from_numpy(self.scaler.high.copy()),
            },
        }

    def load_state_dict(self, d: dict) -> None:
        """Restore :meth:`state_dict`; the networks are rebuilt to the saved ``n_actions`` first."""
        if int(d["obs_dim"]) != self.obs_dim:
            raise ValueError(f"DDQN.load_state_dict: saved obs_dim {d['obs_dim']} != {self.obs_dim}")
        n_actions = int(d["n_actions"])
        if n_actions != self.n_actions:
            self._build(n_actions)
        self.q_net.load_state_dict(d["q_net"])
        self.q_target.load_state_dict(d["q_target"])
        self.optimizer.load_state_dict(d["optimizer"])
        self.n_updates = int(d["n_updates"])
        self.rng.bit_generator.state = d["rng_state"]
        sc = d.get("scaler")
        self.scaler = None if sc is None else BoxScaler(np.asarray(sc["low"]), np.asarray(sc["high"]))

    def __repr__(self) -> str:
        return f"DDQN(obs_dim={self.obs_dim}, n_actions={self.n_actions}, n_updates={self.n_updates})"
