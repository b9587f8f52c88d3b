"""The claim rules: each verdict follows the data (change the data, the verdict changes)."""

from __future__ import annotations

import math

import pytest

from rfseek.engine import Summary
from rfseek.experiments.claims import (
    DOES_NOT_HOLD,
    HOLDS,
    UNDECIDED,
    compare,
    evaluate_claims,
)
from rfseek.experiments.store import CellSummary

WINDOWS = (0.5, 1.0, 2.0, 4.0)
SPEEDS = (1.0, 2.0, 4.0)
# Paper-like medians [s] of the varying-α learner per speed, one per window.
PAPER_LIKE = {1.0: (2000, 1500, 1000, 500), 2.0: (1000, 600, 400, 450), 4.0: (400, 200, 300, 800)}
AGENTS = {"q-varying": "q-varying", "q-fixed-alpha1": "q-fixed", "single-state": "single-state"}


def _cell(
    nav: str, v: float, w: float, median: float, *, spread: float = 0.1, success: float = 1.0
) -> CellSummary:
    lo, hi = (median * (1 - spread), median * (1 + spread)) if spread < 1 else (0.0, math.inf)
    summary = Summary(
        n=200, successes=round(200 * success), success_rate=success,
        success_ci_low=max(0.0, success - 0.05), success_ci_high=min(1.0, success + 0.05),
        mean_time_s=median, mean_time_ci_low_s=lo, mean_time_ci_high_s=hi,
        median_time_s=median, median_time_ci_low_s=lo, median_time_ci_high_s=hi,
        oracle_time_s=100.0 / v, mean_ratio=median * v / 100.0, median_ratio=median * v / 100.0,
        mean_metres_flown=median * v, mean_redraws=0.0,
    )  # fmt: skip
    return CellSummary(f"{nav}_v{v}_w{w}", nav, AGENTS[nav], v, w, v * w, summary)


def _rows(
    varying: dict[float, tuple[float, ...]] | None = None,
    fixed_factor: float = 1.5,
    single_low_factor: float = 1.5,
    single_high_factor: float = 1.05,
    spread: float = 0.1,
) -> list[CellSummary]:
    medians = {**PAPER_LIKE, **(varying or {})}
    rows = []
    for v in SPEEDS:
        single = single_low_factor if v == SPEEDS[0] else single_high_factor
        for w, m in zip(WINDOWS, medians[v], strict=True):
            rows.append(_cell("q-varying", v, w, m, spread=spread))
            rows.append(_cell("q-fixed-alpha1", v, w, m * fixed_factor, spread=spread))
            rows.append(_cell("single-state", v, w, m * single, spread=spread))
    return rows


def _verdicts(rows: list[CellSummary]) -> list[str]:
    return [c.verdict for c in evaluate_claims(rows)]


def test_claims_all_hold_on_paper_like_data() -> None:
    results = evaluate_claims(_rows())
    assert [c.verdict for c in results] == [HOLDS] * 5
    assert [c.number for c in results] == [1, 2, 3, 4, 5]
    assert "500 s [450 s, 550 s]" in results[0].evidence[1]  # the deciding numbers are quoted
    assert results[3].evidence[0].startswith("q-varying vs q-fixed-alpha1: 12 wins, 0 losses")


@pytest.mark.parametrize(
    ("claim", "rows"),
    [
        (1, _rows(varying={1.0: (500, 1000, 1500, 2000)})),  # time rises with T_S at 1 m/s
        (2, _rows(varying={4.0: (800, 400, 300, 200)})),  # still falling at the largest T_S
        (2, _rows(varying={4.0: (200, 400, 600, 800)})),  # only rising: optimum at the edge
        (3, _rows(varying={4.0: (4000, 4000, 4000, 4000)})),  # the fastest UAV is slowest
        (4, _rows(fixed_factor=0.5)),  # fixed α beats varying α
        (5, _rows(single_low_factor=0.5)),  # single state beats Q-learning at low speed
        (5, _rows(single_high_factor=3.0)),  # not similar at high speed
    ],
)
def test_claims_flip_when_the_data_contradicts_them(claim: int, rows: list[CellSummary]) -> None:
    assert _verdicts(rows)[claim - 1] == DOES_NOT_HOLD


def test_claims_are_undecided_when_the_intervals_overlap() -> None:
    verdicts = _verdicts(_rows(spread=5.0))  # every interval is [0, ∞)
    assert verdicts[:4] == [UNDECIDED] * 4
    assert verdicts[4] == UNDECIDED  # no low-speed win either way; high speed similar
    assert _verdicts(_rows(fixed_factor=1.0))[3] == UNDECIDED


def test_claims_compare_censored_cells_by_success_rate() -> None:
    a = _cell("q-varying", 4.0, 4.0, math.inf, spread=5.0, success=0.3)
    b = _cell("q-fixed-alpha1", 4.0, 4.0, math.inf, spread=5.0, success=0.0)
    assert compare(a, b) == 1 and compare(b, a) == -1
    assert compare(a, a) == 0


def test_claims_without_the_navigators_are_undecided() -> None:
    rows = [r for r in _rows() if r.navigator == "q-varying"]
    verdicts = _verdicts(rows)
    assert verdicts[:3] == [HOLDS] * 3 and verdicts[3:] == [UNDECIDED] * 2
    assert _verdicts([]) == [UNDECIDED] * 5
