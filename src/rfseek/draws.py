"""Scalar draws from a NumPy ``Generator`` in compiled code, the same numbers as its methods.

numba's ``Generator.integers(low, high)`` without a size fills a one-element array and reads it
back: an allocation and a free per draw, and the compiled loops that draw (the obstacle rule's
re-draw, ε-greedy, a random heading) could not run without numba's reference counting.
``draw_index`` is the same draw without the array.
"""

from __future__ import annotations

import ctypes
import functools
from collections.abc import Callable
from typing import Any, cast

import numba as nb
import numpy as np
import numpy.typing as npt
from numba.core import cgutils, types
from numba.extending import intrinsic, overload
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


# -- skipping draws whose values are not needed ---------------------------------------------
#
# A PCG64 output is a function of the 128-bit LCG state s ← a·s + c (mod 2^128) after the
# step, and ``rng.random()`` is one output (``next_double``: the top 53 bits of one
# ``next_uint64``); it does not touch the half word that ``next_uint32`` keeps for the next
# bounded integer. So n uniforms whose values nobody reads leave the generator exactly as
# one jump of the LCG by n steps does (Brown, "Random number generation with arbitrary
# strides", 1994: a^n and c·(a^(n−1) + … + a + 1) by squaring, as PCG's own
# ``pcg_advance_lcg_128`` and NumPy's ``PCG64.advance``; NumPy's advance also drops the half
# word, which this jump keeps).

_PCG64_MULT_HI = np.uint64(0x2360ED051FC65DA4)  # PCG_DEFAULT_MULTIPLIER_128, its two halves
_PCG64_MULT_LO = np.uint64(0x4385DF649FCCF645)
_LOW32 = np.uint64(0xFFFFFFFF)
_U0, _U1, _U32 = np.uint64(0), np.uint64(1), np.uint64(32)


def stream_jumps(rng: np.random.Generator) -> bool:
    """Whether ``skip_uniforms`` may jump ``rng``'s stream: its bit generator is NumPy's
    ``PCG64`` itself (the state layout and step the jump assumes), not a subclass or another,
    and this NumPy lays the state out as the jump reads it."""
    return type(rng.bit_generator) is np.random.PCG64 and _pcg64_layout_holds()


@functools.cache
def _pcg64_layout_holds() -> bool:
    """Whether NumPy's ``pcg64_state`` here points at [state low, high, inc low, high] as
    native 64-bit words (a build without 128-bit integers stores the high half first)."""
    bit_gen = np.random.PCG64(12345)
    outer = ctypes.cast(bit_gen.ctypes.state_address, ctypes.POINTER(ctypes.c_uint64))
    words = ctypes.cast(outer[0], ctypes.POINTER(ctypes.c_uint64))
    inner = bit_gen.state["state"]
    return [words[i] for i in range(4)] == [
        inner["state"] & 2**64 - 1, inner["state"] >> 64, inner["inc"] & 2**64 - 1,
        inner["inc"] >> 64,
    ]  # fmt: skip


def skip_uniforms(rng: np.random.Generator, n: int, jumps: bool) -> None:
    """Leave ``rng`` as ``n`` calls of ``rng.random()`` would, their values unused; ``jumps``
    (``stream_jumps(rng)``): by one jump of the PCG64 state in compiled code, else by
    drawing them."""
    for _ in range(n):
        rng.random()


@nb.njit(cache=True, nogil=True)
def _mul_hi(a: np.uint64, b: np.uint64) -> np.uint64:
    """The high 64 bits of the 128-bit product a·b."""
    a0, a1, b0, b1 = a & _LOW32, a >> _U32, b & _LOW32, b >> _U32
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p00 >> _U32) + (p01 & _LOW32) + (p10 & _LOW32)
    return p11 + (p01 >> _U32) + (p10 >> _U32) + (mid >> _U32)


@nb.njit(cache=True, nogil=True)
def _mul128(a_hi: np.uint64, a_lo: np.uint64, b_hi: np.uint64, b_lo: np.uint64
            ) -> tuple[np.uint64, np.uint64]:  # fmt: skip
    """a·b mod 2^128, (high, low) halves."""
    return _mul_hi(a_lo, b_lo) + a_lo * b_hi + a_hi * b_lo, a_lo * b_lo


