"""Tabular Q-learning baseline (paper III.D(2)) on a documented discretisation of the same 8-d state.

State bins (all from the observation, no oracle):
* host position: 5 m x 5 m cells of (x, y) (the route is 166 m long, so ~40 cells are visited);
* host speed: 1 m/s bins, 0..12 m/s;
* the nearest other vehicle relative to the host: distance bins [0, 5, 10, 20, 40, inf) m and a bearing
  quadrant in the host frame (ahead / left / behind / right); the virtual vehicle of an empty road is
  100 m ahead and so always falls in the last distance bin;
* the other vehicle's speed: [0, 0.5, 3, 6, inf) m/s.
Actions: five throttle/brake levels {-1, -0.5, 0, 0.5, 1}. The table is a sparse dict, initialised to 0.
Learning: one-step Q-learning, alpha 0.1, gamma 0.99 (Table I's gamma), epsilon-greedy with the DDPG
schedule's shape over env steps.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hmp.agent_interface import Agent
from hmp.config import config_from_dict, config_to_dict
from hmp.rl import EpsilonConfig

from .common import CheckpointError

ACTIONS = np.array([-1.0, -0.5, 0.0, 0.5, 1.0], dtype=np.float32)


@dataclass(frozen=True)
class TabularQConfig:
    cell_m: float = 5.0
    speed_bin_mps: float = 1.0
    distance_edges_m: tuple[float, ...] = (5.0, 10.0, 20.0, 40.0)
    other_speed_edges_mps: tuple[float, ...] = (0.5, 3.0, 6.0)
    alpha: float = 0.1
    gamma: float = 0.99  # Table I
    epsilon: EpsilonConfig = EpsilonConfig(kind="linear", start=1.0, end=0.05, duration=20_000)


def discretise(obs: np.ndarray, cfg: TabularQConfig) -> tuple[int, ...]:
    x, y, yaw, v, ox, oy, _, ov = (float(t) for t in obs)
    dx, dy = ox - x, oy - y
    dist = math.hypot(dx, dy)
    rel = (math.atan2(dy, dx) - yaw + math.pi) % (2 * math.pi) - math.pi
    quadrant = int(((rel + math.pi / 4) % (2 * math.pi)) // (math.pi / 2))  # 0 ahead, 1 left, 2 behind, 3 right
    return (int(math.floor(x / cfg.cell_m)), int(math.floor(y / cfg.cell_m)), int(v // cfg.speed_bin_mps),
            int(np.searchsorted(cfg.distance_edges_m, dist)), quadrant,
            int(np.searchsorted(cfg.other_speed_edges_mps, ov)))


class TabularQ(Agent):
    name = "qlearning"

    def __init__(self, config: TabularQConfig = TabularQConfig(), seed: int = 0) -> None:
        self.config, self.seed = config, seed
        self.q: dict[tuple[int, ...], np.ndarray] = {}
        self.rng = np.random.default_rng(seed)
        self.epsilon = config.epsilon.make()
        self.steps = 0

    def _row(self, key) -> np.ndarray:
        row = self.q.get(key)
        if row is None:
            row = self.q[key] = np.zeros(len(ACTIONS))
        return row

    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        eps = self.epsilon(self.steps) if explore else 0.0
        if eps > 0 and self.rng.random() < eps:
            i = int(self.rng.integers(len(ACTIONS)))
        else:
            row = self.q.get(discretise(obs, self.config))
            i = 2 if row is None else int(np.argmax(row))  # unseen state: coast (action 0)
        return ACTIONS[i:i + 1].copy()

    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        c = self.config
        a = int(np.argmin(np.abs(ACTIONS - float(np.asarray(action).reshape(-1)[0]))))
        row = self._row(discretise(obs, c))
        target = reward if terminated else reward + c.gamma * float(self._row(discretise(next_obs, c)).max())
        td = target - row[a]
        row[a] += c.alpha * td
        self.steps += 1
        return {"td_error": float(td), "q_value": float(row[a])}

    def end_episode(self) -> dict[str, float]:
        return {"epsilon": self.epsilon(self.steps), "states": float(len(self.q))}

    def save(self, directory: str | Path) -> None:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        state = {"config": config_to_dict(self.config), "seed": self.seed, "steps": self.steps,
                 "rng": self.rng.bit_generator.state,
                 "q": [[list(k), v.tolist()] for k, v in self.q.items()]}
        fd, tmp = tempfile.mkstemp(dir=d, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            json.dump(state, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, d / "tabular_q.json")

    @classmethod
    def load(cls, directory: str | Path) -> "TabularQ":
        path = Path(directory) / "tabular_q.json"
        if not path.is_file():
            raise CheckpointError(f"{path}: checkpoint not found")
        try:
            state = json.loads(path.read_text())
            agent = cls(config_from_dict(TabularQConfig, state["config"]), int(state["seed"]))
            agent.q = {tuple(k): np.asarray(v, float) for k, v in state["q"]}
            agent.steps = int(state["steps"])
            agent.rng.bit_generator.state = state["rng"]
        except (ValueError, KeyError, TypeError) as exc:
            raise CheckpointError(f"{path}: corrupt checkpoint ({type(exc).__name__}: {exc})") from None
        return agent

    # --- the policy artefact (hmp.experiments.policy_artefact): acting only ------------------------------
    POLICY_FILES = ("q_table.npz",)

    def save_policy(self, directory: str | Path) -> dict:
        """The Q-table in ``q_table.npz`` (``keys``: int32 state bins (n, 6), ``values``: float64 (n, 5), in
        the order the states were first visited); returns the manifest's agent entry (settings)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        keys = np.array(list(self.q), dtype=np.int32).reshape(-1, 6)
        values = np.array(list(self.q.values()), dtype=np.float64).reshape(-1, len(ACTIONS))
        fd, tmp = tempfile.mkstemp(dir=d, suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            np.savez_compressed(f, keys=keys, values=values)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, d / "q_table.npz")
        return {"config": config_to_dict(self.config), "seed": self.seed, "steps": self.steps, "states": len(self.q)}

    @classmethod
    def load_policy(cls, directory: str | Path, meta: dict) -> "TabularQ":
        path = Path(directory) / "q_table.npz"
        agent = cls(config_from_dict(TabularQConfig, meta["config"]), int(meta["seed"]))
        try:
            with np.load(path, allow_pickle=False) as z:
                keys, values = z["keys"], z["values"]
        except Exception as exc:  # missing, truncated, foreign
            raise CheckpointError(f"{path}: corrupt or missing Q-table ({type(exc).__name__}: {exc})") from None
        if keys.ndim != 2 or keys.shape[1] != 6 or values.shape != (len(keys), len(ACTIONS)):
            raise CheckpointError(f"{path}: Q-table of shapes {keys.shape}, {values.shape}; expected (n, 6), (n, 5)")
        agent.q = {tuple(int(x) for x in k): v.copy() for k, v in zip(keys, values)}
        agent.steps = int(meta["steps"])
        return agent
