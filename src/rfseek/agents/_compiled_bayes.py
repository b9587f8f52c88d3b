"""Compiled per-epoch work of the Bayesian localizer (``bayes``, ``bayes-ptx``, map known).

``agents/bayes.py``'s ``BayesNavigator`` is the reference; these numba functions (``nogil``)
do its filter update and its planner on arrays, with the same results bit for bit, so that
``engine/navloop.py`` runs a whole episode without the GIL. Three things make that exact:

- **NumPy's own elementwise loops.** On x86-64 NumPy evaluates ``log10``, ``exp``, ``hypot``
  (and SciPy's ``ndtr``, ``log``) with its SIMD kernels, which differ from the C library's
  in the last bit for a few per cent of inputs; the compiled code calls those very loops
  (``numpy.ufunc._get_strided_loop``, the low-level access NumPy provides for compiled
  callers), with the strides NumPy uses, never a re-implementation.
- **Fixed summation orders**: the pairwise sum of ``ndarray.sum``, and the weighted mean
  path loss over a window's points in one fixed order, ``weighted_rows`` (4-lane FMA
  accumulation reduced (l0 + l2) + (l1 + l3), then the tail: the order of OpenBLAS's
  Haswell/Zen dgemv kernel), which ``BayesNavigator`` calls too. ``loss @ weight`` rounded
  as each CPU's BLAS kernel does (OpenBLAS's Sandy Bridge and SkylakeX kernels sum in
  another order), so the episodes depended on the CPU; with the one order they do not.
  ``blas_order_holds()`` says whether this machine's ``@`` happens to agree (a diagnostic:
  nothing depends on it).
- **Constants where the loops saturate**: exp(x) is +0 for x ≤ −746 and SciPy's ndtr is 1
  for x ≥ 9 and 0 for x ≤ −40, so ``log_posterior`` calls those loops only on the other
  elements (once the posterior has concentrated, few). ``saturation_holds()`` checks the
  constants and that a loop's value does not depend on an element's place in the buffer;
  where it fails every element is evaluated.
- **The same distance fields**: the geodesic field of each MAP target is
  ``world.distance.geodesic_field``'s (SciPy's Dijkstra's values, bit for bit): read from the
  process's cache under the GIL when the target changes (a numba ``objmode`` block), or,
  if missing, computed by ``grid_dijkstra`` without the GIL and then cached.
"""

from __future__ import annotations

import ctypes
import functools
import math
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from scipy import special

__all__ = [
    "LOOP_EXP",
    "LOOP_HYPOT",
    "LOOP_LOG",
    "LOOP_LOG10",
    "LOOP_NDTR",
    "blas_order_holds",
    "field_at",
    "gemv_cols",
    "gemv_rows",
    "hypothesis_log_p",
    "log_posterior",
    "map_hypothesis",
    "mean_pathloss_db",
    "pairwise_sum",
    "saturation_holds",
    "ufunc1",
    "ufunc1_unsaturated",
    "ufunc2",
    "ufunc_loops",
    "weighted_rows",
]

LOOP_LOG10, LOOP_EXP, LOOP_HYPOT, LOOP_NDTR, LOOP_LOG = 0, 1, 2, 3, 4
_UFUNCS: tuple[tuple[Any, int], ...] = (
    (np.log10, 1),
    (np.exp, 1),
    (np.hypot, 2),
    (special.ndtr, 1),
    (np.log, 1),
)
_CAPSULE = b"numpy_1.24_ufunc_call_info"


class _CallInfo(ctypes.Structure):
    """NumPy's ``ufunc_call_info`` (see ``numpy.ufunc._get_strided_loop``)."""

    _fields_ = [
        ("strided_loop", ctypes.c_void_p),
        ("context", ctypes.c_void_p),
        ("auxdata", ctypes.c_void_p),
        ("requires_pyapi", ctypes.c_ubyte),
        ("no_floatingpoint_errors", ctypes.c_ubyte),
    ]


_capsules: list[Any] = []  # NumPy ties each loop's auxdata to its capsule: keep them alive


