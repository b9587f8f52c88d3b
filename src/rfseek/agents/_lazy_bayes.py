"""The Bayesian filter's readings applied lazily, with the same bits (``bayes``, ``bayes-ptx``).

The compiled loop (``engine/navloop.py: run_bayes_episode``) reads the posterior only
through ``map_hypothesis``: the index of the largest unnormalised log posterior, or, where
that maximum is not unique by ``UNIQUE_MARGIN_REL``, the full evaluation. A hypothesis far
below the maximum takes no part in that answer, so its reading (the window's mean path loss,
K·m log10 per leg, most of a cold epoch) can wait: it is kept in a log and applied later, in
the original order, by the original arithmetic (``mean_pathloss_db`` per hypothesis row,
then ``s1 += w·r``, ``s2 += w·r·r``), before anything reads that hypothesis again. Its
sufficient statistics then hold the very bits they would hold had every reading been
applied at once; nothing else depends on the order in which hypotheses are brought up to
date (each row's arithmetic is its own: ``gemv_cols``, NumPy's elementwise log10 loop,
``lazy_holds``).

When a waiting hypothesis must be brought up to date is decided by a rigorous upper bound on
its current value. In exact arithmetic on the stored sums, a reading r (weight w) lowers a
hypothesis' log likelihood with P_tx known by ½·w·(r − P)² and the P_tx-free part with P_tx
unknown, −½·(S2 − S1²/S0), by ½·(S0·w/S0')·(r − m)² (Welford's update, m = S1/S0 before the
reading, S0' = S0 + w after): never raises it. For a waiting reading, r = P̄ − (b − PL̄)
lies in an interval known without the log10 of the leg's K·m points: PL̄ = a + b·Σ w_j
log10 d²_j, and g(s) = log10 d²(s) along the leg stays within ½·max|g''|·Σ w_j (s_j − s̄)²
of g at the points' weighted mean s̄ (Taylor; |g''| ≤ (2/ln 10)/min d², the squared
distance to the leg segment), with log10 of that one squared distance by a quintic in the
mantissa (error below ``LOG2_ERR``); a hypothesis within the floor d_min of the leg takes
the loss at the floor and at the far end of the floor plan. Each waiting reading adds a
lower bound of the drop to ``drop`` (and, P_tx unknown, moves an interval of m), and a
hypothesis whose value at its last update, less that bound, plus a slack for every rounding
on the way (``SLACK_REL``, ``BOUND_REL``: 10⁵ times the worst case), plus (P_tx unknown) a
bound on its log mass term from m's interval, is below the threshold the MAP's answer
depends on, waits; the others are brought up to date and evaluated exactly. Where the
answer needs more (ties, near-ties, a non-finite value), every hypothesis is brought up to
date and the original ``map_hypothesis`` runs on the full arrays.
"""

from __future__ import annotations

import functools
import math

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.agents._compiled_bayes import (
    LOOP_LOG10,
    UNIQUE_MARGIN_REL,
    _known_ptx_log_l,
    _quad_log_l,
    _unique_max,
    hypothesis_log_p,
    map_hypothesis,
    mean_pathloss_db,
    ufunc1,
    ufunc_loops,
)
from rfseek.world.geometry import HEADING_UX, HEADING_UY

__all__ = [
    "LOG2_ERR",
    "LOG2_POLY",
    "lazy_applies",
    "lazy_holds",
    "lazy_map",
    "lazy_reading_bounds",
    "lazy_state",
    "lazy_sync",
]

