"""A small configuration of :class:`~hmp.hrl.agent.HierarchicalAgent` for the toy problem
(:class:`hmp.options.toy.PointMassRoadEnv`): tests and quick looks, not the paper's settings.

Differences from the defaults (which are the paper's Table I and the intersection's chain settings):
32-32 networks, actor lr 1e-3, 200 warm-up transitions, K = 50 steps, N = 60 positives from 2
episodes, 40 initialisation steps, position features at 5 m per unit (the road is 30 m), novelty
after 2 of 5 episodes with >= 10 uncovered states, and no rest after an MP is added.
"""

from __future__ import annotations

from hmp.hrl.agent import HierarchicalConfig
from hmp.hrl.deciders import Decision
from hmp.hrl.manager import ManagerConfig
from hmp.options.chain import ChainConfig
from hmp.options.features import FeatureConfig
from hmp.rl import DDPGConfig, DDQNConfig, EpsilonConfig

__all__ = ["toy_config"]


def toy_config(**chain_overrides) -> HierarchicalConfig:
    """The small configuration (``chain_overrides`` replace :class:`ChainConfig` fields)."""
    small = DDPGConfig(actor_hidden=(32, 32), critic_hidden=(32, 32), actor_lr=1e-3, learning_starts=200,
                       buffer_size=20_000)
    chain = dict(k_steps=50, n_samples=60, min_hits=2, timeout_steps=75, training_executions=10, refit_every=5,
                 init_gradient_steps=40, start_window=5, start_cover_fraction=1.0, option_buffer_size=5_000,
                 features=FeatureConfig(pos_scale_m=5.0))
    chain.update(chain_overrides)
    return HierarchicalConfig(
        chain=ChainConfig(**chain),
        manager=ManagerConfig(fallback=small, ddqn=DDQNConfig(hidden=(32, 32), learning_starts=32, buffer_size=5_000),
                              novelty_min_steps=10, novelty_min_episodes=2, novelty_window=5, max_mps=10,
                              novelty_cooldown_episodes=0),
        fallback_epsilon=EpsilonConfig("linear", 0.3, 0.05, 3_000),
        decision=Decision({"kind": "ddqn", "epsilon": EpsilonConfig("linear", 0.5, 0.05, 200)}),
        max_mp_updates_per_step=1,
    )