@functools.cache
def ufunc_loops() -> npt.NDArray[np.int64]:
    """(5, 3) [loop, context, auxdata] addresses of the float64 loops of log10, exp, hypot,
    ndtr and log, for contiguous operands (rows ``LOOP_*``)."""
    get = ctypes.pythonapi.PyCapsule_GetPointer
    get.restype = ctypes.c_void_p
    get.argtypes = [ctypes.py_object, ctypes.c_char_p]
    out = np.zeros((len(_UFUNCS), 3), dtype=np.int64)
    f8 = np.dtype(np.float64)
    for row, (ufunc, nin) in enumerate(_UFUNCS):
        _, info = ufunc._resolve_dtypes_and_context((f8,) * nin + (None,))
        ufunc._get_strided_loop(info, fixed_strides=(8,) * (nin + 1))
        _capsules.append(info)
        call = _CallInfo.from_address(get(info, _CAPSULE))
        if call.requires_pyapi:  # pragma: no cover - float64 loops never need the GIL
            raise RuntimeError(f"numpy's {ufunc.__name__} loop needs the GIL")
        out[row] = (call.strided_loop, call.context, call.auxdata)
    out.setflags(write=False)
    return out


def _call_loop_typer(typingctx, fn, ctx, data, dims, strides, aux):
    """Call a NumPy strided loop at address ``fn``: loop(context, data, dims, strides, aux)."""
    sig = types.int32(types.int64, types.int64, types.int64, types.int64, types.int64,
                      types.int64)  # fmt: skip

    def codegen(context, builder, signature, args):
        i8p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.IntType(32), [i8p] * 5)
        callee = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(callee, [builder.inttoptr(a, i8p) for a in args[1:]])

    return sig, codegen


def _fma_typer(typingctx, a, b, c):
    """a·b + c rounded once (IEEE fused multiply-add)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(d, [d, d, d]),
                                            "llvm.fma.f64")  # fmt: skip
        return builder.call(fn, args)

    return sig, codegen


_call_loop: Any = intrinsic(_call_loop_typer)
_fma: Any = intrinsic(_fma_typer)


@nb.njit(cache=True, nogil=True)
def ufunc1(
    loops: npt.NDArray[np.int64],
    which: int,
    x: npt.NDArray[np.float64],
    out: npt.NDArray[np.float64],
    n: int,
) -> None:
    """out[:n] = f(x[:n]) by NumPy's float64 loop ``which`` (contiguous 1-D buffers)."""
    data = np.empty(2, dtype=np.int64)
    data[0] = x.ctypes.data
    data[1] = out.ctypes.data
    dims = np.full(1, n, dtype=np.int64)
    strides = np.full(2, 8, dtype=np.int64)
    _call_loop(loops[which, 0], loops[which, 1], data.ctypes.data, dims.ctypes.data,
               strides.ctypes.data, loops[which, 2])  # fmt: skip


@nb.njit(cache=True, nogil=True)
def ufunc2(
    loops: npt.NDArray[np.int64],
    which: int,
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    out: npt.NDArray[np.float64],
    n: int,
) -> None:
    """out[:n] = f(x[:n], y[:n]) by NumPy's float64 loop ``which`` (contiguous buffers)."""
    data = np.empty(3, dtype=np.int64)
    data[0] = x.ctypes.data
    data[1] = y.ctypes.data
    data[2] = out.ctypes.data
    dims = np.full(1, n, dtype=np.int64)
    strides = np.full(3, 8, dtype=np.int64)
    _call_loop(loops[which, 0], loops[which, 1], data.ctypes.data, dims.ctypes.data,
               strides.ctypes.data, loops[which, 2])  # fmt: skip


