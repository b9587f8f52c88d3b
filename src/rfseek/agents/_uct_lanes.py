"""The eight actions of one UCT node as one vector: the planner's UCB choice and best value.

numba compiles the planner's loops over the 8 actions one action at a time: eight compares and
conditional moves in a chain for the UCB choice, eight more for the node's best value. These
two intrinsics emit LLVM vector code instead (8 doubles: two AVX registers, four SSE2 ones),
with the same result bit for bit as the scalar loops of ``uct_plan_reference`` whenever no
value is NaN:

- the largest value of 8 is exact whatever the order of the comparisons;
- the scalar loop's choice, the first action with the largest Q + 2·R_b·√(ln N/n), is the
  first lane equal to that largest value (equal values are the same number, ±0 aside, and
  ±0 compare equal in both);
- the scalar best value (``max`` from −∞ in action order) is the first lane equal to the
  largest: the largest itself, unless it is zero, where the first zero's sign is taken.

The arithmetic of each lane is the scalar one (one product, one sum, the same operands).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import cast

import llvmlite.ir as ir
import numpy as np
import numpy.typing as npt
from numba.core import cgutils, types
from numba.core import config as nb_config
from numba.extending import intrinsic

__all__ = ["N_LANES", "first_max8_with", "ucb_choice8"]

N_LANES = _LANES = 8  # the actions of a node, the lanes of a vector
_I32, _I64, _F64 = ir.IntType(32), ir.IntType(64), ir.DoubleType()
_V8F, _V8I = ir.VectorType(_F64, _LANES), ir.VectorType(_I64, _LANES)


def _splat(builder: ir.IRBuilder, value: ir.Value, vector: ir.VectorType) -> ir.Value:
    """``value`` in every lane of ``vector``."""
    one = builder.insert_element(ir.Constant(vector, ir.Undefined), value, ir.Constant(_I32, 0))
    return builder.shuffle_vector(one, one, ir.Constant(ir.VectorType(_I32, _LANES), [0] * _LANES))


def _largest(builder: ir.IRBuilder, v: ir.Value) -> ir.Value:
    """The largest of the 8 lanes (a tree of ``b > a ? b : a``)."""
    n = _LANES
    while n > 1:
        half = n // 2
        halves = ir.VectorType(_I32, half)
        lo = builder.shuffle_vector(v, v, ir.Constant(halves, list(range(half))))
        hi = builder.shuffle_vector(v, v, ir.Constant(halves, list(range(half, n))))
        v = builder.select(builder.fcmp_ordered(">", hi, lo), hi, lo)
        n = half
    return builder.extract_element(v, ir.Constant(_I32, 0))


def _first_equal(builder: ir.IRBuilder, v: ir.Value, value: ir.Value) -> ir.Value:
    """The first lane (i64) of ``v`` equal to ``value`` (8 if none)."""
    equal = builder.fcmp_ordered("==", v, _splat(builder, value, _V8F))
    bits = builder.zext(builder.bitcast(equal, ir.IntType(_LANES)), _I64)
    cttz = builder.module.declare_intrinsic(
        "llvm.cttz", [_I64], ir.FunctionType(_I64, [_I64, ir.IntType(1)])
    )
    return builder.call(cttz, [bits, ir.Constant(ir.IntType(1), 0)])


def _load8(builder: ir.IRBuilder, data: ir.Value, offset: ir.Value, vector: ir.VectorType
           ) -> ir.Value:  # fmt: skip
    """The 8 elements ``data[offset .. offset + 7]`` as a vector."""
    pointer = builder.bitcast(builder.gep(data, [offset]), vector.as_pointer())
    return builder.load(pointer, align=8)


@intrinsic
def _ucb_choice8_intrinsic(typingctx, q, counts, bonus, offset, row, scale):
    """The first a < 8 of the largest ``q[offset + a] + scale·bonus[row + counts[offset + a]]``
    (uint64): ``uct_plan_reference``'s UCB choice from its table, for values without NaN."""
    sig = types.uint64(q, counts, bonus, offset, row, scale)

    def codegen(context, builder, signature, args):
        q_arr, counts_arr, bonus_arr = (
            context.make_array(ty)(context, builder, value)
            for ty, value in zip(signature.args[:3], args[:3], strict=True)
        )
        offset, row, scale = args[3:]
        n = _load8(builder, counts_arr.data, offset, _V8I)
        bonus_row = builder.gep(bonus_arr.data, [row])
        b = ir.Constant(_V8F, ir.Undefined)
        for a in range(_LANES):  # one load per lane: the table entry of each count
            n_a = builder.extract_element(n, ir.Constant(_I32, a))
            entry = builder.load(builder.gep(bonus_row, [n_a]))
            b = builder.insert_element(b, entry, ir.Constant(_I32, a))
        u = builder.fadd(
            _load8(builder, q_arr.data, offset, _V8F), builder.fmul(_splat(builder, scale, _V8F), b)
        )
        return _first_equal(builder, u, _largest(builder, u))

    return sig, codegen


