"""Typed NumPy ring-buffer replay memory (in the style of Stable-Baselines3's ``ReplayBuffer``).

One buffer serves both layers:

* intra-option DDPG (MDP): continuous actions ``(action_dim,)`` float32, ``k = 1``;
* decision-layer DDQN (SMDP): discrete option index (int64), ``reward`` = the discounted reward summed
  over the option's ``k`` steps, ``k`` = the option's duration in environment steps (the target
  discounts by ``gamma**k``, eqs. 6-8), and ``next_mask`` = which options are available in ``s'``.

``terminated`` is the gymnasium ``terminated`` flag (collision or goal): no bootstrap. A time-out
(``truncated``) must be stored with ``terminated=False`` so the target still bootstraps.

Storage per row: ``obs``/``next_obs`` float32 ``(obs_dim,)``; ``action`` float32 ``(action_dim,)`` or
int64 scalar (discrete); ``reward`` float32; ``terminated`` bool; ``k`` int32; ``next_mask`` bool
``(mask_dim,)`` when ``mask_dim > 0``.
"""

from __future__ import annotations

import json
from typing import NamedTuple

import numpy as np
import torch

__all__ = ["Batch", "TensorBatch", "ReplayBuffer", "as_tensors", "concat_batches", "updates_from"]


class Batch(NamedTuple):
    """A sampled batch of ``B`` transitions, NumPy arrays (see the module docstring for dtypes)."""

    obs: np.ndarray  # (B, obs_dim) float32
    action: np.ndarray  # (B, action_dim) float32, or (B,) int64 when discrete
    reward: np.ndarray  # (B,) float32
    next_obs: np.ndarray  # (B, obs_dim) float32
    terminated: np.ndarray  # (B,) bool
    k: np.ndarray  # (B,) int32, SMDP duration in env steps (1 for an MDP transition)
    next_mask: np.ndarray | None  # (B, mask_dim) bool, or None (= every action available at s')


class TensorBatch(NamedTuple):
    """:class:`Batch` as torch tensors (same dtypes; shares memory with the NumPy arrays)."""

    obs: torch.Tensor
    action: torch.Tensor
    reward: torch.Tensor
    next_obs: torch.Tensor
    terminated: torch.Tensor
    k: torch.Tensor
    next_mask: torch.Tensor | None


def as_tensors(batch: Batch | TensorBatch) -> TensorBatch:
    """One ``torch.from_numpy`` per array (no copy); a :class:`TensorBatch` is returned as is."""
    if isinstance(batch, TensorBatch):
        return batch

    def conv(x):
        if x is None or isinstance(x, torch.Tensor):
            return x
        return torch.from_numpy(np.ascontiguousarray(x))

    return TensorBatch(*(conv(x) for x in batch))


def concat_batches(first: Batch, second: Batch) -> Batch:
    """The rows of ``first`` then ``second`` as one :class:`Batch` (both with or both without masks)."""
    return Batch(*(None if x is None else np.concatenate([x, y]) for x, y in zip(first, second)))