@nb.njit(cache=True, nogil=True)
def _block_sum(a: npt.NDArray[np.float64], lo: int, n: int) -> float:
    """NumPy's pairwise-sum leaf (n ≤ 128): sequential below 8, else 8 accumulators."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        j = lo + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@nb.njit(cache=True, nogil=True)
def pairwise_sum(a: npt.NDArray[np.float64], lo: int, n: int) -> float:
    """Σ a[lo : lo + n] in NumPy's pairwise order (``ndarray.sum`` of a contiguous array):
    blocks of at most 128, halves split at a multiple of 8 (its recursion, on a stack)."""
    frame_lo = np.empty(64, dtype=np.int64)
    frame_n = np.empty(64, dtype=np.int64)
    stage = np.zeros(64, dtype=np.int64)
    values = np.empty(64)
    frame_lo[0], frame_n[0], stage[0] = lo, n, 0
    top, n_values = 1, 0
    while top > 0:
        f = top - 1
        if frame_n[f] <= 128:
            values[n_values] = _block_sum(a, frame_lo[f], frame_n[f])
            n_values += 1
            top -= 1
            continue
        half = frame_n[f] // 2
        half -= half % 8
        if stage[f] == 0:  # the left half first
            stage[f] = 1
            frame_lo[top], frame_n[top], stage[top] = frame_lo[f], half, 0
            top += 1
        elif stage[f] == 1:  # then the right half
            stage[f] = 2
            frame_lo[top], frame_n[top], stage[top] = frame_lo[f] + half, frame_n[f] - half, 0
            top += 1
        else:  # left + right
            values[n_values - 2] = values[n_values - 2] + values[n_values - 1]
            n_values -= 1
            top -= 1
    return values[0]


@nb.njit(cache=True, nogil=True)
def gemv_rows(
    mat: npt.NDArray[np.float64], m: int, w: npt.NDArray[np.float64], out: npt.NDArray[np.float64]
) -> None:
    """out[i] = Σ_j mat[i, j]·w[j] over j < m, in the order of ``mat[:, :m] @ w[:m]`` (the
    BLAS dgemv kernel: 4-lane FMA accumulation reduced (l0 + l2) + (l1 + l3), then the last
    m mod 4 terms)."""
    m4 = m - m % 4
    for i in range(mat.shape[0]):
        y = 0.0
        if m4:
            l0 = l1 = l2 = l3 = 0.0
            for j in range(0, m4, 4):
                l0 = _fma(mat[i, j], w[j], l0)
                l1 = _fma(mat[i, j + 1], w[j + 1], l1)
                l2 = _fma(mat[i, j + 2], w[j + 2], l2)
                l3 = _fma(mat[i, j + 3], w[j + 3], l3)
            y = (l0 + l2) + (l1 + l3)
        tail = m - m4
        if tail == 1:
            y = _fma(mat[i, m4], w[m4], y)
        elif tail >= 2:
            e = _fma(mat[i, m4], w[m4], mat[i, m4 + 1] * w[m4 + 1])
            if tail == 3:
                e = _fma(mat[i, m4 + 2], w[m4 + 2], e)
            y = y + e
        out[i] = y


@nb.njit(cache=True, nogil=True)
def gemv_cols(
    mat_t: npt.NDArray[np.float64],
    n_rows: int,
    m: int,
    w: npt.NDArray[np.float64],
    out: npt.NDArray[np.float64],
) -> None:
    """``gemv_rows`` of the (n_rows, m) matrix stored column-major in ``mat_t`` (column j
    at ``j·n_rows``): the same arithmetic per row, vectorised across rows."""
    m4 = m - m % 4
    tail = m - m4
    for i in range(n_rows):
        out[i] = 0.0
    for j in range(0, m4, 4):
        c0 = mat_t[j * n_rows : (j + 1) * n_rows]
        c1 = mat_t[(j + 1) * n_rows : (j + 2) * n_rows]
        c2 = mat_t[(j + 2) * n_rows : (j + 3) * n_rows]
        c3 = mat_t[(j + 3) * n_rows : (j + 4) * n_rows]
        if j == 0:
            lanes = np.zeros((4, n_rows))
        for i in range(n_rows):
            lanes[0, i] = _fma(c0[i], w[j], lanes[0, i])
            lanes[1, i] = _fma(c1[i], w[j + 1], lanes[1, i])
            lanes[2, i] = _fma(c2[i], w[j + 2], lanes[2, i])
            lanes[3, i] = _fma(c3[i], w[j + 3], lanes[3, i])
    if m4:
        for i in range(n_rows):
            out[i] = (lanes[0, i] + lanes[2, i]) + (lanes[1, i] + lanes[3, i])
    if tail == 1:
        c0 = mat_t[m4 * n_rows : (m4 + 1) * n_rows]
        for i in range(n_rows):
            out[i] = _fma(c0[i], w[m4], out[i])
    elif tail >= 2:
        c0 = mat_t[m4 * n_rows : (m4 + 1) * n_rows]
        c1 = mat_t[(m4 + 1) * n_rows : (m4 + 2) * n_rows]
        for i in range(n_rows):
            e = _fma(c0[i], w[m4], c1[i] * w[m4 + 1])
            if tail == 3:
                e = _fma(mat_t[(m4 + 2) * n_rows + i], w[m4 + 2], e)
            out[i] = out[i] + e


def weighted_rows(
    mat: npt.NDArray[np.float64], weight: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """(n,) Σ_j mat[i, j]·weight[j] of an (n, m) matrix in ``gemv_rows``' fixed order (the
    same bits on every CPU, unlike ``mat @ weight``, whose order is the BLAS kernel's)."""
    mat = np.ascontiguousarray(mat, dtype=np.float64)
    weight = np.ascontiguousarray(weight, dtype=np.float64)
    if mat.ndim != 2 or weight.shape != (mat.shape[1],):
        raise ValueError(f"weighted_rows: shapes {mat.shape} and {weight.shape} do not match")
    out = np.empty(mat.shape[0])
    gemv_rows(mat, mat.shape[1], weight, out)
    return out


