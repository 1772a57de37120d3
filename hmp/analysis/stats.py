"""Statistics that can separate learners (issue 28): the aggregates of Agarwal et al., "Deep RL at the Edge
of the Statistical Precipice" (NeurIPS 2021), and a power statement.

The definitions are rliable's (``rliable.metrics``, ``rliable.library``, version 1.2.0), computed here with
SciPy: rliable's bootstrap needs ``arch`` < 8, whose releases do not import with pandas 3 (hmp's), so
rliable is not a dependency. hmp has one task (the evaluation setting), so a score matrix is one column
and rliable's *stratified* bootstrap (runs resampled within each task) is the bootstrap over runs.

- **IQM**: the 25% trimmed mean of the runs' scores (``scipy.stats.trim_mean(x, 0.25)``, as
  ``rliable.metrics.aggregate_iqm``).
- **Interval**: 95% percentile bootstrap over runs (``scipy.stats.bootstrap``, ``method="percentile"``, as
  ``rliable.library.get_interval_estimates``).
- **Probability of improvement** P(X > Y): the Mann-Whitney U of X's runs against Y's over
  ``n_x * n_y``: the chance that a random run of X scores above a random run of Y, ties counting one half
  (``rliable.metrics.probability_of_improvement``); interval: X's and Y's runs resampled independently
  (rliable's ``StratifiedIndependentBootstrap``). **Paired** (:func:`paired_improvement`, the pilots: the
  same seed of both variants): the share of seeds on which X scores above Y, ties one half; interval:
  the seeds resampled together. A verdict needs the interval to exclude 0.5 *and* seeds enough for a
  clean sweep to be significant (:func:`enough_seeds`: 6 paired seeds, or e.g. 4 and 4 runs).
- **Performance profile**: the share of runs scoring above each threshold tau, with its interval
  (``rliable.library.create_performance_profile``, score distributions).
- **Power** (two-sided, alpha 5%, power 80%): the two-sample t-test with a pooled SD, exact through the
  noncentral t distribution (``scipy.stats.nct``), or the paired t-test on per-seed differences. The
  normal approximation (``n = 2 (z_0.975 + z_0.8)^2 sd^2 / d^2`` per learner) is
  :func:`seeds_needed_normal`, for comparison: it needs about one seed fewer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

__all__ = ["iqm", "interval", "improvement_probability", "paired_improvement", "performance_profile",
           "pooled_sd", "power_t", "detectable_difference", "seeds_needed", "seeds_needed_normal", "enough_seeds", "Improvement",
           "ALPHA", "POWER", "REPS"]

ALPHA = 0.05  # two-sided
POWER = 0.80
REPS = 10_000  # bootstrap resamples (rliable's default is 50,000; 10,000 keeps `hmp table` fast)


def iqm(x) -> float:
    """Interquartile mean: the mean of the middle 50% of the scores (25% trimmed from each end)."""
    return float(stats.trim_mean(np.asarray(x, float), 0.25, axis=None))


def _iqm_axis(x, axis=-1):
    return stats.trim_mean(x, 0.25, axis=axis)


def _clean(x) -> np.ndarray:
    v = np.asarray(x, float).ravel()
    return v[~np.isnan(v)]


def interval(x, statistic: str = "mean", seed: int = 0, reps: int = REPS) -> tuple[float, float, float]:
    """``(value, low, high)``: the mean or IQM of the runs' scores and its 95% percentile bootstrap
    interval over runs. NaN scores are left out; no scores gives NaNs; one run, or runs that all score
    the same, an interval of that value."""
    fn = {"mean": np.mean, "iqm": _iqm_axis}[statistic]
    v = _clean(x)
    if len(v) == 0:
        return np.nan, np.nan, np.nan
    value = float(fn(v))
    if len(v) < 2 or np.all(v == v[0]):
        return value, value, value
    res = stats.bootstrap((v,), fn, n_resamples=reps, confidence_level=1 - ALPHA, method="percentile",
                          vectorized=True, random_state=np.random.default_rng(seed))
    return value, float(res.confidence_interval.low), float(res.confidence_interval.high)


def _p_greater(x, y, axis=-1):
    """Mann-Whitney U of x against y over n_x * n_y (ties one half), along ``axis``."""
    u = stats.mannwhitneyu(x, y, alternative="greater", axis=axis, method="asymptotic").statistic
    return u / (np.shape(x)[axis] * np.shape(y)[axis])


@dataclass(frozen=True)
class Improvement:
    """P(X > Y) with its 95% bootstrap interval, over ``n_x`` and ``n_y`` runs (paired: ``n_x == n_y``
    seeds)."""

    p: float
    low: float
    high: float
    n_x: int
    n_y: int
    paired: bool = False

    @property
    def separable(self) -> bool:
        """The interval excludes 0.5, and there are seeds enough for that to mean something
        (:func:`enough_seeds`): one learner beats the other."""
        return bool((self.low > 0.5 or self.high < 0.5) and enough_seeds(self.n_x, self.n_y, self.paired))


def enough_seeds(n_x: int, n_y: int, paired: bool = False, alpha: float = ALPHA) -> bool:
    """Whether ``n_x`` and ``n_y`` runs (paired: ``n_x`` seeds) can separate two learners at all: a clean
    sweep (every run of one above every run of the other; paired: every seed won) is significant by the
    exact rank test, two-sided at ``alpha``. Below that the percentile bootstrap of a clean sweep is the
    single value 0 or 1 and its interval would exclude 0.5 however few the seeds (one seed, one win).
    Paired (sign test): ``2 / 2**n < alpha``, so 6 seeds or more at 5%; independent (Mann-Whitney):
    ``2 / C(n_x + n_y, n_x) < alpha``, e.g. 4 and 4 (2/70) or 3 and 5 (2/56), not 3 and 3 (2/20)."""
    if min(n_x, n_y) < 1:
        return False
    if paired:
        return 2 * 0.5 ** n_x < alpha
    return 2 / math.comb(n_x + n_y, n_x) < alpha


def improvement_probability(x, y, seed: int = 0, reps: int = REPS) -> Improvement:
    """P(X > Y) over independent runs of X and Y, with X's and Y's runs resampled independently."""
    x, y = _clean(x), _clean(y)
    if len(x) == 0 or len(y) == 0:
        return Improvement(np.nan, np.nan, np.nan, len(x), len(y))
    p = 0.5 if np.array_equal(x, y) else float(_p_greater(x, y))
    if len(x) < 2 and len(y) < 2 or np.all(np.concatenate([x, y]) == x[0]):
        return Improvement(p, p, p, len(x), len(y))
    res = stats.bootstrap((x, y), _p_greater, n_resamples=reps, confidence_level=1 - ALPHA, method="percentile",
                          vectorized=True, paired=False, random_state=np.random.default_rng(seed))
    return Improvement(p, float(res.confidence_interval.low), float(res.confidence_interval.high), len(x), len(y))


def _paired_p(x, y, axis=-1):
    return np.mean((x > y) + 0.5 * (x == y), axis=axis)


def paired_improvement(x, y, seed: int = 0, reps: int = REPS) -> Improvement:
    """P(X > Y) on paired seeds (``x[i]`` and ``y[i]`` from the same seed): the share of seeds on which X
    scores above Y, ties one half, with the seeds resampled together. Pairs with a NaN are left out."""
    x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"paired scores need as many of each: {len(x)} and {len(y)}")
    keep = ~(np.isnan(x) | np.isnan(y))
    x, y = x[keep], y[keep]
    if len(x) == 0:
        return Improvement(np.nan, np.nan, np.nan, 0, 0, True)
    p = float(_paired_p(x, y))
    wins = (x > y) + 0.5 * (x == y)
    if len(x) < 2 or np.all(wins == wins[0]):
        return Improvement(p, p, p, len(x), len(y), True)
    res = stats.bootstrap((x, y), _paired_p, n_resamples=reps, confidence_level=1 - ALPHA, method="percentile",
                          vectorized=True, paired=True, random_state=np.random.default_rng(seed))
    return Improvement(p, float(res.confidence_interval.low), float(res.confidence_interval.high), len(x), len(y), True)


def performance_profile(x, taus, seed: int = 0, reps: int = 2000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(profile, low, high)`` at each ``tau``: the share of runs scoring above tau and its 95% bootstrap
    interval over runs (rliable's score distribution, its default of 2000 resamples)."""
    v, taus = _clean(x), np.asarray(taus, float)
    prof = np.array([np.mean(v > t) for t in taus]) if len(v) else np.full(len(taus), np.nan)
    if len(v) < 2:
        return prof, prof.copy(), prof.copy()
    idx = np.random.default_rng(seed).integers(0, len(v), (reps, len(v)))
    boot = (v[idx][:, :, None] > taus[None, None, :]).mean(1)  # (reps, taus)
    low, high = np.percentile(boot, [100 * ALPHA / 2, 100 * (1 - ALPHA / 2)], axis=0)
    return prof, low, high


