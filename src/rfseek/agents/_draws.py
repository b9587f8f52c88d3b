"""Single random draws in compiled code, the same as numba's ``Generator`` methods, cheaper.

numba's ``rng.integers(low, high)`` with no size fills a fresh one-element array and returns
its element (``numba.np.random.generator_methods``): the allocation costs ten times the draw.
``integers_below`` calls the very bounded draw that fill makes (Lemire's rejection on
``next_uint32``, as NumPy's ``Generator.integers`` for int64 and a range below 2**32), so it
returns the same value and leaves the generator in the same state
(``tests/agents/test_draws.py`` holds it to ``rng.integers`` in numba and in NumPy).
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numba.np.random.random_methods import buffered_bounded_lemire_uint32

__all__ = ["integers_below"]


@nb.njit(cache=True, nogil=True)
def integers_below(rng: np.random.Generator, n: int) -> int:
    """``rng.integers(0, n)`` for 1 <= n < 2**32: n == 1 draws nothing and gives 0."""
    if n == 1:
        return 0
    return int(np.int64(buffered_bounded_lemire_uint32(rng.bit_generator, n - 1)))
