"""Learning from the causal rule's demonstrations (issue 41): a labelled hybrid, not a learner on its own.

The learners fail where a vehicle may set off: they meet it too fast. The causal reference driver
(``hmp.reference.causal_yield``, the one that sees what the 8-d observation shows) meets it slowly, and
Table I's actor can copy it (the imitation bound). Whether the learners' trouble is the data they never
gather (slow approaches that pay off) or what they make of it is what this answers: flat DDPG given the
rule's episodes in its replay, as in Nair et al. (ICRA 2018, "Overcoming exploration in reinforcement
learning with demonstrations"), who keep the demonstrations in a buffer of their own and add, on them, a
behaviour-cloning term with a **Q-filter** (clone the demonstrated action only where the critic rates it
above the actor's own).

What :class:`DemoConfig` sets, all off by default (``episodes: 0``):

* ``episodes``: at the start of each learning stage the rule drives this many episodes of that stage's
  setting (:func:`collect`), on seeds of their own (``SeedSequence([run seed, DEMO_STREAM, stage index,
  episode])``), never the epochs' seeds; their transitions go to the demonstration buffer (rewards as
  the agent stores its own: scaled, n-step);
* ``batch_size``: each update adds this many demonstration rows to the agent's own batch (the critic
  and the policy gradient see both);
* ``cloning_weight``: where > 0, the actor's loss also pulls it to the demonstrated actions that the
  critic rates above its own (``DDPG.own_action_targets`` and ``DDPG.update_with_cloning``, the TD3+BC
  scale-free weighting: 0.4 is TD3+BC's alpha of 2.5); 0 leaves the actor's loss as DDPG's;
* ``capacity``: the demonstration buffer's rows (FIFO beyond it).

The demonstrations are the rule's actions in the states the rule visits: the agent is shown how to
drive, which no learner in Table II is. Its columns are labelled so.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

DEMO_STREAM = 41  # the demonstrations' episode seeds: SeedSequence([run seed, 41, stage index, episode])


@dataclass(frozen=True)
class DemoConfig:
    episodes: int = 0  # per learning stage; 0: no demonstrations (flat DDPG as the paper has it)
    expert_sees: str = "nearest"  # the causal rule that drives them (what the 8-d observation shows)
    batch_size: int = 32  # demonstration rows added to each update's batch
    cloning_weight: float = 0.0  # the Q-filtered cloning term's weight; 0: none
    capacity: int = 50_000  # rows (about 150 episodes)

    def __post_init__(self) -> None:
        for name in ("episodes", "batch_size", "capacity"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool):
                raise ValueError(f"DemoConfig.{name} must be an integer, got {value!r}")
        if self.episodes < 0:
            raise ValueError("DemoConfig.episodes must be >= 0")
        if self.batch_size < 1 or self.capacity < 1:
            raise ValueError("DemoConfig.batch_size and DemoConfig.capacity must be >= 1")
        if not self.cloning_weight >= 0:
            raise ValueError("DemoConfig.cloning_weight must be >= 0")
        from hmp.reference.causal_yield import SEES

        if self.expert_sees not in SEES:
            raise ValueError(f"DemoConfig.expert_sees must be one of {list(SEES)}, got {self.expert_sees!r}")

    @property
    def enabled(self) -> bool:
        return self.episodes > 0


def demo_seed(run_seed: int, stage_index: int, episode: int) -> int:
    """The env seed of one demonstration episode (apart from every epoch's seed stream)."""
    return int(np.random.SeedSequence([run_seed, DEMO_STREAM, stage_index, episode]).generate_state(1)[0])


def collect(env, config: DemoConfig, run_seed: int, stage_index: int, store) -> dict:
    """The causal rule drives ``config.episodes`` episodes of ``env``'s current stage setting; every step
    goes to ``store(obs, action, reward, next_obs, terminated, truncated)``. Returns the demonstrations'
    goal rate, steps and wall time."""
    from hmp.reference import CausalYield, CausalYieldConfig

    t0 = time.perf_counter()
    expert = CausalYield(env, CausalYieldConfig(sees=config.expert_sees))
    goals = steps = 0
    for ep in range(config.episodes):
        obs, info = env.reset(seed=demo_seed(run_seed, stage_index, ep))
        while True:
            action = expert.act(obs, explore=False)
            next_obs, reward, terminated, truncated, info = env.step(action)
            store(obs, action, reward, next_obs, terminated, truncated)
            obs, steps = next_obs, steps + 1
            if terminated or truncated:
                break
        expert.end_episode()
        goals += int(info["goal"])
    return {"stage_index": stage_index, "episodes": config.episodes, "goal": goals / config.episodes,
            "steps": steps, "wall_s": round(time.perf_counter() - t0, 2)}


__all__ = ["DEMO_STREAM", "DemoConfig", "collect", "demo_seed"]
