"""Scalar draws from a NumPy ``Generator`` in compiled code, the same numbers as its methods.

numba's ``Generator.integers(low, high)`` without a size fills a one-element array and reads it
back: an allocation and a free per draw, and the compiled loops that draw (the obstacle rule's
re-draw, ε-greedy, a random heading) could not run without numba's reference counting.
``draw_index`` is the same draw without the array.
"""

from __future__ import annotations

import numpy as np
from numba.extending import overload
from numba.np.random.random_methods import buffered_bounded_lemire_uint32


def draw_index(rng: np.random.Generator, n: int) -> int:
    """``rng.integers(0, n)`` for 1 ≤ n < 2³²: the same draw from the same stream."""
    return 0 if n <= 1 else int(rng.integers(0, n))


@overload(draw_index)
def _draw_index_compiled(rng, n):
    """The compiled ``draw_index``: numba's own ``integers`` path for int64 without its array
    (``random_bounded_uint64_fill`` with size 1: no draw for one value, else Lemire's bounded
    32-bit draw), so the stream is consumed exactly as ``rng.integers(0, n)`` consumes it."""

    def impl(rng, n):
        if n <= 1:
            return np.int64(0)
        return np.int64(buffered_bounded_lemire_uint32(rng.bit_generator, n - 1))

    return impl
