"""Do the MPs help the agent that owns them? A finished MP run's final policy (``RUN/policy/``) drives the
probe tasks (the empty road and each subtask alone, its vehicle present and moving; the probes' own seeds,
never an evaluation epoch's) twice: as trained, and with every MP masked out, so that its fallback DDPG
drives every step. Where the MPs drive better than their own fallback, the first row is higher.

With ``--margins M [M ...]`` (an agent with ``decision="critic"`` only) the policy also drives with each
decision margin M in between (``decision: {kind: critic, margin: M}``: an MP drives only where the
fallback's critic values its action above the fallback's own by M): margin 0 is "as trained" there,
an infinite one "fallback only". With ``--yield-margins M [M ...]`` it drives with each interruption
margin M (``HierarchicalConfig.interrupt_margin``, issue 30's design 3: a running MP yields where
another candidate's action beats its own by more than M in the fallback's critic; an agent whose
policy carries its trained critic only): an infinite one is "as trained" for an agent trained without
interruption. This only screens a margin on a trained agent's probes; a run trained with the margin
learns from other data, and its pilot decides.

Usage (repository root, with the venv)::

    python experiments/pilots/fallback_only.py RUN [RUN ...] [--episodes 50] [--margins M ...] [--yield-margins M ...] [--out FILE.csv]

Prints one row per run, mode and task (goal %, collision %, mean speed, MP share of the steps, and the
share of the steps an MP drives from a state outside its own initiation set: it runs on there, from a
state where it was chosen, because no termination, timeout or novelty ended it) and the mean over runs;
``--out`` keeps the episode rows.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from hmp.experiments.probes import EMPTY, probe_episodes
from hmp.hrl import FALLBACK

MODES = ("as_trained", "fallback_only")


def modes(margins: list[float], yield_margins: list[float] = ()) -> list[str]:
    """The modes to drive in: as trained, each decision margin's (``margin=M``), each interruption
    margin's (``yield=M``), then fallback only."""
    return [MODES[0], *(f"margin={m:g}" for m in margins), *(f"yield={m:g}" for m in yield_margins), MODES[1]]


def _set_margin(agent, margin: float) -> None:
    import dataclasses

    if agent.config.decision.kind != "critic":
        raise SystemExit(f"--margins needs an agent with decision='critic'; this one's is {agent.config.decision.kind!r}")
    agent.config = dataclasses.replace(agent.config, decision={**agent.config.decision, "margin": margin})


def _set_yield_margin(agent, margin: float) -> None:
    import dataclasses

    if not agent.decider.acts_on_the_critic:
        raise SystemExit("--yield-margins needs an agent whose policy carries its trained critic (decision='critic' "
                         f"or an interrupt_margin); this one's decision is {agent.config.decision.kind!r}")
    agent.config = dataclasses.replace(agent.config, interrupt_margin=margin)


def _force_fallback(agent) -> None:
    """Every decision finds no MP available: the fallback drives (the agent's own rule for that case)."""
    lib = agent.library
    evaluate = lib.evaluate

    def no_mp(obs):
        inside, avail, covered = evaluate(obs)
        return inside, np.zeros_like(avail), covered

    lib.evaluate = no_mp


def _count_mp_steps(agent) -> list[int]:
    """Make ``agent.act`` count the steps an MP (not the fallback) drives, and of those the steps whose
    state lies outside the driving MP's own initiation set; returns the counters (a list of two ints,
    reset by the caller)."""
    counter = [0, 0]
    act = agent.act

    def counting_act(obs, explore=False):
        action = act(obs, explore)
        mp = agent.running  # the driving MP's library index, FALLBACK (-1) or None
        if mp is not None and mp != FALLBACK:
            counter[0] += 1
            # the library's membership of this state (the agent's own test when it decided or went on)
            inside = agent.library.inside(np.asarray(obs, dtype=np.float32).reshape(agent.obs_dim))
            counter[1] += int(not inside[mp])
        return action

    agent.act = counting_act
    return counter


def drive(run: Path, episodes: int, margins: list[float] = (), yield_margins: list[float] = ()) -> pd.DataFrame:
    import torch

    torch.set_num_threads(1)
    from hmp.experiments.policy_artefact import finished_run_config, load_policy
    from hmp.experiments.rundir import eval_env
    from hmp.experiments.epoch import run_epoch
    from hmp.paths import repo_relative

    cfg = finished_run_config(run, "mps")
    env = eval_env(cfg)  # the run's scenario and episode cap; each probe task sets its own presence
    rows = []
    try:
        for mode in modes(list(margins), list(yield_margins)):
            policy = load_policy(run / "policy", env)
            policy.set_stage("probe")
            if mode == "fallback_only":
                _force_fallback(policy.agent)
            elif mode.startswith("margin="):
                _set_margin(policy.agent, float(mode.removeprefix("margin=")))
            elif mode.startswith("yield="):
                _set_yield_margin(policy.agent, float(mode.removeprefix("yield=")))
            mp_steps = _count_mp_steps(policy.agent)
            for task, ep, _, row in probe_episodes(env, policy, run_epoch, episodes, "mps"):
                rows.append({"run": repo_relative(run), "seed": int(cfg["seed"]), "mode": mode, "task": task,
                             "episode": ep, "goal": row["goal"], "collision": row["collision"],
                             "steps": row["steps"], "mean_speed_mps": row["mean_speed_mps"],
                             "mp_steps": mp_steps[0], "mp_outside_own_steps": mp_steps[1]})
                mp_steps[:] = [0, 0]
    finally:
        env.close()
    return pd.DataFrame(rows)


def summarise(d: pd.DataFrame) -> str:
    g = d.groupby(["seed", "mode", "task"], sort=False)
    t = pd.DataFrame({"goal %": 100 * g["goal"].mean(), "collision %": 100 * g["collision"].mean(),
                      "speed m/s": g["mean_speed_mps"].mean(),
                      "MP share %": 100 * g["mp_steps"].sum() / g["steps"].sum(),
                      "MP outside own set %": 100 * g["mp_outside_own_steps"].sum() / g["steps"].sum()}).round(1)
    mean = d.groupby(["mode", "task"], sort=False)["goal"].mean().unstack("task") * 100
    order = [EMPTY] + [c for c in mean.columns if c != EMPTY]
    return (t.to_string() + "\n\ngoal % over all runs (each task " + f"{d.groupby(['seed', 'mode', 'task']).size().iloc[0]}"
            + " episodes per run):\n" + mean[order].round(1).to_string())


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--margins", type=float, nargs="+", default=[])
    ap.add_argument("--yield-margins", type=float, nargs="+", default=[])
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    for name, given in (("--margins", args.margins), ("--yield-margins", args.yield_margins)):
        if any(not (np.isfinite(m) and m >= 0) for m in given):
            raise SystemExit(f"{name} must be finite numbers >= 0, got {given}")
    from hmp.experiments.policy_artefact import PolicyError, finished_run_config

    try:
        for r in args.runs:  # every run is checked before the first one drives
            finished_run_config(r, "mps")
        d = pd.concat([drive(r, args.episodes, args.margins, args.yield_margins) for r in args.runs],
                      ignore_index=True)
    except PolicyError as exc:
        raise SystemExit(f"error: {exc}") from None
    if args.out:
        d.to_csv(args.out, index=False)
    print(summarise(d))


if __name__ == "__main__":
    sys.exit(main())
