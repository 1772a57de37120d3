"""hmp.analysis.stats against values computed independently (by hand, or with NumPy/SciPy another way) on
small synthetic score matrices: IQM, the probability of improvement (independent and paired), the
bootstrap intervals, performance profiles and the power figures."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from hmp.analysis import stats


def test_iqm_is_the_mean_of_the_middle_half():
    assert stats.iqm([0.9, 0.1, 0.5, 0.3, 0.7]) == pytest.approx(0.5)  # 5 runs: one trimmed each end -> .3 .5 .7
    assert stats.iqm([8, 1, 7, 2, 6, 3, 5, 4]) == pytest.approx(4.5)  # 8 runs: 3 4 5 6
    m = np.array([[1.0, 10.0], [2.0, 20.0], [3.0, 30.0], [4.0, 40.0]])  # runs x tasks: over every score, as rliable
    assert stats.iqm(m) == pytest.approx(np.mean([3.0, 4.0, 10.0, 20.0]))
    assert stats.iqm([0.2, 0.2, 0.9, 0.2]) == pytest.approx(0.2)  # an outlier does not move it; the mean would


def _p_pairs(x, y):
    """P(X > Y) by counting every pair, ties one half."""
    return np.mean([[1.0 if a > b else 0.5 if a == b else 0.0 for b in y] for a in x])


def test_probability_of_improvement_counts_pairs_ties_one_half():
    x, y = [0.7, 0.8, 0.6, 0.6], [0.6, 0.5, 0.9]
    # 0.7 beats .6 .5 (2); 0.8 beats .6 .5 (2); 0.6 ties .6 and beats .5 (1.5); 0.6 again (1.5): 7 of 12
    assert stats.improvement_probability(x, y).p == pytest.approx(7 / 12) == pytest.approx(_p_pairs(x, y))
    rng = np.random.default_rng(3)
    a, b = rng.integers(0, 5, 9) / 4, rng.integers(0, 5, 6) / 4  # many ties
    assert stats.improvement_probability(a, b).p == pytest.approx(_p_pairs(a, b))
    assert stats.improvement_probability(b, a).p == pytest.approx(1 - _p_pairs(a, b))
    assert stats.improvement_probability(a, a).p == 0.5


def test_improvement_interval_separates_only_what_is_apart():
    high, low = [0.80, 0.82, 0.85, 0.81, 0.84], [0.60, 0.62, 0.61, 0.64, 0.63]
    apart = stats.improvement_probability(high, low)
    assert (apart.p, apart.low, apart.high) == (1.0, 1.0, 1.0) and apart.separable  # every resample: all above
    rng = np.random.default_rng(0)
    mixed = stats.improvement_probability(rng.normal(0.7, 0.1, 5), rng.normal(0.7, 0.1, 5))
    assert mixed.low < 0.5 < mixed.high and not mixed.separable
    assert stats.improvement_probability([0.5, 0.9], []).n_y == 0 and np.isnan(stats.improvement_probability([], [1]).p)


def test_a_clean_sweep_separates_only_with_seeds_enough_for_the_exact_rank_test():
    """Two-sided 5%: Mann-Whitney's p of a clean sweep is 2 / C(n_x + n_y, n_x) (SciPy's exact test agrees);
    the sign test's of n paired wins 2 / 2^n."""
    for n_x, n_y in ((3, 3), (3, 4), (4, 4), (3, 5), (5, 5), (2, 8)):
        exact = sps.mannwhitneyu(np.arange(n_x) + 100.0, np.arange(n_y), method="exact").pvalue
        assert stats.enough_seeds(n_x, n_y) == (exact < 0.05), (n_x, n_y, exact)
    for n in range(1, 9):
        assert stats.enough_seeds(n, n, paired=True) == (sps.binomtest(n, n).pvalue < 0.05) == (n >= 6)
    three = stats.improvement_probability([0.9, 0.8, 0.85], [0.1, 0.2, 0.15])
    assert (three.low, three.high) == (1.0, 1.0) and not three.separable  # the interval alone would separate
    five = stats.paired_improvement([0.9] * 5, [0.1] * 5)
    assert five.low == 1.0 and not five.separable and stats.paired_improvement([0.9] * 6, [0.1] * 6).separable


def _numpy_bootstrap(stat, *samples, reps=20_000, seed=11):
    """Percentile bootstrap with NumPy alone: each sample resampled independently."""
    rng = np.random.default_rng(seed)
    draws = [np.asarray(s)[rng.integers(0, len(s), (reps, len(s)))] for s in samples]
    vals = np.array([stat(*[d[i] for d in draws]) for i in range(reps)])
    return np.percentile(vals, [2.5, 97.5])


