"""Linear observation scaling to [-1, 1], in NumPy: the one map that hmp's learners apply to their
inputs (:class:`hmp.rl.torch_scaling.BoxScaler` adds torch tensors to it) and that
:class:`hmp.env.wrappers.ScaleObservation` offers to outside learners such as Stable-Baselines3.

The environment returns raw SUMO world coordinates (metres, radians, m/s; DESIGN.md §3: "scaling for
the networks is the agent's job"). Networks with 400-300 ReLU layers train badly on inputs of size
~100 m, so the learners map observations through a :class:`BoxScaler` built from documented bounds
(the env's ``observation_space.low/high``). This module imports only NumPy, so every layer may use it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["BoxScaler"]


class BoxScaler:
    """Affine map of the box ``[low, high]`` onto ``[-1, 1]`` per dimension.

    ``y = (x - centre) / half_width`` with ``centre = (low + high) / 2`` and
    ``half_width = (high - low) / 2``, in float32 (``(x - centre) * (1 / half_width)``). Dimensions with
    ``high == low`` (zero width) map to 0 whatever the input: no division by zero, and a constant input
    carries no information anyway.

    Values outside the box map outside [-1, 1] (linearly) unless ``clip=True``.

    Args:
        low, high: bounds, shape ``(obs_dim,)``, finite, ``high >= low``.
        clip: clip the output to [-1, 1].

    Raises:
        ValueError: on shape mismatch, non-finite bounds or ``high < low``.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray, *, clip: bool = False) -> None:
        low = np.asarray(low, dtype=np.float64).reshape(-1)
        high = np.asarray(high, dtype=np.float64).reshape(-1)
        if low.shape != high.shape:
            raise ValueError(f"low {low.shape} and high {high.shape} differ in shape")
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ValueError("BoxScaler needs finite bounds; pass explicit low/high for unbounded dims")
        if np.any(high < low):
            raise ValueError(f"high < low in dims {np.flatnonzero(high < low).tolist()}")
        self.low = low.astype(np.float32)
        self.high = high.astype(np.float32)
        self.clip = bool(clip)
        half = (high - low) / 2.0
        self._centre = ((low + high) / 2.0).astype(np.float32)
        # 1 / half_width, 0 for zero-width dims (output 0 there).
        self._inv_half = np.divide(1.0, half, out=np.zeros_like(half), where=half > 0).astype(np.float32)

    @property
    def dim(self) -> int:
        return int(self.low.shape[0])

    def __call__(self, x):
        """Scale ``x`` of shape ``(..., dim)``: a float32 ``np.ndarray``."""
        return self.numpy(x)

    def numpy(self, x: np.ndarray) -> np.ndarray:
        y = (np.asarray(x, dtype=np.float32) - self._centre) * self._inv_half
        return np.clip(y, -1.0, 1.0, out=y) if self.clip else y

    def inverse(self, y: np.ndarray) -> np.ndarray:
        """Map scaled values back to the box (zero-width dims give ``low``)."""
        half = (self.high.astype(np.float32) - self.low) / 2.0
        return np.asarray(y, dtype=np.float32) * half + self._centre

    def state_dict(self) -> dict:
        return {"low": self.low.copy(), "high": self.high.copy(), "clip": self.clip}

    @classmethod
    def from_state_dict(cls, d: dict) -> "BoxScaler":
        return cls(np.asarray(d["low"]), np.asarray(d["high"]), clip=bool(d["clip"]))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(dim={self.dim}, clip={self.clip})"
