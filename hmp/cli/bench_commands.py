"""The ``hmp bench`` commands: each prints its figure and the machine it ran on (quoted in the README and
docs/benchmarks.md with the command). The benchmarks themselves are :mod:`hmp.experiments.env_benchmarks`
(torch-free) and :mod:`hmp.experiments.learner_benchmarks`; each command imports its module when it runs,
so that ``hmp --help`` loads neither SUMO nor torch."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from hmp.experiments.numerics import machine_line

from .errors import fail, user_errors

bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks: print a figure and the machine it ran on.")


@bench_app.command("env")
def bench_env(steps: int = typer.Option(50_000, min=100, help="Env steps to time."),
              seed: int = typer.Option(0),
              background: Optional[str] = typer.Option(None, help="Also time this density of SUMO's own background "
                                                                  "traffic (light, dense), after the figure without."),
              backend: str = typer.Option("libsumo", help="SUMO backend: libsumo, or traci (then timed after "
                                                          "libsumo, on the same steps, both printed).")):
    """Env steps/s with random actions and all three subtasks present (one core); with --background the
    same with SUMO's own traffic, printed beside the figure without it; with --backend traci each figure
    through TraCI too, beside libsumo's."""
    from hmp.experiments.env_benchmarks import env_throughput
    from hmp.sumo import BACKENDS

    if backend not in BACKENDS:
        fail(f"--backend {backend!r}: choose one of {list(BACKENDS)}")
    backends = ["libsumo"] if backend == "libsumo" else ["libsumo", backend]
    densities = [None] + ([background] if background not in (None, "none") else [])
    try:
        runs = [env_throughput(steps, seed, background=bg, backend=b) for bg in densities for b in backends]
    except user_errors() as exc:
        fail(str(exc))
    for r in runs:
        bg = ("no background traffic" if r["background"] == "none" else
              f"background {r['background']} (mean {r['mean_background_vehicles']:.1f} SUMO vehicles)")
        via = "" if len(backends) == 1 else f"{r['backend']:<7}  "
        typer.echo(f"env throughput: {via}{r['steps_per_s']:,.0f} steps/s ({r['steps']} steps, {r['episodes']} "
                   f"resets, {r['seconds']:.2f} s), all three subtasks present, random actions, {bg}")
    typer.echo(f"machine: {machine_line()}")


@bench_app.command("learn")
def bench_learn(steps: int = typer.Option(2000, min=100, help="Timed learning steps per contender (after a warm-up)."),
                rounds: int = typer.Option(5, min=1, help="Interleaved timing rounds (medians are reported)."),
                seed: int = typer.Option(0)):
    """One env step + one DDPG update, beside the bare update, Stable-Baselines3's DDPG (same nets) and hmp's
    TD3 (its step and its bare update)."""
    from hmp.experiments.learner_benchmarks import learning_step

    r = learning_step(steps, seed=seed, rounds=rounds)
    typer.echo(f"hmp env step + DDPG update : {r['hmp_steps_per_s']:7.1f} steps/s ({r['hmp_step_ms']:.2f} ms)")
    typer.echo(f"(a) bare DDPG update       : {r['bare_updates_per_s']:7.1f} updates/s ({r['bare_update_ms']:.2f} ms)"
               f"  -> hmp is {100 * r['hmp_vs_bare']:.0f}% of it")
    typer.echo(f"(b) Stable-Baselines3 DDPG : {r['sb3_steps_per_s']:7.1f} steps/s ({r['sb3_step_ms']:.2f} ms)"
               f"  -> hmp is {r['hmp_vs_sb3']:.2f}x")
    typer.echo(f"hmp + TensorBoard logging  : {1e3 / r['tb_step_ms']:7.1f} steps/s ({r['tb_step_ms']:.2f} ms)"
               f"  -> {100 * r['tb_slowdown']:+.1f}% (noise of the rounds)")
    typer.echo(f"TensorBoard logging alone  : {r['log_us_per_step']:7.1f} us per env step = "
               f"{100 * r['log_share']:.2f}% of the hmp step (target <= 2%)")
    typer.echo(f"hmp env step + TD3 update  : {1e3 / r['td3_step_ms']:7.1f} steps/s ({r['td3_step_ms']:.2f} ms)"
               f"  -> {r['td3_vs_ddpg_step']:.2f}x the DDPG step's time")
    typer.echo(f"(c) bare TD3 update        : {1e3 / r['td3_bare_update_ms']:7.1f} updates/s "
               f"({r['td3_bare_update_ms']:.2f} ms)  -> {r['td3_vs_ddpg_update']:.2f}x the bare DDPG update's time")
    typer.echo(f"lean path vs the pinned reference (autograd + Adam.step, same process, bit-identical): "
               f"DDPG update {r['lean_update']:.3f}x, DDPG env step + update {r['lean_step']:.3f}x, "
               f"TD3 update {r['lean_td3_update']:.3f}x, TD3 env step + update {r['lean_td3_step']:.3f}x faster")
    for name, label in (("bare", "(a)"), ("bare_ref", "(a) ref"), ("hmp", "hmp"), ("hmp_ref", "hmp ref"),
                        ("tb", "tb "), ("sb3", "(b)"), ("td3_bare", "(c)"), ("td3_bare_ref", "(c) ref"),
                        ("td3", "td3"), ("td3_ref", "td3 ref")):
        if name in r["per_round"]:
            typer.echo(f"  {label} ms per round: " + " ".join(f"{x:.2f}" for x in r["per_round"][name]))
    typer.echo(f"medians of {r['rounds']} interleaved rounds of {r['block']} steps; networks: actor/critic 400-300, "
               "batch 64, one update per env step, one thread, all subtasks present")
    typer.echo(f"machine: {machine_line()}")


