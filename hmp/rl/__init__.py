"""Shared RL pieces of hmp (no dependency on the environment).

* :mod:`hmp.rl.networks`     - :class:`Actor` (BatchNorm), :class:`Critic`, growable :class:`QNetwork`
* :mod:`hmp.rl.torch_scaling` - :class:`BoxScaler`: raw SUMO observations -> [-1, 1]
* :mod:`hmp.rl.buffer`       - :class:`ReplayBuffer` (NumPy ring buffer, SMDP ``k``, option masks)
* :mod:`hmp.rl.ddpg`         - :class:`DDPG` (execution layer / flat baseline), :func:`soft_update`
* :mod:`hmp.rl.td3`          - :class:`TD3` (twin delayed DDPG: a reference flat learner, not the paper's)
* :mod:`hmp.rl.sac`          - :class:`SAC` (soft actor-critic: issue 41's candidate, a reference flat learner)
* :mod:`hmp.rl.ddqn`         - :class:`DDQN` (decision layer: double DQN over options, growable)
* :mod:`hmp.rl.learners`     - the base-learner interface and setting (:class:`~hmp.rl.learners.Learner`: DDPG or TD3)
* :mod:`hmp.rl.exploration`  - epsilon-greedy exploration over a continuous action, whatever the learner
* :mod:`hmp.rl.schedules`    - :class:`LearnSchedule` (when a learner learns), epsilon schedules and
  their proposed defaults
* :mod:`hmp.rl.update_timing` - update-time micro-benchmarks

Hyperparameter defaults follow the paper's Table I. Call ``torch.set_num_threads(1)`` in each worker.
"""

from hmp.rl.buffer import Batch, ReplayBuffer, TensorBatch, as_tensors
from hmp.rl.ddpg import DDPG, DDPGConfig, hard_update, seeded_init, soft_update
from hmp.rl.ddqn import DDQN, DDQNConfig
from hmp.rl.networks import Actor, Critic, QNetwork
from hmp.rl.torch_scaling import BoxScaler
from hmp.rl.td3 import TD3, TD3Config
from hmp.rl.sac import SAC, SACConfig
from hmp.rl.schedules import (
    DDPG_EPSILON,
    DDQN_EPSILON,
    ConstantSchedule,
    EpsilonConfig,
    ExponentialSchedule,
    LearnSchedule,
    LinearSchedule,
)

__all__ = [
    "Actor",
    "Batch",
    "BoxScaler",
    "ConstantSchedule",
    "Critic",
    "DDPG",
    "DDPGConfig",
    "DDPG_EPSILON",
    "DDQN",
    "DDQNConfig",
    "DDQN_EPSILON",
    "EpsilonConfig",
    "ExponentialSchedule",
    "LearnSchedule",
    "LinearSchedule",
    "QNetwork",
    "ReplayBuffer",
    "SAC",
    "SACConfig",
    "TD3",
    "TD3Config",
    "TensorBatch",
    "as_tensors",
    "hard_update",
    "seeded_init",
    "soft_update",
]
