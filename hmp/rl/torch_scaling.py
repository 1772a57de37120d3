"""Linear observation scaling to [-1, 1] for the learners: :class:`hmp.observation_scaling.BoxScaler` (the NumPy
map, shared with :class:`hmp.env.wrappers.ScaleObservation`) plus the same map on torch tensors."""

from __future__ import annotations

import numpy as np
import torch

from hmp.observation_scaling import BoxScaler as _NumpyBoxScaler

__all__ = ["BoxScaler", "make_scaler"]


class BoxScaler(_NumpyBoxScaler):
    """:class:`hmp.observation_scaling.BoxScaler` that also scales ``torch.Tensor`` inputs (float32, same numbers)."""

    def __init__(self, low: np.ndarray, high: np.ndarray, *, clip: bool = False) -> None:
        super().__init__(low, high, clip=clip)
        self._centre_t = torch.from_numpy(self._centre.copy())
        self._inv_half_t = torch.from_numpy(self._inv_half.copy())

    def __call__(self, x):
        """Scale ``x`` of shape ``(..., dim)``: an ``np.ndarray`` gives float32 ``np.ndarray``, a
        ``torch.Tensor`` gives a float32 tensor (see :meth:`torch`)."""
        if isinstance(x, torch.Tensor):
            return self.torch(x)
        return self.numpy(x)

    def torch(self, x: torch.Tensor) -> torch.Tensor:
        y = (x.to(torch.float32) - self._centre_t) * self._inv_half_t
        return y.clamp_(-1.0, 1.0) if self.clip else y


def make_scaler(obs_dim: int, obs_low, obs_high) -> "BoxScaler | None":
    """The learners' input scaler: ``None`` when both bounds are ``None``; both or neither must be given,
    and their size must be ``obs_dim``."""
    if (obs_low is None) != (obs_high is None):
        raise ValueError("give both obs_low and obs_high, or neither")
    if obs_low is None:
        return None
    scaler = BoxScaler(obs_low, obs_high)
    if scaler.dim != obs_dim:
        raise ValueError(f"obs bounds have dim {scaler.dim}, obs_dim is {obs_dim}")
    return scaler