@functools.cache
def blas_order_holds(n_rows: int = 1031) -> bool:
    """True if this machine's ``@`` gives ``gemv_rows``' bits, for 1..8 columns (OpenBLAS's
    Haswell/Zen kernel; a diagnostic, the navigators use ``weighted_rows`` everywhere)."""
    rng = np.random.default_rng(20261215)
    for m in range(1, 9):
        mat = np.ascontiguousarray(rng.uniform(40.0, 130.0, (n_rows, m)))
        w = rng.uniform(0.0, 1.0, m)
        w /= w.sum()
        out = np.empty(n_rows)
        gemv_rows(mat, m, w, out)
        out_t = np.empty(n_rows)
        gemv_cols(np.ascontiguousarray(mat.T).reshape(-1), n_rows, m, w, out_t)
        if not (np.array_equal(out, mat @ w) and np.array_equal(out_t, mat @ w)):
            return False
    return True


# -- the filter and the planner ---------------------------------------------------------


@nb.njit(cache=True, nogil=True)
def mean_pathloss_db(
    loops: npt.NDArray[np.int64],
    hx: npt.NDArray[np.float64],
    hy: npt.NDArray[np.float64],
    along_m: npt.NDArray[np.float64],
    lines: npt.NDArray[np.float64],
    x0: float,
    y0: float,
    ux: float,
    uy: float,
    flown_m: float,
    work: npt.NDArray[np.float64],
    out: npt.NDArray[np.float64],
) -> None:
    """``BayesNavigator._mean_pathloss_db`` (dB average) into ``out`` (K,); ``work`` holds
    at least 2·K·len(along_m) values."""
    m = along_m.shape[0]
    k = int(np.searchsorted(along_m, flown_m))  # side="left"
    pts = np.empty(m)
    wts = np.empty(m)
    if k < m:
        mm = k + 1
        for j in range(k):
            pts[j] = along_m[j]
            wts[j] = 1.0 / m
        pts[k] = flown_m
        wts[k] = float(m - k) / m
    else:
        mm = m
        for j in range(m):
            pts[j] = along_m[j]
            wts[j] = 1.0 / m
    px = np.empty(mm)
    py = np.empty(mm)
    for j in range(mm):
        px[j] = x0 + pts[j] * ux
        py[j] = y0 + pts[j] * uy
    a1, b1, a2, b2, d2_min, use_max = lines[0], lines[1], lines[2], lines[3], lines[4], lines[5]
    n_h = hx.shape[0]
    size = n_h * mm
    # Column-major (point j, hypothesis i) buffers: the elementwise steps do not depend on
    # the layout, and the weighted sum keeps each row's order (gemv_cols).
    d2 = work[:size]
    for j in range(mm):
        pxj = px[j]
        pyj = py[j]
        col = d2[j * n_h : (j + 1) * n_h]
        for i in range(n_h):
            dx = hx[i] - pxj
            dy = hy[i] - pyj
            col[i] = max(dx * dx + dy * dy, d2_min)
    loss = work[size : 2 * size]
    ufunc1(loops, LOOP_LOG10, d2, loss, size)
    if use_max:
        for e in range(size):
            loss[e] = max(a1 + b1 * loss[e], a2 + b2 * loss[e])
    else:
        for e in range(size):
            loss[e] = a1 + b1 * loss[e]
    gemv_cols(loss, n_h, mm, wts, out)


# Where NumPy's and SciPy's loops return a constant: exp(x) = +0 for x ≤ −746 (below
# ln 2^−1075), ndtr(x) = 1 for x ≥ 9 (1 − Φ(9) < 2^−54) and 0 for x ≤ −40 (Φ(−40) <
# 2^−1075). ``saturation_holds()`` checks each on this machine before the loop relies on it.
EXP_ZERO_BELOW = -746.0
NDTR_ONE_ABOVE = 9.0
NDTR_ZERO_BELOW = -40.0
MASS_FLOOR = 1e-300  # BayesNavigator.log_posterior's floor of the P_tx prior mass


