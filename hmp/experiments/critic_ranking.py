"""Does a flat DDPG's critic rank the causal rule's action above its actor's own? (issue 41's diagnostic)

The learners meet a vehicle that may set off too fast, and showing flat DDPG the rule's episodes does not
change that (``demo-bc`` on the learner screen). Two explanations predict different numbers:

* the actor copies the rule on the rule's own states but not on the states it reaches itself (a
  distribution shift): the gap ``pi(s) - a_rule`` is small where the rule drives and large where the
  learner drives;
* the critic does not prefer the rule's action: ``Q(s, a_rule) > Q(s, pi(s))`` (the Q-filter's test) holds
  in few states, even in the rule's own.

:func:`rank_run` loads a run's last checkpoint (flat DDPG; checkpoints are not committed, so it needs the
run's own machine or a rerun) and drives two sets of episodes of the run's last stage setting, on seeds of
their own (``SeedSequence([seed, RANKING_STREAM, driver, episode])``): the rule drives, then the learner
drives greedily. In every state both actions and the critic's value of each are recorded; the rule's is
the causal rule that sees the nearest vehicle (what the 8-d observation shows). :func:`summarise` puts
them by driver, by whether the cut-in vehicle moved, and by whether the host has passed it yet.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

RANKING_STREAM = 42  # SeedSequence([run seed, 42, driver index, episode])
DRIVERS = ("rule", "learner")
SUBTASK = "lane_change"


def rank_run(run_dir: str | Path, episodes: int = 20, subtask: str = SUBTASK) -> pd.DataFrame:
    """One row per step of ``episodes`` rule-driven and ``episodes`` learner-driven episodes (module
    docstring): ``driver, episode, step, moved, passed, a_rule, a_pi, q_rule, q_pi, goal``."""
    import torch

    torch.set_num_threads(1)
    from hmp.baselines import FlatDDPG
    from hmp.reference import CausalYield, CausalYieldConfig

    from .rundir import Checkpoints, RunDirError, eval_env, load_checkpoint

    run_dir = Path(run_dir)
    cfg = json.loads((run_dir / "config.json").read_text())
    if cfg.get("method") != "ddpg":
        raise RunDirError(f"{run_dir}: method {cfg.get('method')!r}; the ranking reads a flat DDPG's critic")
    latest = Checkpoints(run_dir).latest()
    if latest is None:
        raise RunDirError(f"{run_dir}: no checkpoint (they are not committed); rerun the run to rank its critic")
    agent, _ = load_checkpoint(FlatDDPG, latest)
    env = eval_env(cfg)
    try:
        expert = CausalYield(env, CausalYieldConfig(sees="nearest"))
        rows = []
        for d, driver in enumerate(DRIVERS):
            for ep in range(episodes):
                seed = int(np.random.SeedSequence([int(cfg["seed"]), RANKING_STREAM, d, ep]).generate_state(1)[0])
                obs, info = env.reset(seed=seed)
                steps, step = [], 0
                while True:
                    a_rule = expert.act(obs, explore=False)
                    a_pi = agent.act(obs, explore=False)
                    q_rule, q_pi = agent.ddpg.q_values(obs, np.stack([a_rule, a_pi]))
                    steps.append({"driver": driver, "episode": ep, "step": step, "passed": bool(info.get(f"subtask_{subtask}_passed", False)),
                                  "a_rule": float(a_rule[0]), "a_pi": float(a_pi[0]), "q_rule": float(q_rule), "q_pi": float(q_pi)})
                    obs, _, term, trunc, info = env.step(a_rule if driver == "rule" else a_pi)
                    step += 1
                    if term or trunc:
                        break
                expert.end_episode()
                for row in steps:
                    row.update(moved=bool(info[f"subtask_{subtask}_moved"]), goal=bool(info["goal"]))
                rows.extend(steps)
    finally:
        env.close()
    return pd.DataFrame(rows)


def summarise(steps: pd.DataFrame) -> pd.DataFrame:
    """By driver, moved and passed: the states, the episodes' goal rate, the mean gap ``pi(s) - a_rule`` and
    its mean absolute value, and the share of states where the critic rates the rule's action higher."""
    s = steps.assign(gap=steps.a_pi - steps.a_rule, rule_better=steps.q_rule > steps.q_pi)
    g = s.groupby(["driver", "moved", "passed"], sort=False)
    out = g.agg(states=("gap", "size"), mean_gap=("gap", "mean"), rule_better=("rule_better", "mean")).reset_index()
    out["mean_abs_gap"] = g["gap"].apply(lambda x: x.abs().mean()).values
    episodes = s.drop_duplicates(["driver", "episode"]).groupby(["driver", "moved"], sort=False)["goal"].mean()
    out["goal"] = [episodes[(d, m)] for d, m in zip(out.driver, out.moved)]
    return out[["driver", "moved", "passed", "states", "goal", "mean_gap", "mean_abs_gap", "rule_better"]]


def rank_summary(run: str, episodes: int) -> tuple[str, pd.DataFrame | None, str]:
    """``(run, summarise(rank_run(run, episodes)), "")``, or ``(run, None, one line)`` where it fails: one run
    of ``experiments/critic_ranking.py``'s pool (a fresh process each: libsumo)."""
    try:
        return run, summarise(rank_run(run, episodes)), ""
    except Exception as exc:  # reported in one line; the others go on
        return run, None, f"{type(exc).__name__}: {exc}"


__all__ = ["DRIVERS", "RANKING_STREAM", "rank_run", "rank_summary", "summarise"]
