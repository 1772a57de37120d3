"""Pilot: what does the test stage erase in the MP agent, and by which mechanism? (issue 12)

Takes an MP run made through ``v1_pilot.yaml`` (``mp_pilot.py``), reloads its agent as it was at the end
of the offline stages (the checkpoint after the last offline stage), and drives the test stage again
from there once per *variant*, each switching off one candidate cause of the erasure:

* ``as_run``        - nothing switched off (the run's own test stage, again);
* ``frozen_mps``    - the MPs' own DDPGs take no gradient steps;
* ``frozen_ddqn``   - the decision layer takes no gradient steps;
* ``frozen_fallback`` - the fallback (the global DDPG) takes no gradient steps;
* ``no_new_mps``    - the manager creates no MP (the library stays as it is; so no re-raised exploration);
* ``no_eps_boost``  - new MPs may come, but the decision layer's epsilon is not raised after one;
* ``no_interrupt``  - a running MP is not interrupted when the state turns uncovered;
* ``no_sharing``    - a transition goes only to the running MP's memory, not to every MP containing it;
* ``greedy``        - the test stage learns as run, but acts greedily (no exploration in either layer).

After each, the same probes as the run's (each subtask alone, vehicle moving; empty road) measure what
is left. It prints one row per variant: the probe goal rates before (the run's, after the last offline
stage) and after the test stage, and the test stage's own goal rate. The test stage's epochs use the
run's epoch seeds; nothing here reads the evaluation epochs.

Usage::

    python experiments/pilots/erasure_pilot.py RUN OUT [--variants as_run,frozen_mps,...] [--test-epochs N]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import sys
from pathlib import Path

import pandas as pd

VARIANTS = ("as_run", "frozen_mps", "frozen_ddqn", "frozen_fallback", "no_new_mps", "no_eps_boost", "greedy")
# no_interrupt and no_sharing switched off mechanisms whose switches left hmp's core in issue 29 (an MP is
# always interrupted in an uncovered state, and every MP whose set contains s receives the transition); the
# code of commit ff75e50 runs them
LEFT_THE_CORE = ("no_interrupt", "no_sharing")


def apply(agent, variant: str) -> bool:
    """Switch one mechanism off in ``agent`` (in place); returns whether the test stage explores."""
    from hmp.rl import EpsilonConfig

    if variant in LEFT_THE_CORE:
        raise SystemExit(f"variant {variant!r} left hmp's core (issue 29); the code of commit ff75e50 runs it")
    c = agent.config
    frozen = lambda schedule: dataclasses.replace(schedule, gradient_steps=0)  # noqa: E731
    if variant == "frozen_mps":
        agent.config = dataclasses.replace(c, mp_schedule=frozen(c.mp_schedule))
    elif variant == "frozen_ddqn":
        agent.config = dataclasses.replace(c, decision=c.decision.replaced({"schedule": {"gradient_steps": 0}}))
    elif variant == "frozen_fallback":
        agent.config = dataclasses.replace(c, fallback_schedule=frozen(c.fallback_schedule))
    elif variant == "no_new_mps":
        agent.manager.config = dataclasses.replace(agent.manager.config, max_mps=max(1, agent.manager.n_mps))
        agent.manager.chain.gathering = None
    elif variant == "no_eps_boost":
        no_boost = EpsilonConfig("linear", 0.0, 0.0, 1)
        agent.config = dataclasses.replace(c, decision=c.decision.replaced({"epsilon_after_new_mp": no_boost}))
    elif variant not in ("as_run", "greedy"):
        raise SystemExit(f"unknown variant {variant!r}; known: {', '.join(VARIANTS)}")
    return variant != "greedy"


class _Greedy:
    """The agent, acting without exploration while it goes on learning (variant ``greedy``)."""

    def __init__(self, agent) -> None:
        self._agent = agent

    def act(self, obs, explore: bool = True):
        return self._agent.act(obs, explore=False)

    def __getattr__(self, name):
        return getattr(self._agent, name)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--test-epochs", type=int, default=None, help="default: the profile's test stage")
    args = ap.parse_args(argv)

    import torch

    torch.set_num_threads(1)
    from hmp.env import EnvConfig, IntersectionEnv, scenario_of
    from hmp.experiments.probes import run_probes
    from hmp.experiments.profile import Profile
    from hmp.experiments.epoch import epoch_seed, run_epoch
    from hmp.hrl import HierarchicalAgent

    cfg = json.loads((args.run / "config.json").read_text())
    prof, seed = Profile.from_dict(cfg["profile"]), int(cfg["seed"])
    test_start = prof.stage_start("test")
    test = next(s for s in prof.stages if s.name == "test")
    n_test = args.test_epochs or test.epochs
    offline_end = prof.stages[[s.name for s in prof.stages].index("test") - 1].name
    ckpt = args.run / "checkpoints" / f"ckpt-{test_start:06d}" / "agent"
    before = pd.read_csv(args.run / "probes.csv")
    before = before[before["after_stage"] == offline_end].groupby("probe")["goal"].mean()
    env = IntersectionEnv(scenario=scenario_of(prof.env), presence=0.0, config=EnvConfig(max_steps=prof.max_steps))
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    try:
        for variant in args.variants.split(","):
            agent = HierarchicalAgent.load(ckpt)
            explore = apply(agent, variant)
            agent.set_stage("test")
            env.set_stage(test.presence)
            goals, mps_before = [], agent.manager.n_mps
            driver = agent if explore else _Greedy(agent)
            for k in range(n_test):
                row = run_epoch(env, driver, epoch_seed(seed, test_start + k), True, None, "mps", args.out / "x.npz")
                goals.append(row["goal"])
            probes = run_probes(env, agent, run_epoch, prof.probe_episodes, "test", test_start + n_test)
            after = pd.DataFrame(probes).groupby("probe")["goal"].mean()
            r = {"variant": variant, "test_goal": sum(goals) / len(goals), "test_first100": sum(goals[:100]) / min(100, len(goals)),
                 "mps_before": mps_before, "mps_after": agent.manager.n_mps}
            for p in before.index:
                r[f"{p}_before"], r[f"{p}_after"] = before[p], after.get(p, float("nan"))
            rows.append(r)
            pd.DataFrame(rows).to_csv(args.out / "erasure.csv", index=False)
            print(pd.DataFrame([r]).round(2).to_string(index=False), flush=True)
    finally:
        env.close()
        shutil.rmtree(args.out / "episodes", ignore_errors=True)
    print(pd.DataFrame(rows).round(2).to_string(index=False))


if __name__ == "__main__":
    sys.exit(main())