@nb.njit(cache=True, nogil=True)
def ufunc1_unsaturated(
    loops: npt.NDArray[np.int64],
    which: int,
    x: npt.NDArray[np.float64],
    n: int,
    low: float,
    low_value: float,
    high: float,
    high_value: float,
) -> None:
    """x[:n] = f(x[:n]) in place by NumPy's loop ``which``, calling it only where
    low < x < high (or NaN): at or below ``low`` f is ``low_value``, at or above ``high``
    it is ``high_value`` (the constants the loop returns there: ``saturation_holds``)."""
    index = np.empty(n, dtype=np.int64)
    packed = np.empty(n)
    k = 0
    for i in range(n):
        v = x[i]
        if v <= low:
            x[i] = low_value
        elif v >= high:
            x[i] = high_value
        else:
            index[k] = i
            packed[k] = v
            k += 1
    if k:
        ufunc1(loops, which, packed, packed, k)
        for j in range(k):
            x[index[j]] = packed[j]


@functools.cache
def saturation_holds(n: int = 1031) -> bool:
    """True if NumPy's exp and SciPy's ndtr loops return the constants ``log_posterior``
    assumes beyond its cuts, and if ``ufunc1_unsaturated`` gives their loops' values for
    every element, bit for bit (elementwise loops whose result does not depend on where an
    element sits in the buffer)."""
    loops = ufunc_loops()
    rng = np.random.default_rng(20261221)
    beyond = np.concatenate([-np.logspace(np.log10(746.0), 300, 4000), [EXP_ZERO_BELOW]])
    if np.any(np.exp(beyond) != 0.0) or np.any(np.signbit(np.exp(beyond))):
        return False
    above = np.concatenate([np.logspace(np.log10(NDTR_ONE_ABOVE), 300, 4000), [np.inf]])
    below = np.concatenate([-np.logspace(np.log10(-NDTR_ZERO_BELOW), 300, 4000), [-np.inf]])
    if np.any(special.ndtr(above) != 1.0) or np.any(special.ndtr(below) != 0.0):
        return False
    if np.any(np.signbit(special.ndtr(below))) or np.any(np.log(np.ones(3)) != 0.0):
        return False
    cases = (  # (loop, ufunc, inputs, low, f(low), high, f(high))
        (LOOP_EXP, np.exp, rng.uniform(-1500.0, 5.0, n), EXP_ZERO_BELOW, 0.0, np.inf, np.inf),
        (LOOP_NDTR, special.ndtr, rng.uniform(-60.0, 20.0, n), NDTR_ZERO_BELOW, 0.0,
         NDTR_ONE_ABOVE, 1.0),
    )  # fmt: skip
    for which, ufunc, x, low, low_value, high, high_value in cases:
        x[::97] = np.nan
        got = x.copy()
        ufunc1_unsaturated(loops, which, got, n, low, low_value, high, high_value)
        if not np.array_equal(got, ufunc(x), equal_nan=True):
            return False
    return True


@nb.njit(cache=True, nogil=True, inline="always")
def _known_ptx_log_l(s0: float, s1: float, s2: float, p_tx_dbm: float) -> float:
    """A hypothesis' log likelihood with P_tx known: −½ (S2 − 2 P S1 + P² S0)."""
    p = p_tx_dbm
    return -0.5 * (s2 - 2.0 * p * s1 + p * p * s0)


@nb.njit(cache=True, nogil=True, inline="always")
def _quad_log_l(s0: float, s1: float, s2: float) -> float:
    """The P_tx-free part of a hypothesis' log likelihood with P_tx unknown,
    −½ (S2 − S1·(S1/S0)) (its maximum over P_tx, at P_tx = S1/S0): an upper bound, the mass
    term is ≤ 0."""
    return -0.5 * (s2 - s1 * (s1 / s0))


