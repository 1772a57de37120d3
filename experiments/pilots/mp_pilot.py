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

HERE = Path(__file__).resolve().parent

# rest-grow-shared-critic-4, the best variant (2026-12-17), which later variants extend; the profile
# experiments/profiles/mps-shared-critic.yaml runs the same settings through the full schedule
RSC4 = {"mp_critic": "fallback", "fallback_update_mode": "always", "update_every_steps": 4,
        "manager": {"novelty_cooldown_episodes": 80, "grow_radius": 2.0}}

VARIANTS: dict[str, dict] = {
    "current": {},  # hmp's defaults when the pilot was written (2026-12-15)
    # novelty MPs run while their situation lasts, with a K that spans it, and grow before a new one starts
    "situation": {"manager": {"novelty_termination": "situation", "novelty_k_steps": 400, "grow_radius": 1.0}},
    # ... a new MP rests the novelty test 30 episodes (it grows first), a wider growth radius, and every
    # layer learns every 4 env steps (flat DDPG's rate) or every 8 (hmp's default)
    "situation-rest-grow-4": {"manager": {"novelty_termination": "situation", "novelty_k_steps": 400, "grow_radius": 2.0,
                                          "novelty_cooldown_episodes": 30}, "update_every_steps": 4},
    "situation-rest-grow-8": {"manager": {"novelty_termination": "situation", "novelty_k_steps": 400, "grow_radius": 2.0,
                                          "novelty_cooldown_episodes": 30}},
    # ... and the classifiers see the host's position at 30 m per unit instead of 10 m
    "situation-coarse": {"manager": {"novelty_termination": "situation", "novelty_k_steps": 400, "grow_radius": 1.0},
                         "chain": {"features": {"pos_scale_m": 30.0}}},
    # Protect what is learned (2026-12-15, after the v1 sweep): an MP's replay memory holds only its own
    # executions (share_transitions off), so later stages' fallback data cannot retrain it ...
    "own-data": {"share_transitions": False},
    # ... and the library keeps room for the later subtasks: after each new MP the novelty test rests 80
    # episodes (at most about 3 new MPs in a 250-epoch stage), and uncovered states near a novelty MP's
    # positives grow it instead of starting another
    "own-data-rest-grow": {"share_transitions": False,
                           "manager": {"novelty_cooldown_episodes": 80, "grow_radius": 2.0}},
    # ... with every layer learning every 4 env steps, as flat DDPG does (are the MPs under-trained?)
    "own-data-rest-grow-4": {"share_transitions": False, "update_every_steps": 4,
                             "manager": {"novelty_cooldown_episodes": 80, "grow_radius": 2.0}},
    # The small library, with MPs that learn from all the data: each MP's DDPG samples the fallback's
    # memory of every step (is it the MPs' narrow data that makes them drive worse than the fallback?)
    "rest-grow-all-data": {"mp_replay": "fallback",
                           "manager": {"novelty_cooldown_episodes": 80, "grow_radius": 2.0}},
    # The small library, with MPs whose actors ascend the fallback's critic (learned from every step, and
    # trained on every learning step): is it the MPs' own critics, learned from narrow data, that make
    # them drive worse than the fallback? (2026-12-17)
    "rest-grow-shared-critic": {"mp_critic": "fallback", "fallback_update_mode": "always",
                                "manager": {"novelty_cooldown_episodes": 80, "grow_radius": 2.0}},
    # ... learning every 4 env steps, flat DDPG's rate (the shared critic then learns as often as DDPG's)
    "rest-grow-shared-critic-4": RSC4,
    # ... and the shared critic alone, with hmp's default library (no rest, no growth): which of the two helps?
    "shared-critic": {"mp_critic": "fallback", "fallback_update_mode": "always"},
    # The best so far (rest-grow-shared-critic-4), and a running MP hands over when it leaves its own
    # initiation set for a state another MP covers: in its pilots (seeds 0-1) the MPs drove the left-turn
    # probe worse than their own fallback (70% against 100%; fallback_only.py, probe seeds), and an MP
    # whose termination set is not reached drives on through situations other MPs were made for
    # (2026-12-17)
    "rsc4-handover": {**RSC4, "interrupt_outside_own": True},
    # The best so far, and an MP's policy learns only in the stage it was created in, frozen after: with the
    # MPs' policies frozen, erasure_pilot.py's rerun of the test stage kept the left turn and the U-turn at
    # 100% where the run lost 33-43 points; here they freeze at their stage's end, not at the test's start,
    # so the later subtasks' stages cannot erode them either (2026-12-17)
    "rsc4-own-stage": {**RSC4, "mp_learning": "own_stage"},
    # The best so far, and the shared critic values the hierarchy, not the fallback: its target at s' takes
    # the action of whoever drives there (the running MP, or the DDQN's greedy MP), so the MPs' actors ascend
    # the value of the policy that actually drives three quarters of the steps (2026-12-17)
    "rsc4-hier-critic": {**RSC4, "critic_next_action": "hierarchy"},
    # The best so far, with the MPs' actors and the DDQN learning at half its rate (every 8 env steps) while
    # the fallback, whose critic the MPs ascend, keeps flat DDPG's 4: is the shared critic's rate what made
    # rest-grow-shared-critic-4 better than -shared-critic, and can the variant's run then cost what a DDPG
    # run does (issue 12, condition 6; its MP actor steps and DDQN updates took a third of the time)?
    "rsc4-upper-8": {**RSC4, "mp_update_every_steps": 8, "ddqn_update_every_steps": 8},
    # The best so far, and a new MP's raised exploration tries that MP where it is available instead of
    # drawing among all the MPs: every new MP (1-4 of them in the test stage of the mps-shared-critic runs)
    # raised the DDQN's epsilon to 0.5 for 500 decisions, re-randomising the choices among MPs that
    # already worked (issue 12: "exploration after the switch ... must not re-randomise choices among MPs
    # that already work") (2026-12-17)
    "rsc4-try-new": {**RSC4, "new_mp_exploration": "newest"},
    # The best so far, and two classifiers per MP (Bagaria et al., IJCAI 2021): the one-class SVM stays the
    # pessimistic set others chain to, and a two-class SVM of positives against negatives, refit every 10
    # executions for the MP's whole life, widens where the MP may execute; coverage and the novelty test
    # use the wider sets (issue 12, "Break the narrow-set circle") (2026-12-17)
    "rsc4-two-class": {**RSC4, "chain": {"initiation": "two_class"}},
    # The best so far, and situation features: while a real vehicle is within 20 m the classifiers do not
    # see the host's position (all of it within 20 m, none of it beyond 40 m), so a novelty MP's set is
    # where a vehicle is and how it moves relative to the host, wherever along the route that happens, and
    # the chain's empty-road sets are as before (issue 12, "Situation features") (2026-12-17)
    "rsc4-situation-pos": {**RSC4, "chain": {"features": {"position_off_within_m": 20.0, "position_on_beyond_m": 40.0}}},
}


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


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variant", choices=sorted(VARIANTS))
    ap.add_argument("out", type=Path)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--method", default="mps", choices=["mps", "ddpg"])
    ap.add_argument("--profile", default=str(HERE / "v1_pilot.yaml"))
    ap.add_argument("--against-dir", type=Path, default=HERE.parent / "results" / "pilots",
                    help="the pilot summaries (the DDPG pilot's among them) to compare this run with")
    args = ap.parse_args(argv)
    prof = load_profile(args.profile)
    factory = None
    if args.method == "mps":
        cfg = config_replace(HierarchicalConfig(), VARIANTS[args.variant], "variant")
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