@bench_app.command("stage0")
def bench_stage0(epochs: int = typer.Option(80, min=1, help="Learning epochs on the empty road."),
                 episodes: int = typer.Option(20, min=1, help="Greedy episodes after training."),
                 seed: int = typer.Option(0), method: str = typer.Option("mps", help="mps, ddpg or qlearning"),
                 then: int = typer.Option(0, min=0, help="Then N more epochs unchanged and N with the lane-change "
                                                         "subtask on, counting the MPs the manager creates.")):
    """Stage 0 check: learn on the empty road, then drive greedily; goal rate, speed and MPs."""
    from hmp.experiments.learner_benchmarks import stage0_check

    def show(ep, info, m):
        if (ep + 1) % 10 == 0:
            typer.echo(f"  epoch {ep + 1}: {'goal' if info['goal'] else 'no goal'}, steps {info['step']}, "
                       f"MPs {m.get('n_mps', 0)}", err=True)

    r = stage0_check(epochs, episodes, seed, method, show, then)
    typer.echo(f"stage 0, {method}, seed {seed}: {r['train_epochs']} learning epochs in {r['train_seconds']:.0f} s "
               f"(goal in {100 * r['train_goal_rate']:.0f}% of them); MPs {r['n_mps']}, chain covers start: "
               f"{r['chain_complete']}")
    typer.echo(f"greedy: goal in {100 * r['eval_goal_rate']:.0f}% of {episodes} episodes, mean speed "
               f"{r['eval_mean_speed_mps']:.2f} m/s, mean {r['eval_mean_steps']:.0f} steps")
    if then:
        typer.echo(f"MP manager: after stage 0 {r['mps_after_stage0']} MPs (DDQN {r['ddqn_after_stage0']} outputs); "
                   f"+{then} epochs unchanged: {r['mps_after_unchanged']} MPs (DDQN {r['ddqn_after_unchanged']}); "
                   f"+{then} epochs with lane_change on: {r['mps_after_lane_change']} MPs "
                   f"(DDQN {r['ddqn_after_lane_change']})")
    typer.echo(f"machine: {machine_line()}")