class ReplayBuffer:
    """Fixed-capacity FIFO replay memory; the oldest rows are overwritten once full.

    Args:
        capacity: maximum number of transitions.
        obs_dim: observation size.
        action_dim: continuous action size (ignored, must be 1, when ``discrete``).
        discrete: store integer actions (DDQN option index) as int64 ``(B,)``.
        mask_dim: width of ``next_mask`` (number of options); 0 = no masks stored.
        seed: seed of the buffer's own ``np.random.Generator`` used by :meth:`sample` when no ``rng``
            is passed.
    """

    def __init__(
        self,
        capacity: int,
        obs_dim: int,
        action_dim: int = 1,
        discrete: bool = False,
        mask_dim: int = 0,
        seed: int | None = None,
    ) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        if discrete and action_dim != 1:
            raise ValueError("a discrete buffer stores one integer action: action_dim must be 1")
        if mask_dim < 0:
            raise ValueError(f"mask_dim must be >= 0, got {mask_dim}")
        self.capacity = int(capacity)
        self.obs_dim = int(obs_dim)
        self.action_dim = int(action_dim)
        self.discrete = bool(discrete)
        self.mask_dim = int(mask_dim)
        self.rng = np.random.default_rng(seed)

        self.obs = np.zeros((self.capacity, self.obs_dim), dtype=np.float32)
        self.next_obs = np.zeros((self.capacity, self.obs_dim), dtype=np.float32)
        if self.discrete:
            self.action = np.zeros((self.capacity,), dtype=np.int64)
        else:
            self.action = np.zeros((self.capacity, self.action_dim), dtype=np.float32)
        self.reward = np.zeros((self.capacity,), dtype=np.float32)
        self.terminated = np.zeros((self.capacity,), dtype=bool)
        self.k = np.ones((self.capacity,), dtype=np.int32)
        self.next_mask = np.zeros((self.capacity, self.mask_dim), dtype=bool) if self.mask_dim else None

        self.pos = 0  # next row to write
        self.size = 0  # rows filled

    # ------------------------------------------------------------------ size
    def __len__(self) -> int:
        return self.size

    @property
    def full(self) -> bool:
        return self.size == self.capacity

    # ------------------------------------------------------------------ writing
    def add(
        self,
        obs: np.ndarray,
        action,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
        k: int = 1,
        next_mask: np.ndarray | None = None,
    ) -> None:
        """Store one transition. ``next_mask=None`` with ``mask_dim > 0`` stores an all-True mask."""
        i = self.pos
        self.obs[i] = obs
        self.next_obs[i] = next_obs
        self.action[i] = action
        self.reward[i] = reward
        self.terminated[i] = terminated
        self.k[i] = k
        if self.next_mask is not None:
            self.next_mask[i] = True if next_mask is None else self._check_mask(next_mask, 1)
        elif next_mask is not None:
            raise ValueError("next_mask given but the buffer was built with mask_dim=0")
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def add_batch(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        next_obs: np.ndarray,
        terminated: np.ndarray,
        k: np.ndarray | int = 1,
        next_mask: np.ndarray | None = None,
    ) -> None:
        """Store ``n`` transitions (leading dim ``n`` on every array; ``k`` may be a scalar).

        Vectorised: at most two slice writes per array (wrap-around). With ``n > capacity`` only the
        last ``capacity`` rows are kept, exactly as ``n`` calls to :meth:`add` would.
        """
        obs = np.asarray(obs, dtype=np.float32).reshape(-1, self.obs_dim)
        n = obs.shape[0]
        if n == 0:
            return
        cols = {
            "obs": obs,
            "next_obs": np.asarray(next_obs, dtype=np.float32).reshape(n, self.obs_dim),
            "action": (
                np.asarray(action, dtype=np.int64).reshape(n)
                if self.discrete
                else np.asarray(action, dtype=np.float32).reshape(n, self.action_dim)
            ),
            "reward": np.asarray(reward, dtype=np.float32).reshape(n),
            "terminated": np.asarray(terminated, dtype=bool).reshape(n),
            "k": np.broadcast_to(np.asarray(k, dtype=np.int32), (n,)),
        }
        if self.next_mask is not None:
            cols["next_mask"] = (
                np.ones((n, self.mask_dim), dtype=bool) if next_mask is None else self._check_mask(next_mask, n)
            )
        elif next_mask is not None:
            raise ValueError("next_mask given but the buffer was built with mask_dim=0")

        if n > self.capacity:  # only the newest `capacity` rows survive
            skip = n - self.capacity
            cols = {key: v[skip:] for key, v in cols.items()}
            self.pos = (self.pos + skip) % self.capacity
            n = self.capacity
        first = min(n, self.capacity - self.pos)  # rows before the wrap
        for key, v in cols.items():
            dst = getattr(self, key)
            dst[self.pos : self.pos + first] = v[:first]
            if first < n:
                dst[: n - first] = v[first:]
        self.pos = (self.pos + n) % self.capacity
        self.size = min(self.size + n, self.capacity)

    def _check_mask(self, mask: np.ndarray, n: int) -> np.ndarray:
        mask = np.asarray(mask, dtype=bool)
        expect = (self.mask_dim,) if n == 1 and mask.ndim == 1 else (n, self.mask_dim)
        if mask.shape != expect:
            raise ValueError(f"next_mask has shape {mask.shape}, expected {expect} (call grow_mask?)")
        return mask

    # ------------------------------------------------------------------ reading
    def sample(self, batch_size: int, rng: np.random.Generator | None = None) -> Batch:
        """``batch_size`` rows drawn uniformly with replacement from the stored rows (copies)."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty ReplayBuffer")
        return self._get((rng or self.rng).integers(0, self.size, size=batch_size))

    def _get(self, idx: np.ndarray) -> Batch:
        return Batch(
            obs=self.obs[idx],
            action=self.action[idx],
            reward=self.reward[idx],
            next_obs=self.next_obs[idx],
            terminated=self.terminated[idx],
            k=self.k[idx],
            next_mask=None if self.next_mask is None else self.next_mask[idx],
        )

    def ordered(self) -> Batch:
        """Every stored row, oldest first (copies; for inspection and tests)."""
        start = self.pos if self.full else 0
        return self._get((start + np.arange(self.size)) % self.capacity)

    # ------------------------------------------------------------------ options
    def grow_mask(self, new_dim: int) -> None:
        """Widen ``next_mask`` to ``new_dim`` columns (the DDQN gained options).

        Old columns are kept; the new columns are False in every stored row: the new option did not
        exist when those transitions were recorded. Requires a buffer built with ``mask_dim > 0``.
        """
        if self.next_mask is None:
            raise ValueError("buffer was built with mask_dim=0: no masks to grow")
        if new_dim < self.mask_dim:
            raise ValueError(f"new_dim={new_dim} < mask_dim={self.mask_dim}")
        grown = np.zeros((self.capacity, new_dim), dtype=bool)
        grown[:, : self.mask_dim] = self.next_mask
        self.next_mask = grown
        self.mask_dim = int(new_dim)

    # ------------------------------------------------------------------ checkpoints
    _ARRAYS = ("obs", "action", "reward", "next_obs", "terminated", "k")

    def state_dict(self) -> dict:
        """Plain dict of NumPy arrays and ints (``np.savez(path, **buf.state_dict())`` works).

        Only the filled rows ``[0, size)`` are stored; the sampling RNG state is kept (as JSON) so a
        resumed run samples the same batches.
        """
        d: dict = {key: getattr(self, key)[: self.size].copy() for key in self._ARRAYS}
        if self.next_mask is not None:
            d["next_mask"] = self.next_mask[: self.size].copy()
        d.update(
            capacity=self.capacity,
            obs_dim=self.obs_dim,
            action_dim=self.action_dim,
            discrete=self.discrete,
            mask_dim=self.mask_dim,
            pos=self.pos,
            size=self.size,
            rng_state=json.dumps(self.rng.bit_generator.state),
        )
        return d

    def load_state_dict(self, d) -> None:
        """Restore from :meth:`state_dict` (a dict or an ``np.load`` result).

        ``capacity``, ``obs_dim``, ``action_dim`` and ``discrete`` must match; ``mask_dim`` is taken
        from ``d``.
        """
        for key in ("capacity", "obs_dim", "action_dim", "discrete"):
            saved = type(getattr(self, key))(np.asarray(d[key]).item())
            if saved != getattr(self, key):
                raise ValueError(f"ReplayBuffer.load_state_dict: {key}={saved} != {getattr(self, key)}")
        size = int(np.asarray(d["size"]).item())
        for key in self._ARRAYS:
            arr = getattr(self, key)
            arr[:] = 0 if key != "k" else 1
            arr[:size] = np.asarray(d[key])
        mask_dim = int(np.asarray(d["mask_dim"]).item())
        self.mask_dim = mask_dim
        if mask_dim:
            self.next_mask = np.zeros((self.capacity, mask_dim), dtype=bool)
            self.next_mask[:size] = np.asarray(d["next_mask"])
        else:
            self.next_mask = None
        self.size = size
        self.pos = int(np.asarray(d["pos"]).item())
        if "rng_state" in d:
            self.rng.bit_generator.state = json.loads(str(np.asarray(d["rng_state"]).item()))

    def __repr__(self) -> str:
        kind = "discrete" if self.discrete else f"action_dim={self.action_dim}"
        return (
            f"ReplayBuffer({self.size}/{self.capacity}, obs_dim={self.obs_dim}, {kind}, "
            f"mask_dim={self.mask_dim})"
        )


def updates_from(learner, buffer: ReplayBuffer, n_updates: int = 1) -> dict[str, float] | None:
    """``n_updates`` calls of ``learner.update`` on batches of ``learner.config.batch_size`` sampled from
    ``buffer`` (its RNG), once it holds ``learner.config.learning_starts`` rows (at least one); the last
    update's metrics, or ``None`` when it made none. Every learner's ``train_from``."""
    if len(buffer) < max(learner.config.learning_starts, 1):
        return None
    metrics = None
    for _ in range(n_updates):
        metrics = learner.update(buffer.sample(learner.config.batch_size))
    return metrics
