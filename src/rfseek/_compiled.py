"""The compile options of the kernels that run without numba's reference counting.

numba counts references to every array argument of every compiled call (an atomic
increment and decrement each). The epoch's kernels and the helpers they call are compiled
with ``uncounted`` instead: such a kernel must neither allocate nor return an array (its
caller would free it early or never); see ``rfseek.engine.kernel``'s docstring.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba as nb

F = TypeVar("F", bound=Callable[..., Any])


def uncounted(func: F) -> F:
    """``numba.njit(cache=True, nogil=True)`` without reference counting (``_nrt=False``)."""
    return cast(F, nb.njit(cache=True, nogil=True, _nrt=False)(func))  # type: ignore[call-overload]
