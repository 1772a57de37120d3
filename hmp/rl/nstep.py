"""n-step returns for the flat learners (issue 41's credit lever; Sutton & Barto 2018, sec. 7.1; Rainbow,
Hessel et al. 2018; D4PG, Barth-Maron et al. 2018).

:class:`NStepWriter` stands between an agent's loop and its :class:`~hmp.rl.buffer.ReplayBuffer`. It holds
the last ``n`` steps of the running episode and stores, for each step ``t``, one row

    ``(s_t, a_t, sum_{i<m} gamma**i * r_{t+i}, s_{t+m}, terminated, k=m)``

with ``m = n``, or fewer where the episode ends first (collision or goal: ``terminated``; a time-out:
``truncated``, which still bootstraps). The learners' target already discounts by ``gamma**k``
(:meth:`hmp.rl.ddpg.DDPG.compute_targets`, the SMDP form of eq. 2), so the target becomes the n-step
one with no change in the learner. As in Rainbow and D4PG there is no off-policy correction: the ``n``
rewards are those of the behaviour policy.

With ``n = 1`` every step goes straight to the buffer, as before (the default: the paper's one-step DDPG).

The pending steps are part of a checkpoint (:meth:`state_dict`), so a run resumed mid-episode stores the
same rows; hmp's runner checkpoints at episode ends, where nothing is pending.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from hmp.rl.buffer import ReplayBuffer

__all__ = ["NStepWriter"]


class NStepWriter:
    """``add`` one env step at a time; the rows reach ``buffer`` ``n - 1`` steps late, and all of them at the
    episode's end.

    Args:
        buffer: where the rows go.
        n: steps per return (``>= 1``).
        gamma: the learner's discount per env step (the target's ``gamma``).
    """

    def __init__(self, buffer: ReplayBuffer, n: int, gamma: float) -> None:
        if int(n) < 1:
            raise ValueError(f"n_step must be >= 1, got {n}")
        self.buffer, self.n, self.gamma = buffer, int(n), float(gamma)
        self._pending: deque[tuple[np.ndarray, np.ndarray, float]] = deque()
        self._last_next_obs: np.ndarray | None = None  # where flush() bootstraps

    def __len__(self) -> int:
        """Steps held back (not yet in the buffer)."""
        return len(self._pending)

    def add(self, obs, action, reward: float, next_obs, terminated: bool, truncated: bool) -> None:
        """One env step ``(s, a, r, s', terminated, truncated)``."""
        if self.n == 1:
            self.buffer.add(obs, action, reward, next_obs, terminated)
            return
        self._pending.append((np.array(obs, np.float32), np.array(action, np.float32), float(reward)))
        self._last_next_obs = np.array(next_obs, np.float32)
        if terminated or truncated:
            while self._pending:
                self._store_oldest(next_obs, terminated)
        elif len(self._pending) == self.n:
            self._store_oldest(next_obs, False)

    def flush(self) -> None:
        """Store every pending step now, each bootstrapping from the last ``next_obs`` added (not terminated):
        where this writer's sequence of steps breaks off before the episode ends (an MP whose initiation set
        the state left, :mod:`hmp.hrl.replay`), the returns are cut there."""
        while self._pending:
            self._store_oldest(self._last_next_obs, False)

    def _store_oldest(self, next_obs, terminated: bool) -> None:
        ret = 0.0
        for i, (_, _, r) in enumerate(self._pending):
            ret += self.gamma ** i * r
        obs, action, _ = self._pending[0]
        self.buffer.add(obs, action, ret, next_obs, terminated, k=len(self._pending))
        self._pending.popleft()

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """The pending steps as arrays (keys ``nstep_obs``, ``nstep_action``, ``nstep_reward``) and, while any
        are pending, the last ``next_obs`` that :meth:`flush` bootstraps from (``nstep_last_next_obs``, one row
        or none), to save beside the buffer's."""
        obs_dim, act_dim = self.buffer.obs_dim, self.buffer.action_dim
        rows = list(self._pending)
        last = [self._last_next_obs] if rows and self._last_next_obs is not None else []
        return {"nstep_obs": np.array([r[0] for r in rows], np.float32).reshape(len(rows), obs_dim),
                "nstep_action": np.array([r[1] for r in rows], np.float32).reshape(len(rows), act_dim),
                "nstep_reward": np.array([r[2] for r in rows], np.float64),
                "nstep_last_next_obs": np.array(last, np.float32).reshape(len(last), obs_dim)}

    def load_state_dict(self, d) -> None:
        """Restore :meth:`state_dict`; a checkpoint without the keys (written before n-step returns) holds none."""
        self._pending.clear()
        self._last_next_obs = None
        if "nstep_reward" not in d:
            return
        for o, a, r in zip(np.asarray(d["nstep_obs"]), np.asarray(d["nstep_action"]), np.asarray(d["nstep_reward"])):
            self._pending.append((np.array(o, np.float32), np.array(a, np.float32), float(r)))
        last = np.asarray(d.get("nstep_last_next_obs", np.zeros((0, self.buffer.obs_dim))))
        if len(last):  # a checkpoint before 2026-12-22's second session kept none: only the MP agent flushes
            self._last_next_obs = np.array(last[0], np.float32)
