"""Geometry kernel throughput on the paper's office map, measured inside a numba loop.

Run: ``make bench`` (or ``python -m pytest benchmarks/test_bench_geometry.py --benchmark-only
-p no:xdist -s``). Segments are what an epoch flies: a start in free space, one of the eight
headings, a length v·T_S from 0.25 m to 16 m. Calls per second land in ``extra_info`` and
are printed (from the median round); they are measurements, not assertions.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from rfseek.world import builtin_map, free_distance, segment_blocked

N_SEGMENTS = 200_000
LENGTHS_M = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)  # v·T_S for v ∈ {1, 2, 4} m/s, T_S ≤ 4 s


@numba.njit(cache=True, nogil=True)
def _count_blocked(walls: np.ndarray, cell_m: float, segments: np.ndarray) -> int:
    n = 0
    for i in range(segments.shape[0]):
        s = segments[i]
        if segment_blocked(walls, cell_m, s[0], s[1], s[2], s[3]):
            n += 1
    return n


@numba.njit(cache=True, nogil=True)
def _sum_free_distance(walls: np.ndarray, cell_m: float, rays: np.ndarray) -> float:
    total = 0.0
    for i in range(rays.shape[0]):
        r = rays[i]
        total += free_distance(walls, cell_m, r[0], r[1], r[2], r[3], r[4])
    return total


@pytest.fixture(scope="module")
def office_segments() -> tuple[np.ndarray, float, np.ndarray]:
    """(walls, cell_m, segments (N, 5): x0, y0, x1, y1, length [m]) from free starts."""
    plan = builtin_map("office-120x75")
    rng = np.random.default_rng(3)
    iy, ix = np.nonzero(~plan.walls)
    pick = rng.integers(0, iy.size, N_SEGMENTS)
    x0 = (ix[pick] + rng.uniform(0.05, 0.95, N_SEGMENTS)) * plan.cell_m
    y0 = (iy[pick] + rng.uniform(0.05, 0.95, N_SEGMENTS)) * plan.cell_m
    heading = rng.integers(0, 8, N_SEGMENTS) * (math.pi / 4)
    length = rng.choice(np.array(LENGTHS_M), N_SEGMENTS)
    segments = np.stack(
        [x0, y0, x0 + length * np.cos(heading), y0 + length * np.sin(heading), length], axis=1
    )
    return plan.walls, plan.cell_m, np.ascontiguousarray(segments)


def test_bench_segment_blocked_office(benchmark, office_segments) -> None:  # type: ignore[no-untyped-def]
    walls, cell_m, segments = office_segments
    seg4 = np.ascontiguousarray(segments[:, :4])
    _count_blocked(walls, cell_m, seg4[:10])  # compile outside the timing
    n_blocked = benchmark(_count_blocked, walls, cell_m, seg4)
    calls_per_s = len(seg4) / benchmark.stats.stats.median
    benchmark.extra_info["calls_per_s"] = calls_per_s
    benchmark.extra_info["blocked_fraction"] = n_blocked / len(seg4)
    print(f"\nsegment_blocked: {calls_per_s:.3g} calls/s, {n_blocked / len(seg4):.0%} blocked")
    assert 0 < n_blocked < len(seg4)


def test_bench_free_distance_office(benchmark, office_segments) -> None:  # type: ignore[no-untyped-def]
    walls, cell_m, segments = office_segments
    x0, y0, x1, y1, length = segments.T
    rays = np.ascontiguousarray(
        np.stack([x0, y0, (x1 - x0) / length, (y1 - y0) / length, length], 1)
    )
    _sum_free_distance(walls, cell_m, rays[:10])
    total = benchmark(_sum_free_distance, walls, cell_m, rays)
    calls_per_s = len(rays) / benchmark.stats.stats.median
    benchmark.extra_info["calls_per_s"] = calls_per_s
    print(f"\nfree_distance: {calls_per_s:.3g} calls/s")
    assert 0.0 < total < float(length.sum())
