"""The compile options of the kernels that run without numba's reference counting.

numba counts references to every array argument of every compiled call (an atomic
increment and decrement each). The epoch's kernels and the helpers they call are compiled
with ``uncounted`` instead: such a kernel must neither allocate nor return an array (its
caller would free it early or never); see ``rfseek.engine.kernel``'s docstring.
``uncounted_inline`` also has LLVM inline the kernel into its compiled callers (the epoch's
small helpers: one compiled episode loop without a call per helper and epoch).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import llvmlite.ir as llvm_ir
import numba as nb
from numba.core import cgutils
from numba.core import config as nb_config
from numba.core import types as nb_types
from numba.extending import intrinsic

F = TypeVar("F", bound=Callable[..., Any])


def _uncounted(func: F, inline: bool) -> F:
    # forceinline is always set explicitly: numba lets a callee compiled for a caller inherit
    # the caller's flag when the callee sets none (the first compile of a signature wins).
    options: dict[str, Any] = {"cache": True, "nogil": True, "_nrt": False, "forceinline": inline}
    return cast(F, nb.njit(**options)(func))


def uncounted(func: F) -> F:
    """``numba.njit(cache=True, nogil=True)`` without reference counting (``_nrt=False``)."""
    return _uncounted(func, False)


def uncounted_inline(func: F) -> F:
    """``uncounted``, and marked ``alwaysinline`` for LLVM (numba's ``forceinline``): LLVM
    inlines it into each compiled caller when it links the caller's module. Unlike numba's
    ``inline="always"`` (which re-types the callee's IR inside every caller, a fourfold
    first-call compile once) this costs LLVM little; it saves the call, the passing of large
    argument records (``EpisodeParams``: ~50 machine words) and the status check after it."""
    return _uncounted(func, True)


@intrinsic
def _likely_intrinsic(typingctx, cond):
    """``cond``, marked as usually true for LLVM (``llvm.expect.i1``)."""
    if cond != nb_types.boolean:
        return None
    sig = nb_types.boolean(nb_types.boolean)

    def codegen(context, builder, signature, args):
        i1 = llvm_ir.IntType(1)
        expect = cgutils.get_or_insert_function(
            builder.module, llvm_ir.FunctionType(i1, [i1, i1]), "llvm.expect.i1"
        )
        return builder.call(expect, [args[0], llvm_ir.Constant(i1, 1)])

    return sig, codegen


def _likely_python(cond: bool) -> bool:
    """Pure Python (NUMBA_DISABLE_JIT=1): ``cond`` itself."""
    return cond


# ``if likely(c):`` branches as ``if c:`` and tells LLVM the other way is rare, so that it keeps
# the hot path's values in registers across a cold call (a log, say) instead of spilling them.
likely = cast(
    "Callable[[bool], bool]",
    _likely_python if getattr(nb_config, "DISABLE_JIT", 0) else _likely_intrinsic,
)
