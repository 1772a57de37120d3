"""hmp: motion-primitive hierarchical RL at a SUMO intersection (He et al., ITSC 2022).

Importing hmp registers its Gymnasium ids (:mod:`hmp.registration`: ``hmp/Intersection-v1``, the
default, and ``hmp/Intersection-v0``), so ``import hmp; gymnasium.make("hmp/Intersection-v1")`` works; registering loads neither torch nor SUMO.
"""

__version__ = "0.1.0"

from hmp.registration import register_envs as _register_envs  # noqa: E402

_register_envs()