@bench_app.command("calibrate")
def bench_calibrate(episodes: int = typer.Option(400, min=10, help="Episodes per driver (the same seeds for each)."),
                    scenario: Optional[str] = typer.Option(None, help="Scenario YAML (default: hmp/Intersection-v1).")):
    """Scenario calibration: blind cruise at 2-5 m/s and the privileged yielding rule on the test-stage
    setting, against the targets the benchmark must meet (README, "Scenario v1")."""
    from hmp.experiments.env_benchmarks import calibration_checks, scenario_calibration

    try:
        rows = scenario_calibration(episodes, scenario=scenario)
    except user_errors() as exc:
        fail(str(exc))
    names = [k[:-len("_conflict")] for k in rows[0] if k.endswith("_conflict")]
    typer.echo(f"test-stage setting (each subtask present w.p. 0.5, moving w.p. 0.5), {episodes} episodes per driver; "
               f"no moving vehicle in {100 * rows[0]['no_moving_vehicle']:.0f}% of them")
    typer.echo(f"{'driver':<21} {'goal':>5} {'coll.':>6} {'t-out':>6} {'speed':>6} {'return':>7}  "
               + "  ".join(f"{n + ' conflict':>20}" for n in names))
    for r in rows:
        typer.echo(f"{r['driver']:<21} {100 * r['goal']:4.0f}% {100 * r['collision']:5.0f}% {100 * r['timeout']:5.0f}% "
                   f"{r['mean_speed_mps']:6.2f} {r['mean_return']:7.1f}  "
                   + "  ".join(f"{100 * r[n + '_conflict']:9.0f}% of {r[n + '_met']:>4} met" for n in names))
    typer.echo("conflict: collided with that subtask's vehicle, among the episodes in which it moved and the host met it")
    ok = True
    for label, passed in calibration_checks(rows):
        ok &= passed
        typer.echo(f"  [{'ok' if passed else 'FAIL'}] {label}")
    typer.echo(f"machine: {machine_line()}")
    if not ok:
        raise typer.Exit(1)


@bench_app.command("membership")
def bench_membership(run: Path = typer.Argument(..., help="A finished MP run with its policy/ (e.g. "
                                                          "experiments/results/runs/mps/seed1)."),
                     episodes: int = typer.Option(6, min=1, help="Greedy episodes whose states are timed."),
                     rounds: int = typer.Option(3, min=1, help="Timings of each path, alternating.")):
    """The MP library's per-step membership test: one decision per MP against the one-pass stack."""
    from hmp.experiments.learner_benchmarks import mp_membership

    try:
        r = mp_membership(run, episodes, rounds)
    except user_errors() as exc:
        fail(str(exc))
    fmt = lambda xs: ", ".join(f"{x:.0f}" for x in xs)  # noqa: E731
    typer.echo(f"{r['mps']} MPs, {r['support_vectors']} support vectors, {r['states']} states: one decision per MP "
               f"{fmt(r['per_mp_us'])} us/state; one pass {fmt(r['stacked_us'])} us/state; "
               f"{'the same sets at every state' if r['same'] else 'DIFFERENT sets'}; acting step "
               f"(policy + env) {r['acting_ms_per_step']:.2f} ms")
    typer.echo(f"machine: {machine_line()}")
    if not r["same"]:
        raise typer.Exit(1)


@bench_app.command("soak")
def bench_soak(resets: int = typer.Option(10_000, min=10, help="Resets to time after the warm-up."),
               warmup: int = typer.Option(500, min=0, help="Resets before the first reading."),
               background: Optional[str] = typer.Option(None, help="With SUMO's own background traffic (light, "
                                                                   "dense): also check that one episode's traffic "
                                                                   "is the same after all the resets.")):
    """Memory growth over many resets (3 random steps each, every subtask present and moving)."""
    from hmp.experiments.env_benchmarks import reset_soak

    try:
        r = reset_soak(resets, warmup, background=background)
    except user_errors() as exc:
        fail(str(exc))
    typer.echo(f"{resets} resets after {warmup} warm-up: RSS {r['rss_before_mb']:.1f} -> {r['rss_after_mb']:.1f} MB, "
               f"growth {r['growth_mb']:.1f} MB ({r['seconds']:.0f} s, {1e3 * r['seconds'] / resets:.1f} ms per reset "
               f"with its 3 steps), background {r['background']}")
    if r["same_traffic"] is not None:
        typer.echo(f"the same seed's episode before and after them, every vehicle's pose for 100 steps: "
                   f"{'identical' if r['same_traffic'] else 'DIFFERENT'}")
    typer.echo(f"machine: {machine_line()}")