def pooled_sd(sd_x: float, sd_y: float, n_x: int, n_y: int) -> float:
    return float(np.sqrt(((n_x - 1) * sd_x ** 2 + (n_y - 1) * sd_y ** 2) / (n_x + n_y - 2)))


def power_t(difference: float, sd: float, n_x: int, n_y: int | None = None, paired: bool = False,
            alpha: float = ALPHA) -> float:
    """Power of the two-sided t-test to detect ``difference`` between two learners' means: two-sample with
    ``n_x`` and ``n_y`` runs and pooled SD ``sd``; ``paired``: one-sample on ``n_x`` per-seed differences
    of SD ``sd``. Exact, through the noncentral t distribution."""
    if paired:
        df, se = n_x - 1, sd / np.sqrt(n_x)
    else:
        n_y = n_x if n_y is None else n_y
        df, se = n_x + n_y - 2, sd * np.sqrt(1 / n_x + 1 / n_y)
    if df < 1 or sd <= 0:
        return np.nan
    ncp, crit = abs(difference) / se, stats.t.ppf(1 - alpha / 2, df)
    lower = stats.nct.cdf(-crit, df, ncp)  # the wrong-sign rejections: negligible, and NaN in SciPy far out
    return float(stats.nct.sf(crit, df, ncp) + (0.0 if np.isnan(lower) else lower))


