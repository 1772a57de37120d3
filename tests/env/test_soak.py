"""Resets leave nothing behind (issue: determinism): a short version of `hmp bench soak`. With the old
per-speed profile cache the same 1,000 resets grew RSS by 58 MB (measured on 2026-12-15)."""

import pytest

from hmp.experiments.env_benchmarks import reset_soak


@pytest.mark.long
def test_a_thousand_resets_grow_memory_by_less_than_8_mb():
    r = reset_soak(resets=1000, warmup=200)
    assert r["growth_mb"] < 8.0, r
