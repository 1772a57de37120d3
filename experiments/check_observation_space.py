"""Every observation inside the declared space (issue 27): drive seeded episodes under every background
density and count the observations outside ``observation_space``.

    python experiments/check_observation_space.py                  # 300 episodes x none, light, dense
    python experiments/check_observation_space.py --faster         # also a scenario whose traffic is faster

Each episode resets with its own seed (0, 1, ...) and holds throttle 0.5 for up to 200 steps: a host that
ignores traffic and meets it at speed, as in the issue's report. ``--faster`` derives from the default
scenario a file whose background types drive at 1.4 x the lanes' limit with SUMO's ``maxSpeed`` at 20 m/s:
its box must widen to 20 m/s for the other vehicle, and every observation must still be inside. Prints one
line per configuration (episodes, observations, violations, the fastest other vehicle seen, the box's
bound) and the machine; exits 1 if any observation is outside.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import yaml

FAST_SPEED_FACTOR = 1.4
FAST_MAX_SPEED_MPS = 20.0


def faster_scenario(directory: Path, speed_factor: float = FAST_SPEED_FACTOR,
                    max_speed_mps: float = FAST_MAX_SPEED_MPS) -> Path:
    """The default scenario with every background type faster: ``speed_factor`` x the lanes' limit, capped
    by SUMO at ``max_speed_mps`` (above the host's 12 m/s). Written to ``directory/faster.yaml``."""
    from hmp.env import DEFAULT_SCENARIO

    raw = yaml.safe_load(DEFAULT_SCENARIO.read_text())
    base = DEFAULT_SCENARIO.parent
    raw["network"] = {k: str((base / v).resolve()) for k, v in raw["network"].items()}
    for vt in raw["background"]["vtypes"].values():
        vt.update(speed_factor=speed_factor, max_speed_mps=max_speed_mps)
    path = Path(directory) / "faster.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def check(scenario, densities, episodes: int, max_steps: int) -> list[dict]:
    import gymnasium as gym

    import hmp  # noqa: F401  (registers the ids)
    from hmp.env.contracts import observation_violations

    env = gym.make("hmp/Intersection-v1", presence=1.0, **({"scenario": str(scenario)} if scenario else {}))
    rows = []
    try:
        u = env.unwrapped
        for density in densities:
            t0 = time.perf_counter()
            rep = observation_violations(u, range(episodes), max_steps=max_steps, background=density)
            rows.append({"scenario": Path(scenario).name if scenario else "intersection-v1.yaml",
                         "background": density, "episodes": episodes, "observations": rep.checked,
                         "violations": len(rep.violations), "fastest_other_mps": float(rep.max_seen[7]),
                         "box_other_mps": float(u.observation_space.high[7]),
                         "first": rep.violations[0] if rep.violations else None,
                         "wall_s": time.perf_counter() - t0})
    finally:
        env.close()
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--max-steps", type=int, default=200)
    ap.add_argument("--background", default="none,light,dense", help="comma-separated densities")
    ap.add_argument("--faster", action="store_true", help="also check the faster-traffic scenario")
    args = ap.parse_args(argv)
    from hmp.experiments.numerics import machine_line

    densities = [d.strip() for d in args.background.split(",") if d.strip()]
    rows = check(None, densities, args.episodes, args.max_steps)
    if args.faster:
        with tempfile.TemporaryDirectory() as d:
            rows += check(faster_scenario(Path(d)), densities, args.episodes, args.max_steps)
    for r in rows:
        print(f"{r['scenario']} background={r['background']}: {r['episodes']} episodes, {r['observations']} "
              f"observations, {r['violations']} outside the space; fastest other vehicle "
              f"{r['fastest_other_mps']:.2f} m/s (box {r['box_other_mps']:.1f}); {r['wall_s']:.1f} s"
              + (f"; first: {r['first']}" if r["first"] else ""))
    print(machine_line())
    return 1 if any(r["violations"] for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
