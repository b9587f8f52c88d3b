"""The summary's Wilson interval: scipy's, and the rounding-level step from the old formula."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from scipy.stats import _binomtest

from rfseek.engine.summary import mean_interval, wilson_interval

N_MAX = 2000


def _old_wilson(k: int, n: int) -> tuple[float, float]:
    """The hand-rolled formula rfseek used before it called scipy (kept here as the reference)."""
    z = 1.959963984540054
    p = k / n
    denom = 1.0 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


@pytest.mark.parametrize("n", [1, 2, 10, 100, 300, 1000, N_MAX])
def test_wilson_interval_is_scipys(n: int) -> None:
    for k in range(n + 1):
        ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        lo, hi = wilson_interval(k, n)
        assert (lo, hi) == (max(0.0, float(ci.low)), min(1.0, float(ci.high)))
        assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_wilson_interval_differs_from_the_old_formula_by_rounding_only() -> None:
    # Every k <= n <= 2000. binomtest(k, n).proportion_ci costs ~0.4 ms (it computes the test's
    # p-value first), so the grid goes through the function proportion_ci calls for its
    # interval; the test above pins that the public path gives the same numbers.
    z_level = 0.95
    worst = 0.0
    differ = 0
    for n in range(1, N_MAX + 1):
        for k in range(n + 1):
            lo, hi = _binomtest._binom_wilson_conf_int(k, n, z_level, "two-sided", False)
            lo, hi = max(0.0, float(lo)), min(1.0, float(hi))
            old_lo, old_hi = _old_wilson(k, n)
            d = max(abs(lo - old_lo), abs(hi - old_hi))
            worst = max(worst, d)
            differ += d > 0
    assert worst <= 1e-15
    assert differ > 0  # the two do differ in the last bits: the check is not vacuous


def test_wilson_interval_at_the_edges_is_exactly_zero_and_one() -> None:
    for n in (1, 7, 50, N_MAX):
        assert wilson_interval(0, n)[0] == 0.0
        assert wilson_interval(n, n)[1] == 1.0
        assert 0.0 < wilson_interval(0, n)[1] < 1.0
        assert 0.0 < wilson_interval(n, n)[0] < 1.0


def test_wilson_interval_of_no_episodes_is_nan() -> None:
    lo, hi = wilson_interval(0, 0)
    assert np.isnan(lo) and np.isnan(hi)


def test_mean_interval_never_reaches_below_zero_and_keeps_the_t_bounds_above() -> None:
    mean, low, high = mean_interval(np.array([1.0, 100.0]))
    half = stats.t.ppf(0.975, 1) * np.std([1.0, 100.0], ddof=1) / math.sqrt(2)
    assert mean - half < 0  # the symmetric t-interval reaches below zero here
    assert (mean, low, high) == (50.5, 0.0, pytest.approx(50.5 + half, rel=1e-15))
    wide = np.array([40.0, 50.0, 60.0])
    half = stats.t.ppf(0.975, 2) * 10.0 / math.sqrt(3)
    assert mean_interval(wide) == pytest.approx((50.0, 50.0 - half, 50.0 + half), rel=1e-15)