# log2(1 + t) on [0, 1] by the quintic t·(C1 + t·(C2 + …)) (a near-minimax fit): its error is
# below LOG2_ERR everywhere (1.434e-5 at most on 2^20 + 1 points; its slope is below 6.6, so
# below 1.75e-5 between them: ``tests/agents/test_lazy_bayes.py``).
LOG2_POLY = (1.4419657167, -0.7096640381, 0.4176001774, -0.1962757083, 0.0463881923)
LOG2_ERR = 2e-5
_C1, _C2, _C3, _C4, _C5 = LOG2_POLY
_LOG10_2 = math.log10(2.0)
_LN2 = math.log(2.0)
_LN10 = math.log(10.0)
_MANTISSA = 0x000FFFFFFFFFFFFF
_ONE = 0x3FF0000000000000  # the bits of 1.0
# Relative slack of the interval bounds (path loss, residual, squared distance) and of a
# waiting hypothesis' value: every rounding on the way is below 2^−50 relative (a few
# operations per term, a few terms per reading and per reading waited), 10⁵ times less.
BOUND_REL = 1e-9
SLACK_REL = 1e-10
# Rows of the per-hypothesis state (``lazy_state``).
VALUE, DROP, MEAN_LO, MEAN_HI = 0, 1, 2, 3


@functools.cache
def lazy_holds(n: int = 1031) -> bool:
    """True if NumPy's log10 loop gives each element the same value wherever it sits in the
    buffer and however long the buffer is (the replay evaluates a hypothesis' row among other
    rows than the full evaluation does), bit for bit, on this machine."""
    loops = ufunc_loops()
    rng = np.random.default_rng(20261222)
    x = np.exp(rng.uniform(-2.0, 12.0, n))
    full = np.empty(n)
    ufunc1(loops, LOOP_LOG10, x, full, n)
    if not np.array_equal(full, np.log10(x)):
        return False
    for lo, size in ((0, 1), (1, 3), (5, 8), (3, 17), (7, 64), (100, 931), (1030, 1)):
        part = np.ascontiguousarray(x[lo : lo + size])
        out = np.empty(size)
        ufunc1(loops, LOOP_LOG10, part, out, size)
        if not np.array_equal(out, full[lo : lo + size]):
            return False
    return True


def lazy_applies(lines: npt.NDArray[np.float64]) -> bool:
    """True if the bounds hold for this path loss (``PathLoss.lines``): one line (not the
    larger of two), its slope ≥ 0, a positive normal floor d_min², finite coefficients,
    and ``lazy_holds()``."""
    a1, b1, _, _, d2_min, use_max = (float(v) for v in lines)
    finite = all(math.isfinite(v) for v in (a1, b1, d2_min))
    return finite and use_max == 0.0 and b1 >= 0.0 and d2_min >= 2.0**-1000 and lazy_holds()


