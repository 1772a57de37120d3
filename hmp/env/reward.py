"""The reward of the paper, eqs. 9-13, exactly (DESIGN §4).

R = R_vel + R_living + R_col + R_goal with
R_vel = 0.25 v if v <= 5 else 0.25 (10 - v);  R_living = -0.5;  R_col = -100 on collision;  R_goal = +10.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RewardConfig:
    target_speed_mps: float = 5.0  # v_goal, paper III.B
    velocity_gain: float = 0.25  # eq. 10
    living: float = -0.5  # eq. 11
    collision: float = -100.0  # eq. 12
    goal: float = 10.0  # eq. 13


def reward_terms(v_mps: float, collision: bool, goal: bool, cfg: RewardConfig = RewardConfig()) -> dict[str, float]:
    """The four terms of eq. 9 for one step, keyed r_vel, r_living, r_col, r_goal."""
    vt = cfg.target_speed_mps
    r_vel = cfg.velocity_gain * (v_mps if v_mps <= vt else 2.0 * vt - v_mps)
    return {"r_vel": r_vel, "r_living": cfg.living, "r_col": cfg.collision if collision else 0.0,
            "r_goal": cfg.goal if goal else 0.0}
