"""Compiled per-epoch kernels of ``bayes-robust`` (docs/model.md §4.9).

The filter keeps, per hypothesis k and (n_LOS, n, L_w) triple j, the sufficient statistics
S0, S1, S2 of its pre-whitened residuals (arrays (K, J): a hypothesis's triples side by
side in memory) and an additive log-likelihood term ``extra`` (the
heavy tail's correction and the censored epochs); P0 is integrated out in closed form. These
loops replace the (J, K) numpy expressions of the first version: the Gaussian path does the
same floating-point operations in the same order (records identical per seed, except where
``ndtr`` below differs from scipy's in the last bit), without the temporaries.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["candidate_information", "fold_censored", "fold_reading", "log_likelihood", "ndtr"]


SQRT1_2 = 1.0 / math.sqrt(2.0)
DROP_NATS = 40.0  # log_likelihood: triples this far below the best are left out
INSIDE_SDS = 8.3  # 1 − Φ(8.3) < 2^−53
TABLE_STEPS = 128  # log_likelihood: table steps per standard deviation of P0
TABLE_SDS = 40.0  # and its reach beyond the prior range [standard deviations]
LOST_STEP_DB = 0.02  # fold_censored: table step [dB]
LOST_REACH_DB = 80.0  # and its reach around the floor [dB]
# Gauss–Hermite nodes and weights / √π (12 points) for the censored term's integral over
# the local mean power.
_GH_X, _GH_W = np.polynomial.hermite.hermgauss(12)
GH_X = np.ascontiguousarray(_GH_X * math.sqrt(2.0))
GH_W = np.ascontiguousarray(_GH_W / math.sqrt(math.pi))


@numba.njit(cache=True, nogil=True)
def ndtr(x: float) -> float:
    """Standard normal CDF Φ(x) (cephes' branches, as ``scipy.special.ndtr``)."""
    t = x * SQRT1_2
    z = abs(t)
    if z < SQRT1_2:
        return 0.5 + 0.5 * math.erf(t)
    y = 0.5 * math.erfc(z)
    return 1.0 - y if t > 0.0 else y


@numba.njit(cache=True, nogil=True)
def _p0_estimate(s0: float, s1: float, lo: float, hi: float) -> tuple[float, float]:
    """The P0 posterior's mean and variance [dBm, dB²] from (S0, S1) under the uniform prior
    on [lo, hi], as a Gaussian: the mean clipped to the range, the variance at most the
    prior's (hi − lo)²/12."""
    prior_var = (hi - lo) * (hi - lo) / 12.0
    if s0 <= 0.0:
        return 0.5 * (lo + hi), prior_var
    return min(max(s1 / s0, lo), hi), min(1.0 / s0, prior_var)


@numba.njit(cache=True, nogil=True)
def fold_reading(
    s0: np.ndarray, s1: np.ndarray, s2: np.ndarray, extra: np.ndarray, prev: np.ndarray,
    loss: np.ndarray, nlos_idx: np.ndarray, los_idx: np.ndarray, wall_db: np.ndarray,
    walls: np.ndarray, y_db: float, rho: float, w: float, var: float, weight: float,
    dof: float, lo: float, hi: float,
) -> None:  # fmt: skip
    """Fold one received reading into the statistics, in place.

    resid[k, j] = (y_db + loss[e, k]) + wall_db[j]·walls[k], e = ``los_idx[j]`` where
    walls[k] = 0 and ``los_idx[j]`` ≥ 0, else ``nlos_idx[j]``; u = resid − rho·prev,
    a = 1 − rho, w = ``weight``/``var`` (given, as the caller rounded it): S0 += w·a²,
    S1 += w·a·u, S2 += w·u², prev = resid.

    ``dof`` > 0: the innovation is Student-t with ``dof`` degrees of freedom (scale² ``var``),
    as a Gaussian scale mixture with the scale fixed at its posterior mean for this reading,
    λ = (ν + 1)/(ν + z²), z² = (u − a·P̂0)²/var, P̂0 the (j, k) P0 estimate before the reading
    (``_p0_estimate``; none yet: the one that fits this reading). Then w → λ·w, and
    ``extra`` gets weight·[−(ν + 1)/2·log(1 + z²/ν) + λ·z²/2]: the quadratic is tangent to the
    t log-density at P̂0 (a half-quadratic bound), so a hypothesis pays at most
    log(1 + z²/ν)·(ν + 1)/2 for an outlier instead of z²/2.
    """
    a = 1.0 - rho
    wa = w * a
    n_k, n_j = s1.shape
    for k in range(n_k):
        wk = walls[k]
        for j in range(n_j):
            ll = los_idx[j]
            e = ll if (ll >= 0 and wk == 0.0) else nlos_idx[j]
            wd = wall_db[j]
            resid = (y_db + loss[e, k]) + wd * wk
            u = resid - rho * prev[k, j]
            if dof > 0.0:
                if s0[k, j] > 0.0:
                    p0, _ = _p0_estimate(s0[k, j], s1[k, j], lo, hi)
                else:
                    p0 = min(max(u / a, lo), hi)
                innov = u - a * p0
                z2 = innov * innov / var
                lam = (dof + 1.0) / (dof + z2)
                wl = w * lam
                s0[k, j] += wl * a * a
                s1[k, j] += wl * a * u
                s2[k, j] += wl * u * u
                extra[k, j] += weight * (-0.5 * (dof + 1.0) * math.log1p(z2 / dof) + 0.5 * lam * z2)
            else:
                s0[k, j] += w * a * a
                s1[k, j] += wa * u
                s2[k, j] += (w * u) * u
            prev[k, j] = resid


@numba.njit(cache=True, nogil=True)
def _log_lost(x_db: float, sd: float, n_lost: float) -> float:
    """log E[(1 − exp(−10^((x_db − sd·Z)/10)))^n_lost], Z standard normal (Gauss–Hermite):
    the log probability that n_lost Rayleigh samples all fall below a floor x_db [dB] above
    their uncertain local mean."""
    total = 0.0
    for i in range(GH_X.shape[0]):
        y = x_db - sd * GH_X[i]
        lost = -math.expm1(-math.exp(y * (math.log(10.0) / 10.0)))
        if lost > 0.0:
            total += GH_W[i] * math.exp(n_lost * math.log(lost))
    return math.log(max(total, 1e-300))


@numba.njit(cache=True, nogil=True)
def fold_censored(
    s0: np.ndarray, s1: np.ndarray, extra: np.ndarray, prev: np.ndarray, loss: np.ndarray,
    nlos_idx: np.ndarray, los_idx: np.ndarray, wall_db: np.ndarray, walls: np.ndarray,
    floor_db: float, rho: float, var_g: float, n_lost: float, weight: float, lo: float,
    hi: float, shared_s0: bool,
) -> None:  # fmt: skip
    """Fold "``n_lost`` independent samples below the sensitivity" into ``extra``, in place.

    The local mean power in residual units, g = P0 + s (the dB power with the path loss
    added back), is predicted N(ρ·prev + a·P̂0, var_g + a²·var(P̂0)) from the readings so far
    (``_p0_estimate``); a Rayleigh sample is lost iff its fade 10·log10(E) < c − g,
    c = floor_db + loss + L_w·W (floor_db: the sensitivity [dBm]), probability
    1 − exp(−10^((c − g)/10)). ``extra`` += weight·log E_g[(1 − exp(−10^((c − g)/10)))^n_lost]
    (``_log_lost``: 12-point Gauss–Hermite). The statistics S0..S2 and ``prev`` are left
    alone: the censored epoch is a gap in the shadowing's chain (its information on P0 is not
    carried to later readings: an approximation).

    ``shared_s0`` (every S0 the same): the spread is the same for every element and the term
    a function of x = c − mean alone, tabulated in steps of ``LOST_STEP_DB`` over
    [−``LOST_REACH_DB``, ``LOST_REACH_DB``] + 6·spread and interpolated linearly; outside the
    table, exact.
    """
    a = 1.0 - rho
    n_k, n_j = s1.shape
    use_table = shared_s0
    table = np.empty(1)
    first = 0.0
    last = -1
    if use_table:
        _, p0_var = _p0_estimate(s0[0, 0], s1[0, 0], lo, hi)
        sd_all = math.sqrt(var_g + a * a * p0_var)
        first = -LOST_REACH_DB - 6.0 * sd_all
        n_tab = math.ceil(2.0 * (LOST_REACH_DB + 6.0 * sd_all) / LOST_STEP_DB) + 2
        table = np.empty(n_tab)
        for i in range(n_tab):
            table[i] = _log_lost(first + i * LOST_STEP_DB, sd_all, n_lost)
        last = n_tab - 2
    for k in range(n_k):
        wk = walls[k]
        for j in range(n_j):
            ll = los_idx[j]
            e = ll if (ll >= 0 and wk == 0.0) else nlos_idx[j]
            wd = wall_db[j]
            c = (floor_db + loss[e, k]) + wd * wk
            p0, p0_var = _p0_estimate(s0[k, j], s1[k, j], lo, hi)
            x_db = c - (rho * prev[k, j] + a * p0)
            pos = (x_db - first) / LOST_STEP_DB
            if use_table and pos >= 0.0 and pos < last:
                i = int(pos)
                frac = pos - i
                value = table[i] + frac * (table[i + 1] - table[i])
            else:
                value = _log_lost(x_db, math.sqrt(var_g + a * a * p0_var), n_lost)
            extra[k, j] += weight * value


@numba.njit(cache=True, nogil=True)
def _log_mass(s0: float, m: float, lo: float, hi: float) -> float:
    """log[Φ((hi − m)/s) − Φ((lo − m)/s)], s = S0^−½: the P0 prior's share of the likelihood."""
    root = math.sqrt(s0)
    hi_z = (hi - m) * root
    lo_z = (lo - m) * root
    # Φ beyond ±8.3 is 1 or below 2^−53 (its difference with 1 lost in double precision).
    upper = 1.0 if hi_z > INSIDE_SDS else ndtr(hi_z)
    lower = 0.0 if lo_z < -INSIDE_SDS else ndtr(lo_z)
    if upper == 1.0 and lower == 0.0:
        return 0.0
    return math.log(max(upper - lower, 1e-300))


@numba.njit(cache=True, nogil=True)
def _log_mass_table(root: float, lo: float, hi: float) -> tuple[np.ndarray, float, float]:
    """``_log_mass`` of a shared S0 = root² on a grid of m [dBm]: (values, first m, 1/step);
    the grid covers [lo − TABLE_SDS·s, hi + TABLE_SDS·s] in steps of s/TABLE_STEPS."""
    s = 1.0 / root
    step = s / TABLE_STEPS
    first = lo - TABLE_SDS * s
    n = math.ceil((hi - lo + 2.0 * TABLE_SDS * s) / step) + 2
    values = np.empty(n)
    for i in range(n):
        values[i] = _log_mass(root * root, first + i * step, lo, hi)
    return values, first, 1.0 / step


@numba.njit(cache=True, nogil=True)
def log_likelihood(
    s0: np.ndarray, s1: np.ndarray, s2: np.ndarray, extra: np.ndarray, lo: float, hi: float,
    shared_s0: bool, scratch: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """(K,) log L of each hypothesis into ``out``: P0 integrated over [lo, hi] in closed form
    per triple j (log L_j = −½(S2 − S1·m) + log[Φ((hi − m)/s) − Φ((lo − m)/s)] + extra,
    m = S1/S0, s = S0^−½; no reading yet: ``extra`` alone), the triples summed with a
    uniform prior (log Σ exp). ``scratch``: (K, J) work space.

    The bracket's log is ≤ 0, so U_j = −½(S2 − S1·m) + extra bounds log L_j above. Per
    hypothesis, with L the exact log L_j of its triple of largest U_j, a triple with
    U_j < L − ``DROP_NATS`` adds less than e^−40 ≈ 4·10⁻¹⁸ of the sum and is left out (its Φ
    terms never evaluated). A hypothesis whose largest U_j lies ``DROP_NATS`` below the
    largest over all hypotheses has a posterior below e^−40 of the best's: it gets the bound
    max_j U_j (its probability stays negligible, only not exact).

    ``shared_s0`` (every S0 the same: the Gaussian filter): the bracket's log is a function of
    m alone, tabulated per call in steps of s/``TABLE_STEPS`` over ±``TABLE_SDS``·s around
    the range and interpolated linearly (error below h²/8·max|f''| ≈ 8·10⁻⁶ nats; outside the
    table, exact).
    """
    n_k, n_j = s1.shape
    best_u = -math.inf
    for k in range(n_k):
        top = -math.inf
        for j in range(n_j):
            u = extra[k, j]
            if s0[k, j] > 0.0:
                u += -0.5 * (s2[k, j] - s1[k, j] * (s1[k, j] / s0[k, j]))
            scratch[k, j] = u
            if u > top:
                top = u
        out[k] = top
        if top > best_u:
            best_u = top
    use_table = shared_s0 and s0[0, 0] > 0.0
    table = np.empty(1)
    first = 0.0
    inv_step = 0.0
    if use_table:
        table, first, inv_step = _log_mass_table(math.sqrt(s0[0, 0]), lo, hi)
    last = table.shape[0] - 2
    alive = best_u - DROP_NATS
    for k in range(n_k):
        if out[k] < alive:
            continue  # negligible: keeps the bound
        top = -math.inf
        for j in range(n_j):
            u = scratch[k, j]
            if u < out[k] - DROP_NATS:
                scratch[k, j] = -math.inf
                continue
            if s0[k, j] > 0.0:
                m = s1[k, j] / s0[k, j]
                pos = (m - first) * inv_step
                if use_table and pos >= 0.0 and pos < last:
                    i = int(pos)
                    frac = pos - i
                    u += table[i] + frac * (table[i + 1] - table[i])
                else:
                    u += _log_mass(s0[k, j], m, lo, hi)
            scratch[k, j] = u
            if u > top:
                top = u
        total = 0.0
        cut = top - DROP_NATS
        for j in range(n_j):
            u = scratch[k, j]
            if u >= cut:
                total += math.exp(u - top)
        out[k] = top + math.log(total)


INFO_BIN_DB = 0.5  # candidate_information: histogram bin [dB]
INFO_REACH_SDS = 5.0  # and the Gaussian kernel's reach [standard deviations]


@numba.njit(cache=True, nogil=True)
def candidate_information(
    weight: np.ndarray, p0_dbm: np.ndarray, n_nlos: np.ndarray, n_los: np.ndarray,
    wall_db: np.ndarray, hyp: np.ndarray, log_dist: np.ndarray, walls: np.ndarray,
    sigma_db: float, out: np.ndarray,
) -> None:  # fmt: skip
    """(Q,) into ``out``: the mutual information [nats] between a reading taken at each
    candidate point q and the source's position, under the posterior.

    Hypothesis i (``hyp[i]``, posterior ``weight[i]``, its own P0 and most likely triple)
    predicts the level μ_iq = P0_i − 10·n·``log_dist[q, hyp[i]]`` − L_w·W, W =
    ``walls[q, hyp[i]]``, n = ``n_los[i]`` where W = 0, else ``n_nlos[i]``; the reading is
    μ_iq + N(0, σ²), σ = ``sigma_db`` (shadowing, fading, P0's spread). The reading's density
    is the mixture Σ_i w_i N(μ_iq, σ²): I = H(mixture) − ½·log(2πe·σ²), the mixture's entropy
    from the weights binned in ``INFO_BIN_DB`` steps (linear interpolation between the two
    nearest bins) and convolved with the Gaussian truncated at ``INFO_REACH_SDS``·σ.
    """
    n_q = log_dist.shape[0]
    n_h = hyp.shape[0]
    mu = np.empty(n_h)
    half = math.ceil(INFO_REACH_SDS * sigma_db / INFO_BIN_DB)
    kernel = np.empty(2 * half + 1)
    total = 0.0
    for i in range(2 * half + 1):
        z = (i - half) * INFO_BIN_DB / sigma_db
        kernel[i] = math.exp(-0.5 * z * z)
        total += kernel[i]
    for i in range(2 * half + 1):
        kernel[i] /= total
    own = 0.5 * math.log(2.0 * math.pi * math.e * sigma_db * sigma_db)
    for q in range(n_q):
        lo = math.inf
        hi = -math.inf
        for i in range(n_h):
            k = hyp[i]
            w = walls[q, k]
            n = n_los[i] if w == 0 else n_nlos[i]
            m = p0_dbm[i] - 10.0 * n * log_dist[q, k] - wall_db[i] * w
            mu[i] = m
            lo = min(lo, m)
            hi = max(hi, m)
        n_bins = int((hi - lo) / INFO_BIN_DB) + 2
        hist = np.zeros(n_bins)
        for i in range(n_h):
            pos = (mu[i] - lo) / INFO_BIN_DB
            b = min(int(pos), n_bins - 2)
            frac = pos - b
            hist[b] += weight[i] * (1.0 - frac)
            hist[b + 1] += weight[i] * frac
        n_out = n_bins + 2 * half
        entropy = 0.0
        mass = 0.0
        for t in range(n_out):
            f = 0.0
            for b in range(max(0, t - 2 * half), min(n_bins, t + 1)):
                f += hist[b] * kernel[t - b]
            if f > 0.0:
                entropy -= f * math.log(f)
                mass += f
        # Discrete entropy of the binned density + log(bin): its differential entropy.
        entropy = entropy / mass + math.log(mass) + math.log(INFO_BIN_DB)
        out[q] = max(0.0, entropy - own)