def test_bootstrap_intervals_match_a_numpy_bootstrap():
    x = np.array([0.55, 0.62, 0.92, 0.86, 0.72])
    y = np.array([0.61, 0.92, 0.93, 0.74, 0.86])
    for name, fn in (("mean", np.mean), ("iqm", stats.iqm)):
        v, lo, hi = stats.interval(x, name)
        ref = _numpy_bootstrap(fn, x)
        assert v == pytest.approx(fn(x)) and lo == pytest.approx(ref[0], abs=0.01) and hi == pytest.approx(ref[1], abs=0.01)
    imp = stats.improvement_probability(x, y)
    ref = _numpy_bootstrap(_p_pairs, x, y, reps=5000)
    assert imp.low == pytest.approx(ref[0], abs=0.03) and imp.high == pytest.approx(ref[1], abs=0.03)
    assert stats.interval([0.4, 0.4, 0.4]) == pytest.approx((0.4, 0.4, 0.4)) and stats.interval([0.3]) == (0.3, 0.3, 0.3)
    assert all(np.isnan(stats.interval([np.nan])))


def test_paired_improvement_is_the_share_of_seeds_won():
    a, b = [0.7, 0.6, 0.8, 0.5], [0.6, 0.6, 0.7, 0.6]  # wins, tie, win, loss
    p = stats.paired_improvement(a, b)
    assert p.p == pytest.approx((1 + 0.5 + 1 + 0) / 4) and p.paired and p.n_x == 4
    rng = np.random.default_rng(5)
    idx = rng.integers(0, 4, (20_000, 4))  # the seeds resampled together
    wins = np.array([1, 0.5, 1, 0])[idx].mean(1)
    assert p.low == pytest.approx(np.percentile(wins, 2.5), abs=0.01)
    assert p.high == pytest.approx(np.percentile(wins, 97.5), abs=0.01)
    assert stats.paired_improvement([0.9, 0.8, np.nan], [0.1, 0.2, 0.3]).n_x == 2  # a pair with a NaN is left out
    with pytest.raises(ValueError, match="as many"):
        stats.paired_improvement([0.1, 0.2], [0.1])


def test_performance_profile_is_the_share_of_runs_above_tau():
    v = [0.2, 0.5, 0.5, 0.9]
    prof, lo, hi = stats.performance_profile(v, [0.1, 0.5, 0.95])
    assert prof.tolist() == [1.0, 0.25, 0.0]  # > tau, strictly
    assert (lo <= prof).all() and (prof <= hi).all() and lo[0] == hi[0] == 1.0


@pytest.mark.parametrize("effect, n", [(0.5, 64), (0.8, 26), (1.0, 17)])
def test_seeds_needed_matches_cohens_table(effect, n):
    """Cohen (1988), Table 2.4.1: two-sided t-test at 5%, power 0.80: n per group for d = 0.5, 0.8, 1.0."""
    assert int(np.ceil(stats.seeds_needed(effect, 1.0))) == n
    assert int(np.ceil(stats.seeds_needed(13 * effect, 13.0))) == n  # only the ratio counts


def test_the_issues_example_sd_13_and_5_points():
    """Normal approximation: 2 (1.95996 + 0.84162)^2 13^2 / 5^2 = 106.1 seeds per learner; the t-test,
    which hmp uses, needs one more."""
    assert stats.seeds_needed_normal(5, 13) == pytest.approx(2 * (1.959964 + 0.841621) ** 2 * 169 / 25, rel=1e-5)
    assert stats.seeds_needed_normal(5, 13) == pytest.approx(106.1, abs=0.05)
    assert 106.5 < stats.seeds_needed(5, 13) < 107.5


def test_detectable_difference_has_80_percent_power_in_simulated_t_tests():
    """Simulate many experiments of 5 seeds per learner (and 6 paired seeds) at the detectable difference:
    SciPy's t-tests reject in 80% of them."""
    rng = np.random.default_rng(2)
    d = stats.detectable_difference(1.0, 5, 5)
    x, y = rng.normal(d, 1.0, (40_000, 5)), rng.normal(0.0, 1.0, (40_000, 5))
    assert np.mean(sps.ttest_ind(x, y, axis=1).pvalue < 0.05) == pytest.approx(0.80, abs=0.01)
    dp = stats.detectable_difference(1.0, 6, paired=True)
    diff = rng.normal(dp, 1.0, (40_000, 6))
    assert np.mean(sps.ttest_1samp(diff, 0.0, axis=1).pvalue < 0.05) == pytest.approx(0.80, abs=0.01)
    assert stats.power_t(d, 1.0, 5, 5) == pytest.approx(0.80)
    assert stats.detectable_difference(13.0, 5, 5) == pytest.approx(26.3, abs=0.05)  # the Table II goal's SD
    assert np.isnan(stats.detectable_difference(0.0, 5)) and np.isnan(stats.detectable_difference(1.0, 1, paired=True))
    assert np.isnan(stats.seeds_needed(0.0, 4.0))