@nb.njit(cache=True, nogil=True)
def hypothesis_log_p(
    loops: npt.NDArray[np.int64],
    s0: float,
    s1: npt.NDArray[np.float64],
    s2: npt.NDArray[np.float64],
    log_prior: npt.NDArray[np.float64],
    estimate_p_tx: bool,
    p_tx_dbm: float,
    lo_dbm: float,
    hi_dbm: float,
    index: npt.NDArray[np.int64],
    k: int,
    saturate: bool,
    work: npt.NDArray[np.float64],
    out: npt.NDArray[np.float64],
) -> None:
    """out[j] = the unnormalised log posterior log_l + log prior of hypothesis ``index[j]``
    (j < k), ``BayesNavigator.log_posterior``'s arithmetic before its normaliser: log_l = 0
    with no reading (S0 = 0), −½ (S2 − 2 P S1 + P² S0) with P_tx known, and with P_tx
    unknown −½ (S2 − S1·m) + log max[Φ((hi − m)/s) − Φ((lo − m)/s), 10^−300], m = S1/S0,
    s = 1/√S0 (ndtr and log by NumPy's and SciPy's loops; ``saturate``: only where not
    constant, ``ufunc1_unsaturated``). ``work`` holds at least 2·k. Every caller
    (``log_posterior``, ``map_hypothesis``) takes its per-hypothesis terms from here."""
    if s0 == 0.0:
        for j in range(k):
            out[j] = 0.0 + log_prior[index[j]]
        return
    if not estimate_p_tx:
        for j in range(k):
            i = index[j]
            out[j] = _known_ptx_log_l(s0, s1[i], s2[i], p_tx_dbm) + log_prior[i]
        return
    s = 1.0 / math.sqrt(s0)
    zh = work[:k]
    zl = work[k : 2 * k]
    for j in range(k):
        m = s1[index[j]] / s0
        zh[j] = (hi_dbm - m) / s
        zl[j] = (lo_dbm - m) / s
    if saturate:
        ufunc1_unsaturated(loops, LOOP_NDTR, zh, k, NDTR_ZERO_BELOW, 0.0, NDTR_ONE_ABOVE, 1.0)
        ufunc1_unsaturated(loops, LOOP_NDTR, zl, k, NDTR_ZERO_BELOW, 0.0, NDTR_ONE_ABOVE, 1.0)
    else:
        ufunc1(loops, LOOP_NDTR, zh, zh, k)
        ufunc1(loops, LOOP_NDTR, zl, zl, k)
    for j in range(k):
        zh[j] = max(zh[j] - zl[j], MASS_FLOOR)
    if saturate:  # mass lies in [floor, 1]: log 1 = 0, the floor's log once
        floor = np.full(1, MASS_FLOOR)
        ufunc1(loops, LOOP_LOG, floor, floor, 1)
        ufunc1_unsaturated(loops, LOOP_LOG, zh, k, MASS_FLOOR, floor[0], 1.0, 0.0)
    else:
        ufunc1(loops, LOOP_LOG, zh, zh, k)
    for j in range(k):
        i = index[j]
        out[j] = (_quad_log_l(s0, s1[i], s2[i]) + zh[j]) + log_prior[i]


@nb.njit(cache=True, nogil=True)
def log_posterior(
    loops: npt.NDArray[np.int64],
    s0: float,
    s1: npt.NDArray[np.float64],
    s2: npt.NDArray[np.float64],
    log_prior: npt.NDArray[np.float64],
    estimate_p_tx: bool,
    p_tx_dbm: float,
    lo_dbm: float,
    hi_dbm: float,
    work: npt.NDArray[np.float64],
    out: npt.NDArray[np.float64],
    saturate: bool = False,
) -> None:
    """``BayesNavigator.log_posterior`` into ``out`` (K,); ``work`` holds at least 4·K.

    ``saturate`` (where ``saturation_holds()``): exp and ndtr are evaluated only where they
    are not constant (most hypotheses once the posterior has concentrated), the same values.
    """
    n_h = s1.shape[0]
    log_l = work[:n_h]
    hypothesis_log_p(
        loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx_dbm, lo_dbm, hi_dbm,
        np.arange(n_h), n_h, saturate, work[n_h : 3 * n_h], log_l,
    )  # fmt: skip
    top = -math.inf
    for i in range(n_h):
        top = max(top, log_l[i])
    shifted = work[3 * n_h : 4 * n_h]
    for i in range(n_h):
        shifted[i] = log_l[i] - top
    if saturate:
        ufunc1_unsaturated(loops, LOOP_EXP, shifted, n_h, EXP_ZERO_BELOW, 0.0, math.inf, math.inf)
    else:
        ufunc1(loops, LOOP_EXP, shifted, shifted, n_h)
    norm = top + math.log(pairwise_sum(shifted, 0, n_h))
    for i in range(n_h):
        out[i] = log_l[i] - norm


_NEIGHBOUR_DY = np.array([-1, -1, -1, 0, 0, 0, 1, 1, 1])
_NEIGHBOUR_DX = np.array([-1, 0, 1, -1, 0, 1, -1, 0, 1])


