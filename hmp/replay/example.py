"""Record an example episode (no model): a traffic-blind host that holds 5 m/s, as in ``hmp demo``.

``python -m hmp.replay.example OUT.npz [--seed 26] [--subtasks left_turn] [--env hmp/Intersection-v0]`` writes
the episode file used for ``docs/replay.png`` (seed 26: the oncoming left_turn vehicle crosses 4.5 m in front
of the turning host, which still reaches the goal, 340 steps). That picture was made on scenario v0
(``hmp/Intersection-v0``, position triggers), the example's scenario; on v1, the default of the runs since,
the same seed's left_turn vehicle is triggered by time and hits the blind host at step 174::

    python -m hmp.replay.example /tmp/ep.npz
    hmp replay /tmp/ep.npz --screenshot /tmp/frames --follow --start 178 --end 178
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .episode import EpisodeRecord
from .recorder import EpisodeRecorder


EXAMPLE_ENV = "hmp/Intersection-v0"  # the scenario docs/replay.png was made on (module docstring)


def record_blind_host(seed: int = 26, subtasks: tuple[str, ...] = ("left_turn",), move_probability: float = 1.0,
                      max_steps: int | None = None, method: str = "blind-5mps",
                      env_id: str | None = EXAMPLE_ENV) -> EpisodeRecord:
    """One episode of the traffic-blind 5 m/s host with ``subtasks`` present and moving (libsumo env,
    closed before returning) on the scenario of ``env_id`` (None: the default, v1)."""
    from hmp.env import IntersectionEnv, scenario_of

    env = IntersectionEnv(scenario=None if env_id is None else scenario_of(env_id), presence=1.0,
                          move_probability=move_probability)
    try:
        env.set_stage({n: float(n in subtasks) for n in env.subtask_names})
        rec = EpisodeRecorder()
        obs, _ = env.reset(seed=seed)
        rec.start(env, seed, method)
        k = 0
        while max_steps is None or k < max_steps:
            action = [min(1.0, max(-1.0, (5.0 - float(obs[3])) / 0.5))]
            obs, r, term, trunc, info = env.step(action)
            rec.record(env, action, r, info, terminated=term, truncated=trunc)
            k += 1
            if term or trunc:
                break
        return rec.finish()
    finally:
        env.close()


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--seed", type=int, default=26)
    ap.add_argument("--subtasks", nargs="*", default=["left_turn"])
    ap.add_argument("--env", default=EXAMPLE_ENV, help=f"the scenario's Gymnasium id (default {EXAMPLE_ENV})")
    a = ap.parse_args(argv)
    rec = record_blind_host(a.seed, tuple(a.subtasks), env_id=a.env)
    rec.save(a.out)
    print(f"{a.out}: {rec.n_steps} steps, {rec.outcome()}")


if __name__ == "__main__":  # pragma: no cover
    main()