@intrinsic
def _first_max8_with_intrinsic(typingctx, q, offset, lane, value):
    """``max`` from −∞ over ``q[offset .. offset + 7]`` in order, with ``q[offset + lane]``
    read as ``value`` (float64): the node's best value after its update, before it is stored
    (a vector load just after a scalar store to it would wait for the store)."""
    sig = types.float64(q, offset, lane, value)

    def codegen(context, builder, signature, args):
        q_arr = context.make_array(signature.args[0])(context, builder, args[0])
        offset, lane, value = args[1:]
        v = _load8(builder, q_arr.data, offset, _V8F)
        lanes = ir.Constant(_V8I, list(range(_LANES)))
        is_lane = builder.icmp_unsigned("==", lanes, _splat(builder, lane, _V8I))
        v = builder.select(is_lane, _splat(builder, value, _V8F), v)
        top = _largest(builder, v)
        out = cgutils.alloca_once_value(builder, top)
        with builder.if_then(builder.fcmp_ordered("==", top, ir.Constant(_F64, 0.0)), likely=False):
            # ±0: the first zero, with its sign
            builder.store(builder.extract_element(v, _first_equal(builder, v, top)), out)
        return builder.load(out)

    return sig, codegen


def _ucb_choice8_python(
    q: npt.NDArray[np.float64], counts: npt.NDArray[np.uint64], bonus: npt.NDArray[np.float64],
    offset: np.uint64, row: np.uint64, scale: float,
) -> np.uint64:  # fmt: skip
    """Pure Python (NUMBA_DISABLE_JIT=1): the scalar loop the vector one replaces."""
    best_u, chosen = -math.inf, 0
    for a in range(_LANES):
        u = q[int(offset) + a] + scale * bonus[int(row) + int(counts[int(offset) + a])]
        if u > best_u:
            best_u, chosen = u, a
    return np.uint64(chosen)


def _first_max8_with_python(
    q: npt.NDArray[np.float64], offset: np.uint64, lane: np.uint64, value: float
) -> float:
    """Pure Python (NUMBA_DISABLE_JIT=1): ``max`` from −∞ in order, lane ``lane`` as ``value``."""
    best = -math.inf
    for a in range(_LANES):
        best = max(best, value if a == int(lane) else float(q[int(offset) + a]))
    return best


_JIT = not getattr(nb_config, "DISABLE_JIT", 0)
ucb_choice8 = cast(
    "Callable[[npt.NDArray[np.float64], npt.NDArray[np.uint64], npt.NDArray[np.float64], np.uint64, np.uint64, float], np.uint64]",  # noqa: E501
    _ucb_choice8_intrinsic if _JIT else _ucb_choice8_python,
)
first_max8_with = cast(
    "Callable[[npt.NDArray[np.float64], np.uint64, np.uint64, float], float]",
    _first_max8_with_intrinsic if _JIT else _first_max8_with_python,
)