@nb.njit(cache=True, nogil=True)
def field_at(
    loops: npt.NDArray[np.int64],
    field: npt.NDArray[np.float64],
    ny: int,
    nx: int,
    cell_m: float,
    xs: npt.NDArray[np.float64],
    ys: npt.NDArray[np.float64],
    n: int,
    out: npt.NDArray[np.float64],
) -> None:
    """``world.distance.field_at`` at the first ``n`` points into ``out``."""
    gx = np.empty(9 * n)
    gy = np.empty(9 * n)
    base = np.empty(9 * n)
    for p in range(n):
        ix = math.floor(xs[p] / cell_m)
        iy = math.floor(ys[p] / cell_m)
        for k in range(9):
            jy = iy + _NEIGHBOUR_DY[k]
            jx = ix + _NEIGHBOUR_DX[k]
            e = 9 * p + k
            inside = jy >= 0 and jy < ny and jx >= 0 and jx < nx
            base[e] = field[jy * nx + jx] if inside else math.inf
            gx[e] = (jx + 0.5) * cell_m - xs[p]
            gy[e] = (jy + 0.5) * cell_m - ys[p]
    ufunc2(loops, LOOP_HYPOT, gx, gy, gx, 9 * n)
    for p in range(n):
        best = math.inf
        for k in range(9):
            best = min(best, base[9 * p + k] + gx[9 * p + k])
        out[p] = best


PRUNE_BELOW_NATS = 748.0  # a hypothesis this far below the best's log posterior: exp is +0
# The maximum of the unnormalised log posterior L this far (relative, times 1 + |L|) above
# every other hypothesis' is the normalised one's too, whatever the normaliser rounds to.
UNIQUE_MARGIN_REL = 1e-9


@nb.njit(cache=True, nogil=True)
def _unique_max(values: npt.NDArray[np.float64], n: int, exclude: int, below: float) -> bool:
    """True if every values[:n] but ``values[exclude]`` is below ``below``."""
    for j in range(n):  # noqa: SIM110 (numba compiles no generator in all())
        if j != exclude and not values[j] < below:
            return False
    return True


@nb.njit(cache=True, nogil=True)
def _known_ptx_map(
    loops: npt.NDArray[np.int64],
    s0: float,
    s1: npt.NDArray[np.float64],
    s2: npt.NDArray[np.float64],
    log_prior: npt.NDArray[np.float64],
    estimate_p_tx: bool,
    p_tx_dbm: float,
    work: npt.NDArray[np.float64],
    log_p: npt.NDArray[np.float64],
) -> int:
    """The index of a unique maximum of ``log_posterior``'s unnormalised log_l + log prior
    (P_tx known, or no reading yet: ``hypothesis_log_p``, into ``log_p``) ahead of every
    other by ``UNIQUE_MARGIN_REL``; −1 if there is none (ties, near-ties, NaN)."""
    n_h = s1.shape[0]
    hypothesis_log_p(
        loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx_dbm, 0.0, 0.0, np.arange(n_h), n_h,
        True, work, log_p,
    )  # fmt: skip
    best = 0
    for i in range(n_h):
        if math.isnan(log_p[i]):
            return -1
        if log_p[i] > log_p[best]:
            best = i
    top = log_p[best]
    if not math.isfinite(top):
        return -1
    below = top - UNIQUE_MARGIN_REL * (1.0 + abs(top))
    return best if _unique_max(log_p, n_h, best, below) else -1


