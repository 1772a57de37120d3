"""Benchmarks that print their figure and name the machine (quoted in the README with the command)."""

from __future__ import annotations

import os
import platform
import time


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()}"


def env_throughput(steps: int = 50_000, seed: int = 0, presence: float = 1.0) -> dict:
    """Env steps/s with uniform random actions, all subtasks present, resets included, one process."""
    import numpy as np

    from hmp.env import IntersectionEnv

    env = IntersectionEnv(presence=presence)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (steps, 1)).astype(np.float32)
    env.reset(seed=seed)
    episodes = 0
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
            episodes += 1
    dt = time.perf_counter() - t0
    env.close()
    return {"steps": steps, "episodes": episodes, "seconds": dt, "steps_per_s": steps / dt}
