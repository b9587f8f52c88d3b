"""``rfseek.agents._uct_lanes``: the vector UCB choice and best value against the planner's
scalar loops (``uct_plan_reference``), bit for bit, on ties, signed zeros and infinities."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.agents._uct_lanes import first_max8_with, ucb_choice8


@nb.njit(cache=True)
def _vector(
    q: npt.NDArray[np.float64], counts: npt.NDArray[np.uint64], bonus: npt.NDArray[np.float64],
    offset: int, row: int, scale: float, lane: int, value: float,
) -> tuple[int, float]:  # fmt: skip
    choice = ucb_choice8(q, counts, bonus, np.uint64(offset), np.uint64(row), scale)
    return np.int64(choice), first_max8_with(q, np.uint64(offset), np.uint64(lane), value)


def _scalar(
    q: npt.NDArray[np.float64], counts: npt.NDArray[np.uint64], bonus: npt.NDArray[np.float64],
    offset: int, row: int, scale: float, lane: int, value: float,
) -> tuple[int, float]:  # fmt: skip
    """The reference's loops: the first largest UCB value; ``max`` from −∞ in order."""
    best_u, choice = -math.inf, 0
    for a in range(8):
        u = q[offset + a] + scale * bonus[row + int(counts[offset + a])]
        if u > best_u:
            best_u, choice = u, a
    best = -math.inf
    for a in range(8):
        best = max(best, value if a == lane else q[offset + a])
    return choice, best


def test_uct_lanes_are_the_scalar_loops_bit_for_bit() -> None:
    rng = np.random.default_rng(5)
    bonus = rng.random(400)
    bonus[rng.random(400) < 0.3] = 0.0
    for trial in range(3000):
        kind = trial % 6
        q = rng.normal(size=24)
        if kind == 1:
            q = np.round(q)  # ties
        elif kind == 2:
            q = rng.choice([0.0, -0.0, -1.0], size=24)  # signed zeros, the largest zero
        elif kind == 3:
            q = rng.choice([0.0, -0.0], size=24)
        elif kind == 4:
            q[rng.integers(0, 24, 3)] = rng.choice([math.inf, -math.inf], size=3)
        counts = rng.integers(0, 20, size=24).astype(np.uint64)
        offset, row = int(rng.integers(0, 17)), int(rng.integers(0, 380))
        scale = float(rng.choice([0.0, 1e-9, 0.5, 4.0]))
        lane = int(rng.integers(0, 8))
        value = float(rng.choice([q[offset + lane], 0.0, -0.0, rng.normal()]))
        got = _vector(q, counts, bonus, offset, row, scale, lane, value)
        want = _scalar(q, counts, bonus, offset, row, scale, lane, value)
        assert got[0] == want[0], (trial, q[offset : offset + 8])
        assert np.float64(got[1]).tobytes() == np.float64(want[1]).tobytes(), trial