@nb.njit(cache=True, nogil=True)
def lazy_state(n_h: int, log_prior: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """(4, K) waiting state before any reading: the value at the last update (the log prior:
    both log likelihoods are ≤ 0 before rounding), the drop bound since, the interval of the
    mean S1/S0 (P_tx unknown)."""
    state = np.zeros((4, n_h))
    for i in range(n_h):
        state[VALUE, i] = log_prior[i]
    return state


@nb.njit(cache=True, nogil=True)
def _split_exponent(x: npt.NDArray[np.float64], e: npt.NDArray[np.float64]) -> None:
    """x = 2^e·(1 + t) (positive, normal): e into ``e``, 1 + t into ``x`` in place."""
    bits = x.view(np.int64)
    for i in range(x.shape[0]):
        b = bits[i]
        e[i] = float((b >> 52) - 1023)
        bits[i] = (b & _MANTISSA) | _ONE


@nb.njit(cache=True, nogil=True, error_model="numpy")  # no zero check: the loop vectorises
def _residual_bounds(
    mantissa: npt.NDArray[np.float64],
    e: npt.NDArray[np.float64],
    nearest: npt.NDArray[np.float64],
    spread: float,
    a1: float,
    b1: float,
    d2_min: float,
    pl_floor: float,
    pl_far: float,
    fixed: float,
    mean: float,
    bias: float,
    r_lo: npt.NDArray[np.float64],
    r_hi: npt.NDArray[np.float64],
) -> None:
    """Bounds on a reading's residual P̄ − (b − PL̄) per hypothesis, from 2^e·mantissa (the
    squared distance to the points' weighted mean) and ``nearest`` (a lower bound on every
    point's squared distance): PL̄ = a1 + b1·Σ w_j log10 d²_j, and Σ w_j g(s_j) of
    g(s) = log10 d²(s) lies within ½·max|g''|·Σ w_j (s_j − s̄)² of g(s̄) (Taylor about the
    weighted mean s̄: the linear term is 0), |g''| ≤ (2/ln 10)/min d²; ``spread`` [m²] is
    Σ w_j (s_j − s̄)². Where a point may lie within the floor d_min the bounds are the
    loss at the floor and at ``pl_far`` (no squared distance is larger)."""
    for i in range(mantissa.shape[0]):
        t = mantissa[i] - 1.0
        log2 = e[i] + t * (_C1 + t * (_C2 + t * (_C3 + t * (_C4 + t * _C5))))
        log10 = log2 * _LOG10_2
        curve = spread / (_LN10 * max(nearest[i], d2_min))  # floored below: not used
        half = (
            LOG2_ERR * _LOG10_2
            + curve
            + 1e-12 * (1.0 + abs(e[i]))
            + BOUND_REL * (1.0 + abs(log10) + curve)
        )
        lo = a1 + b1 * (log10 - half)
        hi = a1 + b1 * (log10 + half)
        floored = not nearest[i] > d2_min
        lo = pl_floor if floored else lo
        hi = pl_far if floored else hi
        span = fixed + abs(lo) + abs(hi) + abs(b1) * (abs(log10) + half)
        r_lo[i] = mean - (bias - lo) - BOUND_REL * span
        r_hi[i] = mean - (bias - hi) + BOUND_REL * span


@nb.njit(cache=True, nogil=True)
def _drop_known(
    r_lo: npt.NDArray[np.float64],
    r_hi: npt.NDArray[np.float64],
    p_tx_dbm: float,
    half_weight: float,
    drop: npt.NDArray[np.float64],
) -> None:
    """drop += ½·w·(distance from P_tx to [r_lo, r_hi])² (P_tx known)."""
    for i in range(drop.shape[0]):
        g1 = r_lo[i] - p_tx_dbm
        g2 = p_tx_dbm - r_hi[i]
        gap = g1 if g1 > g2 else g2
        gap = gap if gap > 0.0 else 0.0
        drop[i] += half_weight * gap * gap


@nb.njit(cache=True, nogil=True)
def _drop_ptx(
    r_lo: npt.NDArray[np.float64],
    r_hi: npt.NDArray[np.float64],
    half_coef: float,
    c: float,
    drop: npt.NDArray[np.float64],
    mean_lo: npt.NDArray[np.float64],
    mean_hi: npt.NDArray[np.float64],
) -> None:
    """Welford's drop ½·(S0·w/S0')·(r − m)² at least, over r in [r_lo, r_hi] and m in
    [mean_lo, mean_hi]; then the mean's interval after the reading, m + (w/S0')·(r − m)
    (increasing in both)."""
    for i in range(drop.shape[0]):
        m_lo = mean_lo[i]
        m_hi = mean_hi[i]
        g1 = r_lo[i] - m_hi
        g2 = m_lo - r_hi[i]
        gap = g1 if g1 > g2 else g2
        gap = gap if gap > 0.0 else 0.0
        drop[i] += half_coef * gap * gap
        widen = BOUND_REL * (1.0 + abs(m_lo) + abs(m_hi) + abs(r_lo[i]) + abs(r_hi[i]))
        mean_lo[i] = m_lo + c * (r_lo[i] - m_lo) - widen
        mean_hi[i] = m_hi + c * (r_hi[i] - m_hi) + widen


@nb.njit(cache=True, nogil=True)
def lazy_reading_bounds(
    hx: npt.NDArray[np.float64],
    hy: npt.NDArray[np.float64],
    along_m: npt.NDArray[np.float64],
    lines: npt.NDArray[np.float64],
    x0: float,
    y0: float,
    heading: int,
    flown_m: float,
    weight: float,
    bias: float,
    mean: float,
    estimate_p_tx: bool,
    p_tx_dbm: float,
    s0_before: float,
    s0_after: float,
    d2_far: float,
    state: npt.NDArray[np.float64],
    scratch: npt.NDArray[np.float64],
) -> float:
    """Fold a reading into every hypothesis' drop bound (and, P_tx unknown, its mean's
    interval) without its path loss (one line, slope ≥ 0: ``lazy_applies``); a bound on
    |r| of the reading for any hypothesis [dB]. ``d2_far`` [m²]: no squared distance on the
    floor is larger; ``scratch`` (5, K)."""
    m = along_m.shape[0]
    k = int(np.searchsorted(along_m, flown_m))  # mean_pathloss_db's points and weights
    s_first = along_m[0] if k > 0 else flown_m
    s_last = flown_m if k < m else along_m[m - 1]
    s_bar = 0.0
    for j in range(min(k, m)):
        s_bar += along_m[j] / m
    if k < m:
        s_bar += flown_m * (m - k) / m
    spread = 0.0
    for j in range(min(k, m)):
        spread += (along_m[j] - s_bar) ** 2 / m
    if k < m:
        spread += (flown_m - s_bar) ** 2 * (m - k) / m
    spread = spread * (1.0 + 1e-6) + 1e-12 * (1.0 + s_last * s_last)
    ux = HEADING_UX[heading]
    uy = HEADING_UY[heading]
    a1, b1, d2_min = lines[0], lines[1], lines[4]
    n_h = hx.shape[0]
    nearest = scratch[0]
    mantissa = scratch[1]
    e = scratch[2]
    r_lo = scratch[3]
    r_hi = scratch[4]
    bx, by = x0 + s_bar * ux, y0 + s_bar * uy  # the points' weighted mean
    base = BOUND_REL * (1.0 + x0 * x0 + y0 * y0 + s_last * s_last)
    for i in range(n_h):
        dx0 = hx[i] - x0
        dy0 = hy[i] - y0
        # The nearest point of the segment: the foot on the leg's line, clamped to it.
        foot = min(max(dx0 * ux + dy0 * uy, s_first), s_last)
        ex = dx0 - foot * ux
        ey = dy0 - foot * uy
        slack = base + BOUND_REL * (hx[i] * hx[i] + hy[i] * hy[i] + dx0 * dx0 + dy0 * dy0)
        nearest[i] = ex * ex + ey * ey - slack
        dxb = hx[i] - bx
        dyb = hy[i] - by
        mantissa[i] = max(dxb * dxb + dyb * dyb, d2_min)
    _split_exponent(mantissa, e)
    log_floor = math.log10(d2_min)
    log_far = math.log10(max(d2_far, d2_min))
    pl_floor = a1 + b1 * (log_floor - 1e-9 * (1.0 + abs(log_floor)))
    pl_far = a1 + b1 * (log_far + 1e-9 * (1.0 + abs(log_far)))
    fixed = 1.0 + abs(mean) + abs(bias) + abs(a1)
    _residual_bounds(mantissa, e, nearest, spread, a1, b1, d2_min, pl_floor, pl_far, fixed,
                     mean, bias, r_lo, r_hi)  # fmt: skip
    if estimate_p_tx:
        _drop_ptx(r_lo, r_hi, 0.5 * (s0_before * weight / s0_after), weight / s0_after,
                  state[DROP], state[MEAN_LO], state[MEAN_HI])  # fmt: skip
    else:
        _drop_known(r_lo, r_hi, p_tx_dbm, 0.5 * weight, state[DROP])
    return abs(mean) + abs(bias) + max(abs(pl_floor), abs(pl_far)) + 1.0


@nb.njit(cache=True, nogil=True)
def lazy_sync(
    loops: npt.NDArray[np.int64],
    hx: npt.NDArray[np.float64],
    hy: npt.NDArray[np.float64],
    along_m: npt.NDArray[np.float64],
    lines: npt.NDArray[np.float64],
    reads: npt.NDArray[np.float64],
    read_heading: npt.NDArray[np.int64],
    n_read: int,
    s1: npt.NDArray[np.float64],
    s2: npt.NDArray[np.float64],
    applied: npt.NDArray[np.int64],
    index: npt.NDArray[np.int64],
    n: int,
    work: npt.NDArray[np.float64],
) -> None:
    """Apply the waiting readings of hypotheses ``index[:n]``, each in its order, by the
    loop's arithmetic (``reads`` rows: x0, y0, flown, w, bias, mean). ``work`` holds at
    least (2·m + 3)·n."""
    if n == 0:
        return
    first = n_read
    for t in range(n):
        first = min(first, applied[index[t]])
    m = along_m.shape[0]
    gx = work[:n]
    gy = work[n : 2 * n]
    pl = work[2 * n : 3 * n]
    rest = work[3 * n :]
    sub = np.empty(n, dtype=np.int64)
    for k in range(first, n_read):
        cnt = 0
        for t in range(n):
            i = index[t]
            if applied[i] == k:
                sub[cnt] = i
                gx[cnt] = hx[i]
                gy[cnt] = hy[i]
                cnt += 1
        if cnt == 0:
            continue
        a = read_heading[k]
        mean_pathloss_db(
            loops, gx[:cnt], gy[:cnt], along_m, lines, reads[k, 0], reads[k, 1],
            HEADING_UX[a], HEADING_UY[a], reads[k, 2], rest[: 2 * cnt * m], pl,
        )  # fmt: skip
        weight, bias, mean = reads[k, 3], reads[k, 4], reads[k, 5]
        for t in range(cnt):
            i = sub[t]
            resid = mean - (bias - pl[t])
            s1[i] += weight * resid
            s2[i] += weight * resid * resid
            applied[i] += 1


@nb.njit(cache=True, nogil=True, inline="always")
def _exact_value(
    estimate_p_tx: bool, s0: float, s1: float, s2: float, p_tx_dbm: float, log_prior: float
) -> float:
    """What a hypothesis' state bounds: log_l + log prior (P_tx known), or the P_tx-free
    part −½(S2 − S1²/S0) + log prior (P_tx unknown; ``map_hypothesis``' bound)."""
    if estimate_p_tx:
        return _quad_log_l(s0, s1, s2) + log_prior
    return _known_ptx_log_l(s0, s1, s2, p_tx_dbm) + log_prior


@nb.njit(cache=True, nogil=True, inline="always")
def _log_mass_bound(
    mean_lo: float, mean_hi: float, lo_dbm: float, hi_dbm: float, root_s0: float
) -> float:
    """An upper bound on the computed log P_tx mass log max[Φ((hi − m)/s) − Φ((lo − m)/s),
    10^−300] (s = 1/√S0) for m in [mean_lo, mean_hi]: with z the distance of m beyond the
    prior range in units of s, the mass is at most Φ(−z) ≤ ½·exp(−z²/2) (z ≥ 0); the
    computed value at most twice that or 2^−50 (ndtr's absolute rounding near 1), and 10⁻⁶
    more (relative errors, z's rounding)."""
    z = max(0.0, max((mean_lo - hi_dbm) * root_s0, (lo_dbm - mean_hi) * root_s0))
    tail = max(-_LN2 - 0.5 * z * z, -50.0 * _LN2) + _LN2 + 1e-6 * (1.0 + z * z)
    return tail if z > 0.0 else 0.0  # (z = 0: the computed mass is at most 1)


@nb.njit(cache=True, nogil=True)
def _bring_up(
    loops: npt.NDArray[np.int64],
    hx: npt.NDArray[np.float64],
    hy: npt.NDArray[np.float64],
    along_m: npt.NDArray[np.float64],
    lines: npt.NDArray[np.float64],
    reads: npt.NDArray[np.float64],
    read_heading: npt.NDArray[np.int64],
    n_read: int,
    s0: float,
    s1: npt.NDArray[np.float64],
    s2: npt.NDArray[np.float64],
    log_prior: npt.NDArray[np.float64],
    estimate_p_tx: bool,
    p_tx_dbm: float,
    applied: npt.NDArray[np.int64],
    fresh: npt.NDArray[np.bool_],
    state: npt.NDArray[np.float64],
    index: npt.NDArray[np.int64],
    n: int,
    work: npt.NDArray[np.float64],
) -> None:
    """Bring hypotheses ``index[:n]`` up to date and their state exact (drop 0, the mean's
    interval the mean itself); mark them ``fresh``."""
    lazy_sync(loops, hx, hy, along_m, lines, reads, read_heading, n_read, s1, s2, applied,
              index, n, work)  # fmt: skip
    for t in range(n):
        i = index[t]
        state[VALUE, i] = _exact_value(estimate_p_tx, s0, s1[i], s2[i], p_tx_dbm, log_prior[i])
        state[DROP, i] = 0.0
        mean_i = s1[i] / s0
        state[MEAN_LO, i] = mean_i - BOUND_REL * (1.0 + abs(mean_i))
        state[MEAN_HI, i] = mean_i + BOUND_REL * (1.0 + abs(mean_i))
        fresh[i] = True


@nb.njit(cache=True, nogil=True)
def _fresh_values(
    loops: npt.NDArray[np.int64],
    s0: float,
    s1: npt.NDArray[np.float64],
    s2: npt.NDArray[np.float64],
    log_prior: npt.NDArray[np.float64],
    estimate_p_tx: bool,
    p_tx_dbm: float,
    lo_dbm: float,
    hi_dbm: float,
    state: npt.NDArray[np.float64],
    index: npt.NDArray[np.int64],
    k: int,
    terms: npt.NDArray[np.float64],
    values: npt.NDArray[np.float64],
) -> None:
    """values[j] = the unnormalised log posterior of up-to-date hypothesis ``index[j]``,
    ``hypothesis_log_p``'s bits."""
    if estimate_p_tx:
        hypothesis_log_p(loops, s0, s1, s2, log_prior, True, p_tx_dbm, lo_dbm, hi_dbm, index,
                         k, True, terms, values)  # fmt: skip
    else:
        for j in range(k):
            values[j] = state[VALUE, index[j]]


@nb.njit(cache=True, nogil=True)
def _upper_bounds(
    state: npt.NDArray[np.float64],
    applied: npt.NDArray[np.int64],
    n_read: int,
    log_prior: npt.NDArray[np.float64],
    scale: float,
    estimate_p_tx: bool,
    lo_dbm: float,
    hi_dbm: float,
    root_s0: float,
    upper: npt.NDArray[np.float64],
) -> None:
    """upper[i] ≥ hypothesis i's unnormalised log posterior now: its value at its last
    update less its drop bound, plus the slack of every rounding (``SLACK_REL``: the
    readings it waits for, the evaluations at both ends; ``scale`` = 1 + S0·(max|r| + |P| +
    1)² bounds |S2|, |P·S1|, P²·S0 and S1²/S0), plus, P_tx unknown, ``_log_mass_bound``."""
    value = state[VALUE]
    drop = state[DROP]
    mean_lo = state[MEAN_LO]
    mean_hi = state[MEAN_HI]
    for i in range(upper.shape[0]):
        wait = float(n_read - applied[i])
        slack = SLACK_REL * (1.0 + wait) * (scale + abs(value[i]) + abs(log_prior[i]) + drop[i])
        bound = value[i] - drop[i] + slack
        if estimate_p_tx:
            bound += _log_mass_bound(mean_lo[i], mean_hi[i], lo_dbm, hi_dbm, root_s0)
        upper[i] = bound


@nb.njit(cache=True, nogil=True)
def lazy_map(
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
    state: npt.NDArray[np.float64],
    applied: npt.NDArray[np.int64],
    n_read: int,
    r_max: float,
    reads: npt.NDArray[np.float64],
    read_heading: npt.NDArray[np.int64],
    hx: npt.NDArray[np.float64],
    hy: npt.NDArray[np.float64],
    along_m: npt.NDArray[np.float64],
    lines: npt.NDArray[np.float64],
    replay: npt.NDArray[np.float64],
) -> int:
    """``map_hypothesis(...)`` (``saturate`` on) with the readings of hypotheses that
    cannot change its answer left waiting: the same index. ``replay`` holds at least
    (2·m + 3)·K values, ``work`` and ``out`` as ``map_hypothesis``'s.

    The answer where the largest unnormalised log posterior L_g leads every other by
    UNIQUE_MARGIN_REL·(1 + |L_g| + extra): g. With P_tx known (extra 0) that is
    ``_known_ptx_map``'s own test. With P_tx unknown (extra 691) ``map_hypothesis`` takes
    its early return with g too, whichever hypothesis tops its bound: the exact value
    L_b of that one is within 690.78 (−log 10^−300, the mass floor) below its bound, which is
    at least L_g, so its margin UNIQUE_MARGIN_REL·(1 + |L_b|) is at most this one, its near
    set holds g, and every other lies below its cut. Elsewhere every hypothesis is brought
    up to date and ``map_hypothesis`` runs."""
    n_h = s1.shape[0]
    upper = work[:n_h]  # a bound on each hypothesis' log posterior now
    terms = work[n_h : 3 * n_h]
    values = work[3 * n_h : 4 * n_h]
    fresh = np.zeros(n_h, dtype=np.bool_)
    index = np.empty(n_h, dtype=np.int64)
    scale = 1.0 + s0 * (r_max + abs(p_tx_dbm) + 1.0) ** 2
    ok = s0 > 0.0 and math.isfinite(scale)
    root_s0 = math.sqrt(s0) if ok else 0.0
    _upper_bounds(state, applied, n_read, log_prior, scale, estimate_p_tx, lo_dbm, hi_dbm,
                  root_s0, upper)  # fmt: skip
    lead = 0
    for i in range(n_h):
        if upper[i] > upper[lead]:
            lead = i
    extra = 691.0 if estimate_p_tx else 0.0
    if ok:
        index[0] = lead  # the hypothesis with the largest bound, exactly
        _bring_up(loops, hx, hy, along_m, lines, reads, read_heading, n_read, s0, s1, s2,
                  log_prior, estimate_p_tx, p_tx_dbm, applied, fresh, state, index, 1,
                  replay)  # fmt: skip
        _fresh_values(loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx_dbm, lo_dbm, hi_dbm,
                      state, index, 1, terms, values)  # fmt: skip
        exact_lead = values[0]
        ok = math.isfinite(exact_lead)
    if ok:
        threshold = exact_lead - UNIQUE_MARGIN_REL * (1.0 + abs(exact_lead) + extra)
        n = 0
        for i in range(n_h):
            if not fresh[i] and upper[i] >= threshold:
                index[n] = i
                n += 1
        _bring_up(loops, hx, hy, along_m, lines, reads, read_heading, n_read, s0, s1, s2,
                  log_prior, estimate_p_tx, p_tx_dbm, applied, fresh, state, index, n,
                  replay)  # fmt: skip
        k = 0  # every waiting hypothesis now lies below the threshold
        for i in range(n_h):
            if fresh[i]:
                index[k] = i
                k += 1
        _fresh_values(loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx_dbm, lo_dbm, hi_dbm,
                      state, index, k, terms, values)  # fmt: skip
        first = 0
        for j in range(k):
            if math.isnan(values[j]):
                ok = False
            if values[j] > values[first]:
                first = j
        top = values[first]
        if ok and math.isfinite(top):
            below = top - UNIQUE_MARGIN_REL * (1.0 + abs(top) + extra)
            if threshold <= below and _unique_max(values, k, first, below):
                return int(index[first])
    # Ties, near-ties, NaN: every hypothesis up to date, then the full evaluation.
    n = 0
    for i in range(n_h):
        if not fresh[i]:
            index[n] = i
            n += 1
    _bring_up(
        loops,
        hx,
        hy,
        along_m,
        lines,
        reads,
        read_heading,
        n_read,
        s0,
        s1,
        s2,
        log_prior,
        estimate_p_tx,
        p_tx_dbm,
        applied,
        fresh,
        state,
        index,
        n,
        replay,
    )
    return map_hypothesis(
        loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx_dbm, lo_dbm, hi_dbm, work, out, True
    )