def detectable_difference(sd: float, n_x: int, n_y: int | None = None, paired: bool = False,
                          power: float = POWER) -> float:
    """The smallest difference of means that ``n_x`` (and ``n_y``) seeds detect at ``power`` (two-sided,
    5%), given the SD (pooled, or of the paired differences); NaN with too few seeds or no spread."""
    n_min = 2 if paired else 1
    if sd is None or not np.isfinite(sd) or sd <= 0 or n_x <= n_min - 1 or (not paired and (n_y or n_x) + n_x < 3):
        return np.nan
    f = lambda d: power_t(d, sd, n_x, n_y, paired) - power  # noqa: E731
    hi = sd
    while f(hi) < 0:
        hi *= 2
    return float(optimize.brentq(f, 1e-9 * sd, hi))


def seeds_needed(difference: float, sd: float, paired: bool = False, power: float = POWER) -> float:
    """Seeds per learner (paired: seeds) for the t-test to detect ``difference`` at ``power``, before
    rounding up (NaN for no difference, to rounding, or no spread)."""
    if not np.isfinite(difference) or not np.isfinite(sd) or sd <= 0 or abs(difference) < 1e-9 * sd:
        return np.nan
    f = lambda n: power_t(difference, sd, n, n, paired) - power  # noqa: E731
    lo = 2.0 if paired else 1.5
    if f(lo) >= 0:
        return lo
    hi = 4.0
    while f(hi) < 0:
        hi *= 2
    return float(optimize.brentq(f, lo, hi))


def seeds_needed_normal(difference: float, sd: float, power: float = POWER, alpha: float = ALPHA) -> float:
    """The normal approximation of :func:`seeds_needed` (two samples): ``2 (z_{1-a/2} + z_power)^2 sd^2 / d^2``."""
    z = stats.norm.ppf(1 - alpha / 2) + stats.norm.ppf(power)
    return float(2 * z ** 2 * sd ** 2 / difference ** 2)
