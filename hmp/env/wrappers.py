"""Wrappers for learners from outside hmp (Stable-Baselines3, CleanRL, ...), and the factory behind the
registered ids.

The env's observations are SUMO world coordinates (up to about +-300 m, radians, m/s), and most RL
libraries do not scale their inputs. :class:`ScaleObservation` applies the map hmp's own agents apply
to theirs (:class:`hmp.observation_scaling.BoxScaler` on the env's ``observation_space`` bounds): every
observation lands in [-1, 1], bit for bit what an hmp learner feeds its networks. hmp's agents keep
taking the raw env and scaling themselves.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from hmp.observation_scaling import BoxScaler

from .intersection import IntersectionEnv


class ScaleObservation(gym.ObservationWrapper):
    """Observations mapped linearly from the wrapped env's ``Box`` bounds onto ``[-1, 1]`` (float32).

    The new ``observation_space`` is ``Box(-1, 1)`` of the same shape; an observation inside the old box
    lands inside it (the intersection env's observations always are). ``scaler`` holds the map
    (``scaler.inverse`` undoes it)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box):
            raise TypeError(f"ScaleObservation needs a Box observation space, got {type(space).__name__}")
        self.scaler = BoxScaler(space.low, space.high)
        self.observation_space = gym.spaces.Box(-1.0, 1.0, space.shape, dtype=np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return self.scaler.numpy(observation)


def make_intersection_env(normalize_obs: bool = False, **kwargs) -> gym.Env:
    """The entry point of every registered id: :class:`IntersectionEnv` (``kwargs`` are its arguments),
    wrapped in :class:`ScaleObservation` when ``normalize_obs`` is true."""
    env = IntersectionEnv(**kwargs)
    return ScaleObservation(env) if normalize_obs else env


__all__ = ["ScaleObservation", "make_intersection_env"]
