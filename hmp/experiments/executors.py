"""Run many (method, seed) pairs: a local process pool (default) or Ray (DESIGN §6).

Each run is its own process (libsumo allows one simulation per process; torch uses one thread per
worker). A failed run is reported with its error and does not sink the sweep; rerunning the sweep with
``resume=True`` retries only what did not finish.
"""

from __future__ import annotations

import multiprocessing as mp
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

from .profile import Profile
from .runner import run_one


@dataclass(frozen=True)
class RunSpec:
    method: str
    seed: int
    run_dir: str


@dataclass
class RunResult:
    spec: RunSpec
    ok: bool
    error: str = ""
    skipped: bool = False  # finished before this sweep (with resume): kept, not run


def run_dir_for(root: Path, method: str, seed: int) -> Path:
    return Path(root) / method / f"seed{seed}"


def plan(profile: Profile, root: Path, methods: Iterable[str] | None = None, seeds: Iterable[int] | None = None) -> list[RunSpec]:
    methods = list(methods or profile.methods)
    seeds = list(range(profile.seeds)) if seeds is None else list(seeds)
    return [RunSpec(m, s, str(run_dir_for(root, m, s))) for s in seeds for m in methods]


def _split_finished(specs: list[RunSpec], resume: bool) -> tuple[list[RunResult], list[RunSpec]]:
    """With ``resume``, the runs that finished before this sweep (their ``DONE`` marker), kept as skipped
    results here, in this process, and the runs left to execute (a worker process each)."""
    skipped = [RunResult(s, True, skipped=True) for s in specs if resume and (Path(s.run_dir) / "DONE").exists()]
    finished = {r.spec for r in skipped}
    return skipped, [s for s in specs if s not in finished]


def _report(results: list[RunResult], on_result: Callable[[RunResult], None] | None) -> list[RunResult]:
    for r in results:
        if on_result:
            on_result(r)
    return results


def _execute(spec: RunSpec, profile: Profile, resume: bool, force: bool, scenario: str | None, progress_queue=None) -> RunResult:
    cont = resume and Path(spec.run_dir, "config.json").exists()
    cb = None
    if progress_queue is not None:
        cb = lambda p: progress_queue.put(p)  # noqa: E731
    try:
        run_one(spec.method, spec.seed, profile, spec.run_dir, resume=cont, force=force and not cont,
                scenario=scenario, on_epoch=cb)
        return RunResult(spec, True)
    except Exception as exc:  # reported, never fatal to the sweep
        return RunResult(spec, False, f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}")


def run_pool(specs: list[RunSpec], profile: Profile, jobs: int, resume: bool = False, force: bool = False,
             scenario: str | None = None, on_progress: Callable | None = None,
             on_result: Callable[[RunResult], None] | None = None) -> list[RunResult]:
    results, specs = _split_finished(specs, resume)  # a finished run starts no interpreter
    _report(results, on_result)
    if not specs:
        return results
    ctx = mp.get_context("spawn")  # a fresh interpreter per worker: no inherited libsumo/torch state
    manager = ctx.Manager() if on_progress else None
    queue = manager.Queue() if manager else None
    with ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=ctx, max_tasks_per_child=1) as pool:
        futures = [pool.submit(_execute, s, profile, resume, force, scenario, queue) for s in specs]
        pending = set(futures)
        while pending:
            done = [f for f in pending if f.done()]
            for f in done:
                pending.discard(f)
                r = f.result()
                results.append(r)
                if on_result:
                    on_result(r)
            if queue is not None:
                while not queue.empty():
                    on_progress(queue.get())
            if pending:
                time.sleep(0.2)
    if queue is not None:
        while not queue.empty():
            on_progress(queue.get())
        manager.shutdown()
    return results


# Ray's own default (15) for its worker processes. A local instance's workers are the sweep's runs: at 15, any
# other job on the machine starves them (docs/experiments.md, "Executors").
RAY_WORKER_NICENESS = "RAY_worker_niceness"


def start_ray(address: str | None = None, num_cpus: int | None = None) -> None:
    """Start Ray for a sweep: a local instance (``address`` None) whose workers run at the driver's priority,
    as the pool's do (``RAY_worker_niceness`` in the environment, if set, is kept), or join ``address``'s
    cluster as it is configured."""
    import os

    import ray

    env_before = os.environ.get(RAY_WORKER_NICENESS)
    if address is None and env_before is None:
        os.environ[RAY_WORKER_NICENESS] = "0"  # read by the raylet this starts, which inherits the environment
    try:
        ray.init(address=address, num_cpus=None if address else num_cpus, include_dashboard=False,
                 log_to_driver=False, ignore_reinit_error=True)
    finally:
        if env_before is None:
            os.environ.pop(RAY_WORKER_NICENESS, None)


def run_ray(specs: list[RunSpec], profile: Profile, address: str | None = None, num_cpus: int | None = None,
            resume: bool = False, force: bool = False, scenario: str | None = None,
            on_result: Callable[[RunResult], None] | None = None) -> list[RunResult]:
    try:
        import ray
    except ImportError:
        raise RuntimeError("the Ray executor needs Ray: pip install -e '.[ray]'") from None
    skipped, specs = _split_finished(specs, resume)
    _report(skipped, on_result)
    if not specs:
        return skipped
    started = False
    if not ray.is_initialized():
        start_ray(address, num_cpus)
        started = True
    try:
        remote = ray.remote(num_cpus=1, max_calls=1)(_execute)  # max_calls=1: one libsumo per worker process
        refs = {remote.remote(s, profile, resume, force, scenario): s for s in specs}
        results = skipped
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            try:
                r = ray.get(ready[0])
            except Exception as exc:  # the worker died
                r = RunResult(refs[ready[0]], False, f"ray worker failed: {exc}")
            results.append(r)
            if on_result:
                on_result(r)
        return results
    finally:
        if started:
            ray.shutdown()


__all__ = ["RunResult", "RunSpec", "plan", "run_dir_for", "run_pool", "run_ray", "start_ray"]
