"""Issue 41's diagnostic: does flat DDPG's critic rank the causal rule's action above its actor's own?

    python experiments/critic_ranking.py RUNS_DIR [RUNS_DIR ...] [--episodes 50] [--jobs 2] [--out DIR]

For each finished flat-DDPG run under the folders that still has its checkpoints (they are not committed:
rerun a run to rank it), ``hmp.experiments.critic_ranking.rank_run`` drives ``--episodes`` episodes with the
causal rule and as many with the learner (greedy), recording both actions and the critic's value of each
in every state. Writes ``critic_ranking_seeds.csv`` (one row per run x driver x moved x passed) and
``critic_ranking.md`` (means over the runs of each variant) into ``--out`` (default
``experiments/results/learner_screen/``). It learns nothing. One fresh process per run (libsumo).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "experiments" / "results" / "learner_screen"


def variant_of(run: Path) -> str:
    """``<root>/<variant>/runs/ddpg/seed<k>`` -> ``<variant>``."""
    return run.parents[2].name


def markdown(seeds, episodes: int) -> str:
    keys = ["variant", "driver", "moved", "passed"]
    t = seeds.groupby(keys, sort=False).agg(runs=("seed", "nunique"), states=("states", "sum"), goal=("goal", "mean"),
                                            mean_gap=("mean_gap", "mean"), mean_abs_gap=("mean_abs_gap", "mean"),
                                            rule_better=("rule_better", "mean")).reset_index()
    lines = ["## Does flat DDPG's critic rank the causal rule's action above its actor's own? (issue 41)", "",
             f"Built by `python experiments/critic_ranking.py` from each run's last checkpoint: {episodes} episodes "
             "of the run's stage setting driven by the causal rule (sees the nearest), then as many driven by the "
             "learner, greedily, on seeds of their own. In every state: the gap between the actor's action and "
             "the rule's (actions in [-1, 1]: throttle > 0, brake < 0), and the share of states where the critic "
             "rates the rule's action higher, `Q(s, a_rule) > Q(s, pi(s))`. Means over the runs; `passed`: the "
             "host is past the lane-change vehicle.", "",
             "| variant | driver | cut-in moved | host passed it | runs | states | goal | mean gap pi - rule | "
             "mean abs gap | critic prefers the rule |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in t.itertuples():
        lines.append(f"| {r.variant} | {r.driver} | {'yes' if r.moved else 'no'} | {'yes' if r.passed else 'no'} | "
                     f"{r.runs} | {r.states} | {r.goal:.0%} | {r.mean_gap:+.3f} | {r.mean_abs_gap:.3f} | "
                     f"{r.rule_better:.0%} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("roots", nargs="+", type=Path)
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    if args.episodes < 1:
        print("error: --episodes must be >= 1", file=sys.stderr)
        return 2
    import pandas as pd

    from hmp.experiments.critic_ranking import rank_summary

    runs = sorted(p.parents[1] for root in args.roots for p in root.glob("**/seed*/checkpoints/LATEST")
                  if (p.parents[1] / "DONE").is_file())
    if not runs:
        print(f"error: no finished run with its checkpoints under {', '.join(map(str, args.roots))}", file=sys.stderr)
        return 2
    print(f"{len(runs)} runs to rank, {args.episodes} episodes per driver each", flush=True)
    frames, bad = [], 0
    with ProcessPoolExecutor(max_workers=max(1, args.jobs), mp_context=mp.get_context("spawn"),
                             max_tasks_per_child=1) as pool:
        futures = [pool.submit(rank_summary, str(r), args.episodes) for r in runs]
        for k, fut in enumerate(futures, 1):
            run, table, err = fut.result()
            r = Path(run)
            if table is not None:
                frames.append(table.assign(variant=variant_of(r), seed=int(r.name.removeprefix("seed"))))
            bad += bool(err)
            print(f"[{k}/{len(runs)}] {run}: {err or 'ok'}", flush=True)
    if bad:
        print(f"error: {bad} of {len(runs)} runs could not be ranked; nothing written", file=sys.stderr)
        return 1
    seeds = pd.concat(frames, ignore_index=True)
    args.out.mkdir(parents=True, exist_ok=True)
    cols = ["variant", "seed", "driver", "moved", "passed", "states", "goal", "mean_gap", "mean_abs_gap", "rule_better"]
    seeds[cols].round(6).to_csv(args.out / "critic_ranking_seeds.csv", index=False)
    (args.out / "critic_ranking.md").write_text(markdown(seeds, args.episodes))
    print(f"wrote {args.out / 'critic_ranking.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
