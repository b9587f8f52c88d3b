"""Honest statistics of a batch: censored episodes are neither dropped silently nor finished.

An episode truncated at T_max is *censored*: its convergence time is only known to exceed
T_max. The summary therefore reports the success rate (Wilson 95 % interval) beside every
time, the mean over successful episodes (Student-t 95 % interval, conditional on success),
and the median over all episodes with truncated ones ranked last (exact under censoring at a
fixed T_max), with a distribution-free order-statistic 95 % interval; a median or bound that
falls among censored episodes is reported as infinite (read: "> T_max").

Under the radius rule the paper's event (P̄ above −40 dBm, s = 1) is reported beside the
success: the share of episodes that reached s = 1 before they ended, and the median of their
first s = 1 times (``STATE1_FIELDS``, NaN under the paper's rule, where s = 1 is the success).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy import stats

from .batch import BatchResult

if TYPE_CHECKING:
    from .team import TeamBatchResult


@dataclass(frozen=True)
class Summary:
    """Summary of one cell (times in seconds; ``inf`` means beyond T_max)."""

    n: int
    successes: int
    success_rate: float
    success_ci_low: float
    success_ci_high: float
    mean_time_s: float  # over successful episodes (NaN if none)
    mean_time_ci_low_s: float
    mean_time_ci_high_s: float
    median_time_s: float  # over all episodes, truncated ranked last
    median_time_ci_low_s: float
    median_time_ci_high_s: float
    oracle_time_s: float
    mean_ratio: float  # mean over successful episodes of time / oracle time
    median_ratio: float
    mean_metres_flown: float
    mean_redraws: float
    # The paper's s = 1 event under the radius rule (NaN under the state rule): the last
    # columns of summary.csv, written only for radius-rule sweeps.
    state1_rate: float = math.nan  # share of episodes that reached s = 1 before they ended
    median_state1_time_s: float = math.nan  # median first s = 1 time of those [s]

    def as_dict(self) -> dict[str, float | int]:
        """Field name → value."""
        return asdict(self)


STATE1_FIELDS = ("state1_rate", "median_state1_time_s")


def wilson_interval(successes: int, n: int) -> tuple[float, float]:
    """Wilson score 95 % interval of a binomial proportion (``scipy.stats.binomtest``).

    Clipped to [0, 1] (scipy already returns exactly 0 at k = 0 and 1 at k = n); NaN bounds
    for no trials.
    """
    if n == 0:
        return (math.nan, math.nan)
    ci = stats.binomtest(successes, n).proportion_ci(confidence_level=0.95, method="wilson")
    return (max(0.0, float(ci.low)), min(1.0, float(ci.high)))


def mean_interval(values: npt.NDArray[np.float64]) -> tuple[float, float, float]:
    """Mean and Student-t 95 % interval of times (NaN bounds for fewer than two values).

    The lower bound is clipped at 0: a time cannot be negative, and a few widely spread
    values (two episodes, 1 s and 100 s) put the symmetric t-interval's lower end below it.
    """
    k = values.shape[0]
    if k == 0:
        return (math.nan, math.nan, math.nan)
    mean = float(values.mean())
    if k < 2:
        return (mean, math.nan, math.nan)
    half = float(stats.t.ppf(0.975, k - 1)) * float(values.std(ddof=1)) / math.sqrt(k)
    return (mean, max(0.0, mean - half), mean + half)


def censored_median(times: npt.NDArray[np.float64]) -> tuple[float, float, float]:
    """Median and order-statistic 95 % interval; censored values must be ``inf``."""
    n = times.shape[0]
    if n == 0:
        return (math.nan, math.nan, math.nan)
    ordered = np.sort(times)
    median = float(np.median(ordered)) if n % 2 or math.isfinite(ordered[n // 2]) else math.inf
    # Ranks (1-based) l and u with P(X_(l) <= median <= X_(u)) >= 0.95 for Binomial(n, ½).
    lo = int(stats.binom.ppf(0.025, n, 0.5))
    hi = n - lo + 1
    low = float(ordered[lo - 1]) if lo >= 1 else -math.inf
    high = float(ordered[hi - 1]) if hi <= n else math.inf
    return (median, low, high)


def summarize(result: BatchResult) -> Summary:
    """The summary statistics of a batch."""
    ok = result.success
    k = int(ok.sum())
    lo, hi = wilson_interval(k, result.n)
    mean, mlo, mhi = mean_interval(result.time_s[ok])
    censored = np.where(ok, result.time_s, math.inf)
    med, medlo, medhi = censored_median(censored)
    ratios = result.time_s[ok] / result.oracle_time_s
    state1_rate = median_state1 = math.nan
    if result.state1_time_s is not None and result.n:
        reached = result.state1_time_s[~np.isnan(result.state1_time_s)]
        state1_rate = reached.shape[0] / result.n
        median_state1 = float(np.median(reached)) if reached.shape[0] else math.nan
    return Summary(
        n=result.n,
        successes=k,
        success_rate=k / result.n if result.n else math.nan,
        success_ci_low=lo,
        success_ci_high=hi,
        mean_time_s=mean,
        mean_time_ci_low_s=mlo,
        mean_time_ci_high_s=mhi,
        median_time_s=med,
        median_time_ci_low_s=medlo,
        median_time_ci_high_s=medhi,
        oracle_time_s=result.oracle_time_s,
        mean_ratio=float(ratios.mean()) if k else math.nan,
        median_ratio=float(np.median(ratios)) if k else math.nan,
        mean_metres_flown=float(result.metres_flown.mean()) if result.n else math.nan,
        mean_redraws=float(result.redraws.mean()) if result.n else math.nan,
        state1_rate=state1_rate,
        median_state1_time_s=median_state1,
    )


@dataclass(frozen=True)
class TeamSummary:
    """A batch of missions in numbers (times [s]; inf: beyond T_max)."""

    n: int
    successes: int
    success_rate: float
    success_ci_low: float
    success_ci_high: float
    median_time_s: float  # censored: truncated missions ranked last
    median_time_ci_low_s: float
    median_time_ci_high_s: float
    median_oracle_time_s: float
    median_ratio: float  # censored median of time / oracle
    mean_metres_per_uav: float
    found_rate: tuple[float, ...]  # per source

    def as_row(self) -> dict[str, float | int]:
        """One flat row (the per-source rates as ``source<j>_found_rate``)."""
        row: dict[str, float | int] = {k: v for k, v in self.__dict__.items() if k != "found_rate"}
        for j, r in enumerate(self.found_rate):
            row[f"source{j + 1}_found_rate"] = r
        return row


def team_summary(result: TeamBatchResult) -> TeamSummary:
    """The summary of a batch of missions (``engine/summary.py``'s statistics)."""
    ok = result.success
    k = int(ok.sum())
    lo, hi = wilson_interval(k, result.n)
    med, medlo, medhi = censored_median(np.where(ok, result.time_s, math.inf))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(ok, result.time_s / result.oracle_time_s, math.inf)
    return TeamSummary(
        n=result.n, successes=k, success_rate=k / result.n, success_ci_low=lo,
        success_ci_high=hi, median_time_s=med, median_time_ci_low_s=medlo,
        median_time_ci_high_s=medhi,
        median_oracle_time_s=float(np.median(result.oracle_time_s)),
        median_ratio=censored_median(ratio)[0],
        mean_metres_per_uav=float(result.metres_flown.mean()),
        found_rate=tuple(float(v) for v in (result.found_by >= 0).mean(axis=0)),
    )  # fmt: skip
