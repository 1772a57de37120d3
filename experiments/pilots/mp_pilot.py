"""Pilot of an MP-manager variant on scenario v1 (issue 12): one seed through ``v1_pilot.yaml`` (the whole
protocol, shortened), then a summary: MPs and when they were added, the retention matrix from the probes
(goal % of each probe after each learning stage), the test stage's first 100 epochs, the evaluation, and
who drove the recorded evaluation episodes (an MP or the fallback).

A variant is a set of ``HierarchicalConfig`` overrides (``VARIANTS``); ``--method ddpg`` runs flat DDPG
through the same schedule for comparison. Never read the evaluation epochs to choose a variant: the
probes and the test stage are what a pilot compares (the evaluation epochs are printed for the record).

After the summary, the variant against the flat-DDPG pilot on paired seeds (``compare.py``: seed s of
both, P(variant > DDPG) over the seeds with its interval, the verdict and the paired power statement),
from the summaries in ``--against-dir`` (default ``experiments/results/pilots``) with this run's in place
of its seed's. The rule a pilot decides by is fixed before it runs: ``../results/pilots/README.md``,
"How a pilot decides".

Usage (repository root, with the venv)::

    python experiments/pilots/mp_pilot.py VARIANT OUT [--seed 0] [--method mps|ddpg] [--against-dir DIR]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from hmp.config import config_replace
from hmp.experiments.profile import load_profile
from hmp.experiments.runner import run_one
from hmp.hrl import HierarchicalAgent, HierarchicalConfig
from hmp.hrl.agent_config import upgrade_saved_config

HERE = Path(__file__).resolve().parent

# Every layer learning every 4 env steps, flat DDPG's rate (hmp's default is 8)
EVERY_4 = {"fallback_schedule": {"train_every_steps": 4}, "mp_schedule": {"train_every_steps": 4},
           "ddqn_schedule": {"train_every_steps": 4}}

# rest-grow-shared-critic-4, the best variant (2026-12-17), which later variants extend; the profile
# experiments/profiles/mps-shared-critic.yaml runs the same settings through the full schedule
RSC4 = {"mp_critic": "fallback", "fallback_update_mode": "always", **EVERY_4,
        "manager": {"novelty_cooldown_episodes": 80, "grow_radius": 2.0}}

VARIANTS: dict[str, dict] = {
    "current": {},  # hmp's defaults when the pilot was written (2026-12-15)
    # The small library: after each new MP the novelty test rests 80 episodes (at most about 3 new MPs in a
    # 250-epoch stage), and uncovered states near a novelty MP's positives grow it instead of starting another;
    # the MPs' actors ascend the fallback's critic (learned from every step, and trained on every learning
    # step): is it the MPs' own critics, learned from narrow data, that make them drive worse than the
    # fallback? (2026-12-17)
    "rest-grow-shared-critic": {"mp_critic": "fallback", "fallback_update_mode": "always",
                                "manager": {"novelty_cooldown_episodes": 80, "grow_radius": 2.0}},
    # ... learning every 4 env steps, flat DDPG's rate (the shared critic then learns as often as DDPG's)
    "rest-grow-shared-critic-4": RSC4,
    # ... and the shared critic alone, with hmp's default library (no rest, no growth): which of the two helps?
    "shared-critic": {"mp_critic": "fallback", "fallback_update_mode": "always"},
    # The best so far, with the MPs' actors and the DDQN learning at half its rate (every 8 env steps) while
    # the fallback, whose critic the MPs ascend, keeps flat DDPG's 4: is the shared critic's rate what made
    # rest-grow-shared-critic-4 better than -shared-critic, and can the variant's run then cost what a DDPG
    # run does (issue 12, condition 6; its MP actor steps and DDQN updates took a third of the time)?
    "rsc4-upper-8": {**RSC4, "mp_schedule": {"train_every_steps": 8}, "ddqn_schedule": {"train_every_steps": 8}},
    # Critic-guided reuse (issue 30, design 1; 2026-12-18, not yet run): the best so far, and when nothing runs
    # the fallback's critic chooses among the fallback and the available MPs (generalised policy improvement),
    # so an MP drives only where the critic values its action above the fallback's; the profile
    # experiments/profiles/mps-critic-reuse.yaml runs it through the full schedule
    "critic-reuse": {**RSC4, "decision": "critic"},
    # ... and a running MP yields where another candidate beats it in the critic by more than 1.0 (design 3;
    # the margin is a choice made before any run: about 1% of a successful episode's return of ~100-250)
    "critic-reuse-yield": {**RSC4, "decision": "critic", "interrupt_margin": 1.0},
    # ... and the whole of design 1: where an MP's action beats the fallback's by more than 1.0 in the critic
    # (the yield margin's reasoning), the fallback's updates pull it there with TD3+BC's balance (weight 0.4);
    # fixed on 2026-12-18 before any run of it
    "critic-reuse-clone": {**RSC4, "decision": "critic", "cloning_margin": 1.0, "cloning_weight": 0.4},
    # ... and instead of cloning, issue 30's design 2: at each stage's end the MPs created in it are fitted to
    # what worked in their memories (advantage-weighted regression in the fallback's critic, 500 steps, beta 1,
    # weights capped at 20: Peng et al.'s cap) and then frozen, while the fallback learns on; fixed on
    # 2026-12-18 before any run of it
    "critic-reuse-fit": {**RSC4, "decision": "critic", "mp_fit": "awr"},
}

# Variants whose mechanism left hmp's core in issue 29 (experiments/results/pilots/README.md, "Variants that
# left the core"): the code of commit LEFT_AT runs each of them with this script; their summaries stay
# committed beside this file's
LEFT_AT = "ff75e50"
LEFT_THE_CORE = ("situation", "situation-rest-grow-4", "situation-rest-grow-8", "situation-coarse", "own-data",
                 "own-data-rest-grow", "own-data-rest-grow-4", "rest-grow-all-data", "rsc4-handover",
                 "rsc4-own-stage", "rsc4-hier-critic", "rsc4-try-new", "rsc4-two-class", "rsc4-situation-pos")


def summary(run: Path) -> str:
    from hmp.analysis.drivers import driver_shares

    d = pd.read_csv(run / "metrics.csv")
    lines = []
    if "n_mps" in d and d["n_mps"].max() > 0:
        ch = d[d["n_mps"].diff().fillna(d["n_mps"]) != 0]
        lines.append(f"MPs: {int(d['n_mps'].max())}; added at " + ", ".join(
            f"{e} ({s[:6]}:{n})" for e, s, n in zip(ch["epoch"], ch["stage"], ch["n_mps"])))
    p = pd.read_csv(run / "probes.csv")
    m = p.pivot_table(index="after_stage", columns="probe", values="goal", aggfunc="mean", sort=False)
    lines.append("probe goal % after each stage:\n" + (100 * m).round(0).to_string())
    t = d[d["stage"] == "test"]
    lines.append(f"test: first 100 goal {t.goal.head(100).mean():.0%} return {t['return'].head(100).mean():.1f}; "
                 f"last 100 goal {t.goal.tail(100).mean():.0%}; all {len(t)} goal {100 * t.goal.mean():.1f}%")
    ev = d[d["stage"] == "eval"]
    lines.append(f"eval ({len(ev)}): goal {ev.goal.mean():.0%} collision {ev.collision.mean():.0%} "
                 f"speed {ev.mean_speed_mps.mean():.2f} return {ev['return'].mean():.1f}")
    dr = driver_shares([run])
    if not dr.empty:
        steps, fb = dr["steps"].sum(), dr["fallback_steps"].sum()
        veh, fbv = dr["vehicle_steps"].sum(), dr["fallback_vehicle_steps"].sum()
        lines.append(f"recorded eval episodes: MPs drove {1 - fb / steps:.0%} of {steps} steps and "
                     f"{1 - fbv / max(veh, 1):.0%} of the {veh} with a vehicle nearest")
    wall = pd.read_csv(run / "timing.csv")["wall_s"].sum() + pd.read_csv(run / "probe_timing.csv")["wall_s"].sum()
    lines.append(f"wall {wall / 60:.1f} min")
    return "\n".join(lines)


def variant_config(name: str) -> HierarchicalConfig:
    """The variant's settings: hmp's defaults with its overrides, read as they were written (the DDQN's
    schedule beside the others', before issue 43: ``upgrade_saved_config``)."""
    return config_replace(HierarchicalConfig(), upgrade_saved_config(VARIANTS[name], "variant"), "variant")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variant", choices=sorted(VARIANTS) + sorted(LEFT_THE_CORE))
    ap.add_argument("out", type=Path)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--method", default="mps", choices=["mps", "ddpg"])
    ap.add_argument("--profile", default=str(HERE / "v1_pilot.yaml"))
    ap.add_argument("--against-dir", type=Path, default=HERE.parent / "results" / "pilots",
                    help="the pilot summaries (the DDPG pilot's among them) to compare this run with")
    args = ap.parse_args(argv)
    if args.variant in LEFT_THE_CORE:
        raise SystemExit(f"variant {args.variant!r} left hmp's core (issue 29); run it with the code of commit "
                         f"{LEFT_AT}: git worktree add /tmp/hmp-{LEFT_AT} {LEFT_AT}")
    prof = load_profile(args.profile)
    factory = None
    if args.method == "mps":
        cfg = variant_config(args.variant)
        factory = lambda env, seed: HierarchicalAgent.from_env(env, cfg, seed)  # noqa: E731
    run_one(args.method, args.seed, prof, args.out, force=True, agent_factory=factory)
    print(f"{args.method} variant {args.variant}, seed {args.seed}")
    text = summary(args.out)
    print(text)
    if args.method == "mps":
        print("\n" + against_ddpg(args.variant, args.seed, text, args.against_dir))


def against_ddpg(variant: str, seed: int, text: str, directory: Path) -> str:
    """This run (its summary ``text``) and the committed summaries of ``variant`` against the DDPG pilot's,
    on paired seeds (``compare.py``)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("compare", HERE / "compare.py")
    cmp = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cmp)
    seeds = sorted({int(f.stem.rpartition("_seed")[2]) if "_seed" in f.stem else 0
                    for f in directory.glob("mp_pilot_*.txt")} | {seed})
    df = cmp.table([variant, "ddpg"], seeds, directory)
    df = df[~((df.variant == variant) & (df.seed == seed))] if len(df) else df
    df = pd.concat([df, pd.DataFrame([{"variant": variant, "seed": seed, **cmp.parse(text)}])], ignore_index=True)
    return cmp.paired_report(cmp.paired(df, "ddpg"), "ddpg")


if __name__ == "__main__":
    sys.exit(main())
