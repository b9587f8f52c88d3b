"""``rfseek.draws.draw_index`` as the planner draws it: ``rng.integers(0, n)``, draw for draw."""

from __future__ import annotations

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.draws import draw_index


@nb.njit(cache=True)
def _mixed(rng: np.random.Generator, n: int, below: bool) -> npt.NDArray[np.int64]:
    """Bounded integers (1 ≤ bound ≤ 13) interleaved with uniforms, as the planner draws."""
    out = np.empty(n, dtype=np.int64)
    for i in range(n):
        if i % 3 == 0:
            out[i] = np.int64(rng.random() * 2**40)
        elif below:
            out[i] = draw_index(rng, 1 + i % 13)
        else:
            out[i] = rng.integers(0, 1 + i % 13)
    return out


def test_draw_index_matches_rng_integers_in_numba_and_numpy() -> None:
    fast = _mixed(np.random.default_rng(3), 30_000, True)
    numba_own = _mixed(np.random.default_rng(3), 30_000, False)
    rng = np.random.default_rng(3)
    numpy_own = [
        int(rng.random() * 2**40) if i % 3 == 0 else int(rng.integers(0, 1 + i % 13))
        for i in range(30_000)
    ]
    np.testing.assert_array_equal(fast, numba_own)
    np.testing.assert_array_equal(fast, numpy_own)
    assert set(fast[1::3]) == set(range(13))  # every value of the widest bound is drawn


def test_draw_index_one_draws_nothing() -> None:
    rng, fresh = np.random.default_rng(9), np.random.default_rng(9)
    assert draw_index(rng, 1) == 0
    assert rng.random() == fresh.random()
