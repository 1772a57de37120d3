"""Prioritized experience replay, proportional variant (Schaul et al., ICLR 2016): issue 41's data lever.

A row ``i`` is drawn with probability ``P(i) = p_i / sum_j p_j``, ``p_i = (|delta_i| + eps)**alpha``, where
``delta_i`` is its last TD error; a new row gets the largest priority seen so far, so it is replayed at
least once. The bias this brings is corrected by importance weights ``w_i = (N * P(i))**-beta``, divided
by the batch's largest (as in Dopamine and most implementations; Schaul et al. divide by the buffer's),
with ``beta`` annealed from ``beta_start`` to 1 (:class:`PrioritizedConfig`).

The priorities live in a sum tree (:class:`SumTree`): a complete binary tree over the capacity, each node
the sum of its children, so drawing a row and changing a priority cost ``log2(capacity)`` steps. Both are
vectorised over the batch. Draws are stratified: one uniform in each of ``B`` equal slices of the total.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hmp.rl.buffer import Batch, ReplayBuffer

__all__ = ["PrioritizedConfig", "PrioritizedReplayBuffer", "SumTree"]


@dataclass(frozen=True)
class PrioritizedConfig:
    """``enabled: false`` (the default) is uniform replay, Table I's DDPG. Schaul et al.'s proportional
    settings otherwise."""

    enabled: bool = False
    alpha: float = 0.6  # Schaul et al., proportional: how much the TD error shapes the draw (0: uniform)
    beta_start: float = 0.4  # Schaul et al.: importance-weight exponent at the first update ...
    beta_updates: int = 100_000  # ... reaching 1 after this many updates (hmp's: about 400k env steps at 0.25)
    eps: float = 1e-6  # keeps a row with zero TD error drawable

    def __post_init__(self) -> None:
        if not 0.0 <= self.alpha <= 1.0 or not 0.0 <= self.beta_start <= 1.0:
            raise ValueError("PrioritizedConfig.alpha and beta_start must be in [0, 1]")
        if self.beta_updates < 1 or self.eps <= 0:
            raise ValueError("PrioritizedConfig.beta_updates must be >= 1 and eps > 0")

    def beta(self, n_updates: int) -> float:
        """``beta_start`` at update 0, linear to 1 at ``beta_updates``, 1 afterwards."""
        return float(min(1.0, self.beta_start + (1.0 - self.beta_start) * n_updates / self.beta_updates))


class SumTree:
    """Sums over ``capacity`` non-negative leaves; ``find`` maps values in ``[0, total)`` to leaves."""

    def __init__(self, capacity: int) -> None:
        self.size = 1 << max(int(capacity) - 1, 0).bit_length()  # leaves, a power of two >= capacity
        self.tree = np.zeros(2 * self.size, np.float64)  # node 1 is the root; leaf i is node size + i

    @property
    def total(self) -> float:
        return float(self.tree[1])

    def leaves(self) -> np.ndarray:
        return self.tree[self.size:]

    def set(self, idx: np.ndarray, values: np.ndarray) -> None:
        node = np.asarray(idx, np.int64) + self.size
        if node.size == 0:
            return
        self.tree[node] = values
        node = np.unique(node // 2)
        while node[0] >= 1:
            self.tree[node] = self.tree[2 * node] + self.tree[2 * node + 1]
            node = np.unique(node // 2)

    def find(self, values: np.ndarray) -> np.ndarray:
        """The leaf whose prefix-sum interval holds each value."""
        node = np.ones(len(values), np.int64)
        v = np.asarray(values, np.float64).copy()
        while node[0] < self.size:
            left = 2 * node
            go_right = v >= self.tree[left]
            v = np.where(go_right, v - self.tree[left], v)
            node = np.where(go_right, left + 1, left)
        return node - self.size


class PrioritizedReplayBuffer(ReplayBuffer):
    """A :class:`ReplayBuffer` whose :meth:`sample_prioritized` draws by priority; :meth:`sample` stays uniform."""

    def __init__(self, capacity: int, obs_dim: int, action_dim: int = 1, config: PrioritizedConfig = PrioritizedConfig(),
                 seed: int | None = None) -> None:
        super().__init__(capacity, obs_dim, action_dim, seed=seed)
        self.config = config
        self.tree = SumTree(self.capacity)
        self.max_priority = 1.0

    def add(self, obs, action, reward, next_obs, terminated, k: int = 1, next_mask=None) -> None:
        i = self.pos
        super().add(obs, action, reward, next_obs, terminated, k, next_mask)
        self.tree.set(np.array([i]), np.array([self.max_priority ** self.config.alpha]))

    def add_batch(self, *args, **kw) -> None:
        raise NotImplementedError("PrioritizedReplayBuffer: add rows one at a time (add)")

    def sample_prioritized(self, batch_size: int, beta: float) -> tuple[Batch, np.ndarray, np.ndarray]:
        """``batch_size`` rows drawn by priority (stratified), their indices and importance weights ``(B,)``
        float32 (the batch's largest is 1)."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty PrioritizedReplayBuffer")
        total = self.tree.total
        edges = total * (np.arange(batch_size) + self.rng.random(batch_size)) / batch_size
        idx = np.minimum(self.tree.find(np.minimum(edges, np.nextafter(total, 0))), self.size - 1)
        prob = self.tree.leaves()[idx] / total
        w = (self.size * prob) ** -beta
        return self._get(idx), idx, (w / w.max()).astype(np.float32)

    def update_priorities(self, idx: np.ndarray, td_abs: np.ndarray) -> None:
        """New priorities ``(|delta| + eps)**alpha`` for rows ``idx`` (their last TD errors)."""
        p = np.abs(np.asarray(td_abs, np.float64)) + self.config.eps
        self.max_priority = max(self.max_priority, float(p.max()))
        self.tree.set(idx, p ** self.config.alpha)

    def state_dict(self) -> dict:
        d = super().state_dict()
        d.update(per_priorities=self.tree.leaves()[: self.size].copy(), per_max_priority=self.max_priority)
        return d

    def load_state_dict(self, d) -> None:
        super().load_state_dict(d)
        self.tree = SumTree(self.capacity)
        self.tree.set(np.arange(self.size), np.asarray(d["per_priorities"], np.float64))
        self.max_priority = float(np.asarray(d["per_max_priority"]).item())