@nb.njit(cache=True, nogil=True)
def _add128(a_hi: np.uint64, a_lo: np.uint64, b_hi: np.uint64, b_lo: np.uint64
            ) -> tuple[np.uint64, np.uint64]:  # fmt: skip
    """a + b mod 2^128, (high, low) halves."""
    lo = a_lo + b_lo
    return a_hi + b_hi + (_U1 if lo < a_lo else _U0), lo


@nb.njit(cache=True, nogil=True)
def lcg128_advance(words: npt.NDArray[np.uint64], n: int) -> None:
    """Advance the PCG64 state ``words`` = [state low, state high, inc low, inc high] (the
    layout of NumPy's ``pcg64_random_t``) by ``n`` ≥ 0 steps of s ← a·s + inc."""
    acc_mult_hi, acc_mult_lo, acc_plus_hi, acc_plus_lo = _U0, _U1, _U0, _U0
    mult_hi, mult_lo = _PCG64_MULT_HI, _PCG64_MULT_LO
    plus_hi, plus_lo = words[3], words[2]
    delta = np.uint64(n)
    while delta > _U0:
        if delta & _U1:
            acc_mult_hi, acc_mult_lo = _mul128(acc_mult_hi, acc_mult_lo, mult_hi, mult_lo)
            acc_plus_hi, acc_plus_lo = _mul128(acc_plus_hi, acc_plus_lo, mult_hi, mult_lo)
            acc_plus_hi, acc_plus_lo = _add128(acc_plus_hi, acc_plus_lo, plus_hi, plus_lo)
        m1_hi, m1_lo = _add128(mult_hi, mult_lo, _U0, _U1)
        plus_hi, plus_lo = _mul128(m1_hi, m1_lo, plus_hi, plus_lo)
        mult_hi, mult_lo = _mul128(mult_hi, mult_lo, mult_hi, mult_lo)
        delta >>= _U1
    s_hi, s_lo = _mul128(acc_mult_hi, acc_mult_lo, words[1], words[0])
    s_hi, s_lo = _add128(s_hi, s_lo, acc_plus_hi, acc_plus_lo)
    words[0], words[1] = s_lo, s_hi


@intrinsic
def _bitgen_state_intrinsic(typingctx, bitgen):
    """The bit generator's state pointer (``bitgen_t.state``) as a pointer to uint64 words."""
    sig = types.CPointer(types.uint64)(bitgen)

    def codegen(context, builder, signature, args):
        proxy = cgutils.create_struct_proxy(signature.args[0])(context, builder, value=args[0])
        return builder.inttoptr(proxy.state, context.get_value_type(signature.return_type))

    return sig, codegen


@intrinsic
def _as_u64_pointer_intrinsic(typingctx, address):
    """An address (uint64) as a pointer to uint64 words."""
    sig = types.CPointer(types.uint64)(address)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

    return sig, codegen


# Typed names for the two (compiled code only: the overload below is their one caller).
_bitgen_state = cast("Callable[[object], Any]", _bitgen_state_intrinsic)
_as_u64_pointer = cast("Callable[[np.uint64], Any]", _as_u64_pointer_intrinsic)


@overload(skip_uniforms)
def _skip_uniforms_compiled(rng, n, jumps):
    """The compiled ``skip_uniforms``: NumPy's ``pcg64_state`` is {pcg64_random_t *pcg_state;
    int has_uint32; uint32_t uinteger}; the jump rewrites the 128-bit state behind
    ``pcg_state`` and leaves the half word as it is."""

    def impl(rng, n, jumps):
        if not jumps:
            for _ in range(n):
                rng.random()
            return
        if n <= 0:
            return
        outer = nb.carray(_bitgen_state(rng.bit_generator), 1)
        words = nb.carray(_as_u64_pointer(outer[0]), 4)
        lcg128_advance(words, n)

    return impl
