"""The imitation bound (issue 40): can Table I's actor, on the 8-d observation, express the causal ceiling?

:class:`CausalImitation` is flat DDPG's actor (Table I: 400-300, ReLU + batch norm, tanh; the learners'
[-1, 1] observation scaling) trained by **DAgger** (Ross, Gordon & Bagnell, AISTATS 2011) to copy the
causal reference driver that sees the nearest vehicle only (``hmp.reference.causal_yield``), then
evaluated greedily like every learner. It is a bound, not a learner: it is told the right action in
every state it visits.

DAgger, as run here (:meth:`CausalImitation.fit`, before the evaluation epochs; the runner calls it):

1. round 0: the rule drives; every visited observation is stored with the rule's action;
2. rounds 1 .. ``rounds - 1``: the network drives, greedily; the rule labels every visited observation;
3. after each round, ``gradient_steps_per_round`` Adam steps on the mean squared error between the
   actor's action and the rule's, on minibatches drawn from all the data so far (the aggregate).

The episodes are the test setting's (the evaluation stage's presence), on seeds of their own
(``SeedSequence([seed, DAGGER_STREAM, round, episode])``), never the evaluation epochs'. Each round's
state (aggregate, weights, optimiser) is saved atomically under ``<run>/imitation/``, so an interrupted
fit resumes at its last finished round; ``fit.json`` records the rounds' wall times.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hmp.files import atomic_savez, atomic_write, load_arrays
from hmp.rl.weights import atomic_torch_save

from .common import load_torch
from .flat_ddpg import FlatDDPG, FlatDDPGConfig

DAGGER_STREAM = 40  # the fit's episode seeds: SeedSequence([run seed, 40, round, episode])
FIT_DIR = "imitation"


@dataclass(frozen=True)
class ImitationConfig(FlatDDPGConfig):
    rounds: int = 10  # DAgger rounds (Ross et al.: about 10 suffice on their tasks)
    episodes_per_round: int = 20
    gradient_steps_per_round: int = 1000
    batch_size: int = 256
    lr: float = 1e-3  # supervised regression: Adam at a regression's usual rate, not Table I's RL rates
    expert_sees: str = "nearest"  # the causal rule it copies (what the 8-d observation shows)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("rounds", "episodes_per_round", "gradient_steps_per_round", "batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"ImitationConfig.{name} must be >= 1")


class CausalImitation(FlatDDPG):
    """Table I's actor, fitted by DAgger to the causal rule (module docstring); acts greedily."""

    LEARNER, CONFIG = "ddpg", ImitationConfig
    name = "imitation"
    stateless = True  # the runner drives only the evaluation epochs; the fit lives in <run>/imitation/

    def __init__(self, obs_low, obs_high, config: ImitationConfig = ImitationConfig(), seed: int = 0) -> None:
        super().__init__(obs_low, obs_high, config, seed)

    def observe(self, obs, action, reward, next_obs, terminated, truncated, info) -> dict[str, float]:
        return {}  # it learns by imitation only (fit), never from rewards

    # --- DAgger ---------------------------------------------------------------------------------------
    def fit(self, env, run_dir: str | Path, presence: dict[str, float], on_round=None) -> dict:
        """Fit by DAgger (module docstring), resuming from ``<run>/imitation/``; returns fit.json's content."""
        import torch

        from hmp.reference import CausalYield, CausalYieldConfig

        d = Path(run_dir) / FIT_DIR
        d.mkdir(parents=True, exist_ok=True)
        c = self.config
        actor, ddpg = self.ddpg.actor, self.ddpg
        opt = torch.optim.Adam(actor.parameters(), lr=c.lr)
        state = self._load_fit(d, opt)
        if state["done"]:
            return state
        env.unwrapped.set_stage(presence)
        expert = CausalYield(env, CausalYieldConfig(sees=c.expert_sees))
        obs_all, act_all = self._data(d)
        for r in range(state["rounds_done"], c.rounds):
            t0 = time.perf_counter()
            o, a, goals = self._collect(env, expert, r, r == 0)
            obs_all, act_all = np.concatenate([obs_all, o]), np.concatenate([act_all, a])
            x = ddpg._scale(torch.as_tensor(obs_all))
            y = torch.as_tensor(act_all)
            rng = np.random.default_rng(np.random.SeedSequence([self.seed, DAGGER_STREAM, r, 1 << 20]))
            actor.train()
            for _ in range(c.gradient_steps_per_round):
                idx = torch.as_tensor(rng.integers(0, len(x), size=min(c.batch_size, len(x))))
                loss = torch.nn.functional.mse_loss(actor(x[idx]), y[idx])
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
            actor.eval()
            state["rounds"].append({"round": r, "driver": "rule" if r == 0 else "network", "episodes": c.episodes_per_round,
                                    "goal": goals, "samples": int(len(obs_all)), "loss": round(float(loss.detach()), 6),
                                    "wall_s": round(time.perf_counter() - t0, 2)})
            state["rounds_done"] = r + 1
            state["done"] = r + 1 == c.rounds
            self._save_fit(d, obs_all, act_all, opt, state)
            if on_round:
                on_round(state["rounds"][-1])
        return state

    def _collect(self, env, expert, r: int, expert_drives: bool):
        obs_l, act_l, goals = [], [], 0
        for ep in range(self.config.episodes_per_round):
            seed = int(np.random.SeedSequence([self.seed, DAGGER_STREAM, r, ep]).generate_state(1)[0])
            obs, info = env.reset(seed=seed)
            while True:
                label = expert.act(obs)
                obs_l.append(np.asarray(obs, np.float32))
                act_l.append(label)
                action = label if expert_drives else self.act(obs, explore=False)
                obs, _, term, trunc, info = env.step(action)
                if term or trunc:
                    break
            goals += int(info["goal"])
        return np.stack(obs_l), np.stack(act_l).astype(np.float32), goals / self.config.episodes_per_round

    def _data(self, d: Path):
        f = d / "data.npz"
        if f.is_file():
            arrays = load_arrays(f)
            return arrays["obs"], arrays["act"]
        return np.zeros((0, len(self.obs_low)), np.float32), np.zeros((0, 1), np.float32)

    def _load_fit(self, d: Path, opt) -> dict:
        f = d / "fit.json"
        if not f.is_file():
            return {"rounds_done": 0, "done": False, "rounds": []}
        state = json.loads(f.read_text())
        saved = load_torch(d / "model.pt")
        self.ddpg.actor.load_state_dict(saved["actor"])
        opt.load_state_dict(saved["optimizer"])
        self.ddpg.actor.eval()
        return state

    def _save_fit(self, d: Path, obs, act, opt, state: dict) -> None:
        """The data, then the weights, then fit.json last: a round counts as done once fit.json says so."""
        atomic_savez(d / "data.npz", {"obs": obs, "act": act})
        atomic_torch_save({"actor": self.ddpg.actor.state_dict(), "optimizer": opt.state_dict()}, d / "model.pt")
        text = json.dumps(state, indent=1).encode()
        atomic_write(d / "fit.json", lambda f: f.write(text))


__all__ = ["CausalImitation", "DAGGER_STREAM", "FIT_DIR", "ImitationConfig"]