@nb.njit(cache=True, nogil=True)
def map_hypothesis(
    loops: npt.NDArray[np.int64],
    s0: float,
    s1: npt.NDArray[np.float64],
    s2: npt.NDArray[np.float64],
    log_prior: npt.NDArray[np.float64],
    estimate_p_tx: bool,
    p_tx_dbm: float,
    lo_dbm: float,
    hi_dbm: float,
    work: npt.NDArray[np.float64],
    out: npt.NDArray[np.float64],
    saturate: bool,
) -> int:
    """``argmax(log_posterior(...))``, the same index; ``out`` (K,) is scratch (where the
    normaliser is computed, the log posterior where it can be the maximum, −inf elsewhere);
    ``work`` holds at least 5·K.

    With ``saturate``, the normaliser is skipped where the maximum is unique by a margin:
    log_posterior subtracts one number (the normaliser) from every unnormalised value L,
    and rounding is monotone, so an L above every other by ``UNIQUE_MARGIN_REL``·(1 + |L|)
    (far more than the rounding of values within log K of 0) stays the only maximum, and
    ``argmax`` returns it; ties and near-ties take the full evaluation below.

    With P_tx unknown (``bayes-ptx``) and ``saturate``, the P_tx mass term log[Φ(·) − Φ(·)]
    (two ndtr per hypothesis) is evaluated only for hypotheses that can matter: the term is
    ≤ 0, so u = −½(S2 − S1²/S0) + log prior bounds a hypothesis' log posterior from above
    (rounding is monotone), and one whose u lies ``PRUNE_BELOW_NATS`` below the exact value
    L of the hypothesis with the largest u is below the maximum by more than 746 nats: its
    exp is +0 in the normaliser (adding +0 leaves the pairwise sum's bits) and it is not the
    maximum. Elsewhere every hypothesis is evaluated (``log_posterior``).
    """
    n_h = s1.shape[0]
    if saturate and not (estimate_p_tx and s0 != 0.0):
        best = _known_ptx_map(loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx_dbm, work, out)
        if best >= 0:
            return best
    if not (estimate_p_tx and saturate and s0 != 0.0):
        log_posterior(
            loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx_dbm, lo_dbm, hi_dbm, work, out,
            saturate,
        )  # fmt: skip
        return int(np.argmax(out))
    bound = work[:n_h]  # −½ (S2 − S1²/S0) + log prior ≥ the log posterior (unnormalised)
    best = 0
    has_nan = False
    for i in range(n_h):
        bound[i] = _quad_log_l(s0, s1[i], s2[i]) + log_prior[i]
        has_nan = has_nan or math.isnan(bound[i])
        if bound[i] > bound[best]:  # the first maximum
            best = i
    if has_nan:  # NaN's own argmax rule: the full evaluation
        log_posterior(
            loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx_dbm, lo_dbm, hi_dbm, work, out,
            saturate,
        )  # fmt: skip
        return int(np.argmax(out))
    index = np.empty(n_h, dtype=np.int64)
    terms = work[n_h : 3 * n_h]  # hypothesis_log_p's scratch
    log_l = work[3 * n_h : 4 * n_h]
    index[0] = best  # the exact log posterior (before normalising) of ``best``
    hypothesis_log_p(
        loops, s0, s1, s2, log_prior, True, p_tx_dbm, lo_dbm, hi_dbm, index, 1, True, terms,
        log_l,
    )  # fmt: skip
    exact_best = log_l[0]
    # First the hypotheses whose bound reaches within the margin of ``exact_best``: every
    # other lies below the maximum by more than the margin. Where one of them is the unique
    # maximum by the margin, it is the answer (the same ``log_l`` arithmetic as below).
    near = exact_best - UNIQUE_MARGIN_REL * (1.0 + abs(exact_best))
    k = 0
    for i in range(n_h):
        if bound[i] >= near:
            index[k] = i
            k += 1
    hypothesis_log_p(
        loops, s0, s1, s2, log_prior, True, p_tx_dbm, lo_dbm, hi_dbm, index, k, True, terms,
        log_l,
    )  # fmt: skip
    first = 0
    for j in range(k):
        if log_l[j] > log_l[first]:
            first = j
    top = log_l[first]
    if math.isfinite(top) and top >= exact_best:
        below = top - UNIQUE_MARGIN_REL * (1.0 + abs(exact_best))
        if near <= below and _unique_max(log_l, k, first, below):
            return int(index[first])
    cut = exact_best - PRUNE_BELOW_NATS
    k = 0
    for i in range(n_h):
        out[i] = -math.inf
        if bound[i] >= cut:
            index[k] = i
            k += 1
    hypothesis_log_p(
        loops, s0, s1, s2, log_prior, True, p_tx_dbm, lo_dbm, hi_dbm, index, k, True, terms,
        log_l,
    )  # fmt: skip
    top = -math.inf
    for j in range(k):
        top = max(top, log_l[j])
    packed = terms  # the kept hypotheses' shifted values, then their exp
    for j in range(k):
        packed[j] = log_l[j] - top
    ufunc1_unsaturated(loops, LOOP_EXP, packed, k, EXP_ZERO_BELOW, 0.0, math.inf, math.inf)
    shifted = work[4 * n_h : 5 * n_h]
    for i in range(n_h):
        shifted[i] = 0.0
    for j in range(k):
        shifted[index[j]] = packed[j]
    norm = top + math.log(pairwise_sum(shifted, 0, n_h))
    for j in range(k):
        out[index[j]] = log_l[j] - norm
    return int(np.argmax(out))
