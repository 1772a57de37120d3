"""What decides a learning run's floating-point results besides hmp's code and the seed.

A run is bit-for-bit repeatable on one machine (tests/experiments/test_runs.py), but its float
kernels are chosen at run time by the CPU and by the libraries: torch's vectorised ops by the CPU's
instruction set (``ATEN_CPU_CAPABILITY``), MKL's matrix products by its code branch (``MKL_CBWR``),
NumPy's by its build. A different CPU or library version therefore rounds differently from the first
gradient step on, and the run's learning diverges from a committed one although every seed is the same
(``experiments/check_reproduction.py`` measures it). :func:`numeric_environment` records these facts in
each run's ``config.json`` so that a reader can tell the two causes (code, machine) apart.
"""

from __future__ import annotations

import os
import platform
from importlib import metadata

#: Environment variables that change which float kernels torch, MKL, oneDNN and OpenMP use.
KERNEL_VARIABLES = ("ATEN_CPU_CAPABILITY", "MKL_CBWR", "MKL_ENABLE_INSTRUCTIONS", "ONEDNN_MAX_CPU_ISA",
                    "DNNL_MAX_CPU_ISA", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
#: Distributions whose version can change a run's numbers (the env's and the learners' arithmetic).
PACKAGES = ("torch", "numpy", "scipy", "scikit-learn", "libsumo", "gymnasium")


def cpu_info() -> dict:
    """The CPU from ``/proc/cpuinfo`` (model name, vendor, family, model, AVX2/AVX-512 flags), or the
    platform's processor name where there is none."""
    info = {"model_name": platform.processor() or platform.machine()}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                key = key.strip()
                if key == "model name":
                    info["model_name"] = value.strip()
                elif key in ("cpu family", "model", "vendor_id"):
                    info[key.replace(" ", "_")] = value.strip()
                elif key == "flags":
                    flags = set(value.split())
                    info["avx512f"] = "avx512f" in flags
                    info["avx2"] = "avx2" in flags
                    break
    except OSError:
        pass
    return info


def machine_line() -> str:
    """One line naming the machine a figure came from (CPU model, cores, Python, OS): the benchmarks,
    Table II's provenance and the robustness results quote it."""
    return f"{cpu_info()['model_name']}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()}"


def numeric_environment() -> dict:
    """Plain data: the CPU, torch's chosen CPU capability and thread count, the kernel-selecting
    environment variables that are set, and the versions of :data:`PACKAGES`."""
    import torch

    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "cpu": cpu_info(),
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "torch_threads": torch.get_num_threads(),
        "kernel_variables": {k: os.environ[k] for k in KERNEL_VARIABLES if k in os.environ},
        "python": platform.python_version(),
        "versions": versions,
    }


def differences(recorded: dict | None, current: dict | None = None) -> list[str]:
    """``"what: recorded -> current"`` for every fact of :func:`numeric_environment` that differs (empty
    when the same, or when nothing was recorded: runs made before hmp recorded it)."""
    if not recorded:
        return []
    current = numeric_environment() if current is None else current

    def flat(d: dict, prefix: str = "") -> dict:
        out = {}
        for k, v in d.items():
            if isinstance(v, dict):
                out.update(flat(v, f"{prefix}{k}."))
            else:
                out[f"{prefix}{k}"] = v
        return out

    a, b = flat(recorded), flat(current)
    return [f"{k}: {a.get(k)!r} -> {b.get(k)!r}" for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
