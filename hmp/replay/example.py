"""Record an example episode (no model): a traffic-blind host that holds 5 m/s, as in ``hmp demo``.

``python -m hmp.replay.example OUT.npz [--seed 26] [--subtasks left_turn]`` writes the episode file used for
``docs/replay.png`` (seed 26: the oncoming left_turn vehicle crosses 4.5 m in front of the turning host,
which still reaches the goal)::

    python -m hmp.replay.example /tmp/ep.npz
    hmp replay /tmp/ep.npz --screenshot /tmp/frames --follow --start 178 --end 178
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .episode import EpisodeRecord
from .recorder import EpisodeRecorder


def record_blind_host(seed: int = 26, subtasks: tuple[str, ...] = ("left_turn",), move_probability: float = 1.0,
                      max_steps: int | None = None, method: str = "blind-5mps") -> EpisodeRecord:
    """One episode of the traffic-blind 5 m/s host with ``subtasks`` present and moving (libsumo env,
    closed before returning)."""
    from hmp.env import IntersectionEnv

    env = IntersectionEnv(presence=1.0, move_probability=move_probability)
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
    a = ap.parse_args(argv)
    rec = record_blind_host(a.seed, tuple(a.subtasks))
    rec.save(a.out)
    print(f"{a.out}: {rec.n_steps} steps, {rec.outcome()}")


if __name__ == "__main__":  # pragma: no cover
    main()
