"""The compiled sensing kernels: RSS samples along a flown leg, one window, a long line.

RSS [dBm] = P_tx − PL(d) + 10·log10|h|² (docs/model.md §2). ``sense_leg`` is shared by the engine,
the Gymnasium env and the trace command; ``sense_window`` is one decision epoch (docs/model.md §3);
``sense_line`` samples a long straight constant-speed line, re-anchoring the phasors every
``ANCHOR_BLOCK`` samples. The Python wrappers and the accuracy notes are in
``rfseek.radio.sensing``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek._compiled import likely, uncounted, uncounted_inline

from .fading import (
    FUSED,
    FUSED_LOS_WAVES,
    FUSED_STEPS,
    FUSED_WAVES,
    anchor_phasors,
    fma,
    phasor_power,
    rotate32_power,
    rotate32_powers8,
    rotate32_powers8_stored,
    rotate33_powers,
    rotate33_powers8,
    rotate_and_power,
    rotate_and_sum,
    stack_buffer8,
    step_rotors,
)
from .pathloss import pathloss_db_from_d2
from .shadowing import node_pair, renormalised_bilinear
from .site import Site, cell_run, node_run, run_cap

__all__ = [
    "ANCHOR_BLOCK",
    "NO_ROTOR_SLOT",
    "POWER_FLOOR",
    "Sensor",
    "iid_power",
    "sense_leg",
    "sense_line",
    "sense_window",
]


class Sensor(NamedTuple):
    """The channel's sensing constants, the kernels' one record for them (``sensor_of``)."""

    lines: npt.NDArray[np.float64]  # the distance line(s): PathLoss.lines
    p_tx_dbm: float
    generator: int  # FadingField.generator_code
    iid_sigma: float  # σ per quadrature of the iid generator's fresh Gaussian
    temporal: bool  # the fading evolves in time (v·t), not along the path
    linear: bool  # window average: dB of the mean linear power (else the mean of dB)


POWER_FLOOR = 1e-30  # |h|² floor before the log: −300 dB, far below any real fade
# Factors in [FACTOR_MIN, FACTOR_MAX] are multiplied up and the product is folded into a log
# once it leaves [PRODUCT_MIN, PRODUCT_MAX], so it stays within [1e-280, 1e280]: no under- or
# overflow. Factors outside the range (none in practice) take their own log.
FACTOR_MIN, FACTOR_MAX = 1e-30, 1e30
PRODUCT_MIN, PRODUCT_MAX = 1e-250, 1e250
DB_PER_NEPER_POWER = 10.0 / math.log(10.0)

# The rotor cache (``rotor_scratch``): a window's rotors exp(j·k·Δ) depend only on the step Δ,
# which within one episode is one of the headings' v·T_S/n·(cos, sin) or a hover's 0 (spatial),
# or v·T_S/n along the time axis (temporal). ``sense_window`` computes each once per episode
# into its slot of the scratch and reads it back later: the same function of the same numbers,
# so the samples are bit for bit those of a rotor computed every window.
PHASOR_ROWS = 4  # scratch rows 0-3: phasors re, im and the uncached rotors re, im
NO_ROTOR_SLOT = -1  # ``sense_window``'s slot for a step it must not cache


@nb.njit(cache=True, nogil=True)
def rotor_scratch(n_waves: int, n_headings: int) -> npt.NDArray[np.float64]:
    """Work space for ``sense_window`` with a rotor cache of one episode (one fading table).

    (PHASOR_ROWS + 2·(n_headings + 1), n_waves): the phasor rows, then slot h = 0 … n_headings − 1
    for the moving rotors of heading h (spatial fields) and the last slot for the hover rotors
    (spatial) or the one rotor of a temporal field; a slot is empty while its first entry is
    NaN. Use it for one table only: the cache is keyed by heading, not by table.
    """
    scratch = np.empty((PHASOR_ROWS + 2 * (n_headings + 1), n_waves))
    scratch[PHASOR_ROWS:, :] = math.nan
    return scratch


@uncounted_inline
def _window_rotors(
    table: npt.NDArray[np.float64],
    scratch: npt.NDArray[np.float64],
    slot: int,
    edx: float,
    edy: float,
) -> int:
    """The scratch row r of the rotors of step (edx, edy) (re in row r, im in r + 1): the
    cache slot's (filled on first use), or rows 2, 3, computed afresh, without a slot
    (``NO_ROTOR_SLOT``, or a scratch without a cache). A row index, not the rows: a
    function that returns arrays must count references."""
    n_slots = (scratch.shape[0] - PHASOR_ROWS) // 2
    if slot < 0 or slot >= n_slots or scratch.shape[1] == 0:
        step_rotors(table, edx, edy, scratch[2], scratch[3])
        return 2
    row = PHASOR_ROWS + 2 * slot
    if math.isnan(scratch[row, 0]):
        step_rotors(table, edx, edy, scratch[row], scratch[row + 1])
    return row


@nb.njit(cache=True, nogil=True, inline="always")
def _fold_in(prod: float, log10_sum: float, factor: float) -> tuple[float, float]:
    """Multiply ``factor`` into a running product; fold the product into a log10 sum.

    The usual case (the factor and the new product in range) is one test of the four
    comparisons together (``&``: no branch per comparison); any other case takes the
    branches below, the same operations."""
    product = prod * factor
    if likely(
        (factor >= FACTOR_MIN)
        & (factor <= FACTOR_MAX)
        & (product >= PRODUCT_MIN)
        & (product <= PRODUCT_MAX)
    ):
        return product, log10_sum
    if FACTOR_MIN <= factor <= FACTOR_MAX:
        prod *= factor
        if not likely(PRODUCT_MIN <= prod <= PRODUCT_MAX):
            log10_sum += math.log10(prod)
            prod = 1.0
    else:
        log10_sum += math.log10(factor)
    return prod, log10_sum


@nb.njit(cache=True, nogil=True, inline="always")
def _second_line_region(lines: npt.NDArray[np.float64]) -> tuple[float, bool]:
    """Where the second path-loss line is the larger: (d²_cross, above) [m²].

    The second line applies where d² > d²_cross if ``above``, else where d² < d²_cross;
    d²_cross = inf with ``above`` means never (single-line models).
    """
    a1, b1, a2, b2 = lines[0], lines[1], lines[2], lines[3]
    if lines[5] == 0.0:
        return math.inf, True
    if b1 != b2:
        # a1 + b1·L = a2 + b2·L at L = (a2 − a1)/(b1 − b2), L = log10(d²).
        return 10.0 ** ((a2 - a1) / (b1 - b2)), b2 > b1
    return (0.0 if a2 > a1 else math.inf), True


@nb.njit(cache=True, nogil=True, inline="always")
def _leg_sums(
    sums: tuple[int, float, float, float, int, float, float, float, float, float],
    power: float,
    d2: float,
    d2_min: float,
    d2_cross: float,
    second_above: bool,
    linear: bool,
    exp1: float,
    exp2: float,
) -> tuple[int, float, float, float, int, float, float, float, float, float]:
    """Fold one sample of ``sense_leg`` (no site), |h|² = ``power`` at squared distance ``d2``
    [m²], into ``sums`` = (n1, Π1 d², its log10, Σ1 linear, n2, Π2 d², its log10, Σ2 linear,
    Π |h|², its log10). Scalars only: an array argument would cost reference counting."""
    n1, prod1, log1, lin1, n2, prod2, log2, lin2, prod_p, log_p = sums
    d2 = max(d2, d2_min)
    on_second = d2 > d2_cross if second_above else d2 < d2_cross
    if linear:
        if on_second:
            lin2 += power * d2**exp2
        else:
            lin1 += power * d2**exp1
    else:
        prod_p, log_p = _fold_in(prod_p, log_p, power)
        if on_second:
            n2 += 1
            prod2, log2 = _fold_in(prod2, log2, d2)
        else:
            n1 += 1
            prod1, log1 = _fold_in(prod1, log1, d2)
    return n1, prod1, log1, lin1, n2, prod2, log2, lin2, prod_p, log_p


@uncounted
def _fused_log_sums(
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
    rot_re: npt.NDArray[np.float64],
    rot_im: npt.NDArray[np.float64],
    source_x: float,
    source_y: float,
    x: float,
    y: float,
    dx: float,
    dy: float,
    n_fused: int,
    d2_min: float,
    d2_cross: float,
    second_above: bool,
) -> tuple[float, float, int, float, float, int, float, float, float, float]:
    """``sense_leg``'s first ``n_fused`` (a multiple of FUSED_STEPS) samples of the paper's
    table in the mean-of-dB mode, none stored, in a loop of its own: every sum gets the very
    operations, in the same order, of ``sense_leg``'s general loop (the step, d², then
    ``_leg_sums``), so the result is bit for bit the same.

    Per block of eight samples (``rotate32_powers8_stored``): first the eight steps and d²
    (stored to a stack buffer), then Π |h|² over the eight powers, then Π d² over the eight
    d² (on the first line when all are, the usual case; else sample by sample). The three
    chains are independent, so taking them one after the other changes no bit; each loop
    carries one product and its log, which LLVM then keeps in registers (the general loop,
    with its store, linear and line branches around the logs' calls, kept them in memory).
    Returns (x, y, n1, Π1 d², its log10, n2, Π2 d², its log10, Π |h|², its log10)."""
    n1, prod1, log1, n2, prod2, log2, prod_p, log_p = 0, 1.0, 0.0, 0, 1.0, 0.0, 1.0, 0.0
    d2s = stack_buffer8()
    for _ in range(0, n_fused, FUSED_STEPS):
        powers = rotate32_powers8_stored(re, im, rot_re, rot_im)
        first_line = True
        for k in range(FUSED_STEPS):
            x += dx
            y += dy
            ddx = x - source_x
            ddy = y - source_y
            d2 = max(ddx * ddx + ddy * ddy, d2_min)
            d2s[k] = d2
            first_line &= not (d2 > d2_cross if second_above else d2 < d2_cross)
        for k in range(FUSED_STEPS):
            prod_p, log_p = _fold_in(prod_p, log_p, max(powers[k], POWER_FLOOR))
        if likely(first_line):
            n1 += FUSED_STEPS
            for k in range(FUSED_STEPS):
                prod1, log1 = _fold_in(prod1, log1, d2s[k])
        else:
            for k in range(FUSED_STEPS):
                d2 = d2s[k]
                if d2 > d2_cross if second_above else d2 < d2_cross:
                    n2 += 1
                    prod2, log2 = _fold_in(prod2, log2, d2)
                else:
                    n1 += 1
                    prod1, log1 = _fold_in(prod1, log1, d2)
    return x, y, n1, prod1, log1, n2, prod2, log2, prod_p, log_p


@uncounted
def iid_power(
    iid_sigma: float,
    rng: np.random.Generator,
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
) -> float:
    """|h|² of one ``iid`` sample: the phasors (a LOS wave, if any) plus a fresh complex
    Gaussian of σ = ``iid_sigma`` per quadrature, drawn from ``rng`` (real part first)."""
    sr = 0.0
    si = 0.0
    for m in range(re.shape[0]):
        sr += re[m]
        si += im[m]
    sr += iid_sigma * rng.standard_normal()
    si += iid_sigma * rng.standard_normal()
    return sr * sr + si * si


@uncounted_inline
def sense_leg(
    lines: npt.NDArray[np.float64],
    p_tx_dbm: float,
    generator: int,
    iid_sigma: float,
    rng: np.random.Generator,
    site: Site | None,
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
    rot_re: npt.NDArray[np.float64],
    rot_im: npt.NDArray[np.float64],
    source_x: float,
    source_y: float,
    x: float,
    y: float,
    dx: float,
    dy: float,
    n: int,
    linear: bool,
    out: npt.NDArray[np.float64],
    out_offset: int,
) -> tuple[float, float, float]:
    """Take ``n`` RSS samples, each one step (dx, dy) [m] further along a straight leg.

    ``re``/``im`` (M,) are the plane-wave phasors at the current effective point and are
    advanced in place by the rotors ``rot_re``/``rot_im`` (one step each sample). Samples are
    written to ``out[out_offset:out_offset + n]`` when ``out`` is long enough (pass an empty
    array to keep none). Returns (sum of the samples in dB, or of their power in mW; x; y).

    The sum takes few logarithms. Every path-loss model is one line a + b·log10(d²) or the
    larger of two, so with the samples on line k counted n_k:
    Σ RSS = Σ_k [n_k·(P_tx − a_k) − b_k·log10 Π_k d²] + 10·log10 Π |h|². The products are
    folded into their logs before they can under- or overflow; in linear mode each sample
    costs one power function, |h|²·10^((P_tx − a_k)/10)·(d²)^(−b_k/10). The sum does not
    depend on whether the samples are stored.
    A ``site`` (None: none) adds its gain [dB] to each sample (summed apart, or multiplied into
    the linear power) and, where its cell has no line of sight and the table is Rician, takes
    the diffuse waves alone (``radio/site.py``), run by run (``_sense_leg_site``); with None
    the loop below is the paper's, free of any site term. A site with a receiver sensitivity
    sums (and stores) only the received samples, the lost ones stored as NaN
    (``sense_window`` divides by their count).
    """
    if site is not None:
        acc_site, x_end, y_end, _ = _sense_leg_site(
            lines, p_tx_dbm, generator, iid_sigma, rng, site, re, im, rot_re, rot_im,
            source_x, source_y, x, y, dx, dy, n, linear, out, out_offset,
        )  # fmt: skip
        return acc_site, x_end, y_end
    store = out.shape[0] >= out_offset + n
    d2_min = lines[4]
    d2_cross, second_above = _second_line_region(lines)
    exp1, exp2 = -lines[1] / 10.0, -lines[3] / 10.0
    # Line k = 1, 2: samples on it, Π d² (and its folded log10), or Σ |h|²·(d²)^(−b_k/10);
    # then Π |h|² and its folded log10 (_leg_sums).
    sums = (0, 1.0, 0.0, 0.0, 0, 1.0, 0.0, 0.0, 1.0, 0.0)
    # The paper's table (32 waves, no LOS): the fused rotation, eight samples a call, then one
    # at a time for the rest; bit for bit rotate_and_power (radio/fading.py).
    fused = FUSED and generator == 1 and re.shape[0] == FUSED_WAVES
    n_fused = n - n % FUSED_STEPS if fused else 0
    i_first = 0
    if n_fused > 0 and not store and not linear:  # the engine's case: a loop of its own
        x, y, n1, prod1, log1, n2, prod2, log2, prod_p, log_p = _fused_log_sums(
            re, im, rot_re, rot_im, source_x, source_y, x, y, dx, dy, n_fused, d2_min,
            d2_cross, second_above,
        )  # fmt: skip
        sums = (n1, prod1, log1, 0.0, n2, prod2, log2, 0.0, prod_p, log_p)
        i_first = n_fused
    for i0 in range(i_first, n_fused, FUSED_STEPS):
        powers = rotate32_powers8(re, im, rot_re, rot_im)
        for k in range(FUSED_STEPS):
            x += dx
            y += dy
            power = max(powers[k], POWER_FLOOR)
            ddx = x - source_x
            ddy = y - source_y
            d2 = ddx * ddx + ddy * ddy
            if store:
                sample = p_tx_dbm - pathloss_db_from_d2(lines, d2) + 10.0 * math.log10(power)
                out[out_offset + i0 + k] = sample
            sums = _leg_sums(sums, power, d2, d2_min, d2_cross, second_above, linear, exp1, exp2)
    for i in range(n_fused, n):
        x += dx
        y += dy
        if fused:
            power = rotate32_power(re, im, rot_re, rot_im)
        elif generator == 0:
            power = 1.0
        else:
            power = rotate_and_power(re, im, rot_re, rot_im)
            if generator == 2:
                power = iid_power(iid_sigma, rng, re, im)
        power = max(power, POWER_FLOOR)
        ddx = x - source_x
        ddy = y - source_y
        d2 = ddx * ddx + ddy * ddy
        if store:
            sample = p_tx_dbm - pathloss_db_from_d2(lines, d2) + 10.0 * math.log10(power)
            out[out_offset + i] = sample
        sums = _leg_sums(sums, power, d2, d2_min, d2_cross, second_above, linear, exp1, exp2)
    n1, prod1, log1, lin1, n2, prod2, log2, lin2, prod_p, log_p = sums
    if linear:
        acc = 0.0
        if n > 0:
            acc = lin1 * 10.0 ** ((p_tx_dbm - lines[0]) / 10.0)
            acc += lin2 * 10.0 ** ((p_tx_dbm - lines[2]) / 10.0)
        return acc, x, y
    acc = n1 * (p_tx_dbm - lines[0]) - lines[1] * (log1 + math.log10(prod1))
    if n2 > 0:
        acc += n2 * (p_tx_dbm - lines[2]) - lines[3] * (log2 + math.log10(prod2))
    acc += 10.0 * (log_p + math.log10(prod_p))
    return acc, x, y


@uncounted
def rotate_and_power_los(
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
    rot_re: npt.NDArray[np.float64],
    rot_im: npt.NDArray[np.float64],
    diffuse: bool,
    k_plus_1: float,
) -> float:
    """``rotate_and_power``, or with ``diffuse`` the power of the diffuse waves alone (all but
    the LOS wave, the last) times K + 1: Rayleigh fading of unit mean where LOS is blocked."""
    sr, si = rotate_and_sum(re, im, rot_re, rot_im)
    if diffuse:
        m_last = re.shape[0] - 1
        sr -= re[m_last]
        si -= im[m_last]
        return k_plus_1 * fma(si, si, sr * sr)
    return fma(si, si, sr * sr)


@uncounted
def _sense_leg_site(
    lines: npt.NDArray[np.float64],
    p_tx_dbm: float,
    generator: int,
    iid_sigma: float,
    rng: np.random.Generator,
    site: Site,
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
    rot_re: npt.NDArray[np.float64],
    rot_im: npt.NDArray[np.float64],
    source_x: float,
    source_y: float,
    x: float,
    y: float,
    dx: float,
    dy: float,
    n: int,
    linear: bool,
    out: npt.NDArray[np.float64],
    out_offset: int,
) -> tuple[float, float, float, int]:
    """``sense_leg`` with a site's terms, run by run (``radio/site.py``: ``site_run``): the
    site's lookups happen once per run, and the sample loop inside a run does the paper's work
    plus one multiply-add for the gain. Returns (sum, x, y, samples received).

    With a receiver sensitivity (``site.sensitivity_dbm`` > −inf) each sample's RSS [dBm] is
    formed and compared with it: a sample at or above it is received and summed (its dB, or
    its power [mW] in linear mode), a sample below it is lost (stored as NaN). Without one
    every sample is received and the sum is the closed form of ``sense_leg``."""
    store = out.shape[0] >= out_offset + n
    floor_dbm = site.sensitivity_dbm
    floored = floor_dbm > -math.inf
    received = 0
    sum_rx = 0.0  # Σ over the received samples: dB, or mW in linear mode (floored only)
    d2_min = lines[4]
    d2_cross, second_above = _second_line_region(lines)
    n1, prod1, log1, lin1 = 0, 1.0, 0.0, 0.0
    n2, prod2, log2, lin2 = 0, 1.0, 0.0, 0.0
    exp1, exp2 = -lines[1] / 10.0, -lines[3] / 10.0
    prod_p, log_p = 1.0, 0.0
    site_sum = 0.0
    mixture = site.k_plus_1 > 1.0 and generator == 1
    k_plus_1 = site.k_plus_1
    # The site's arrays, read out of the record once per leg, and looked up here, not in
    # helpers: a compiled call taking arrays costs reference counting, ~0.1 µs.
    loss_db, los_grid, cell_m = site.loss_db, site.los, site.cell_m
    field_db, shadow_db = site.field_db, site.shadow_db
    origin_m, h, rho = site.field_origin_m, site.field_cell_m, site.shadow_rho
    has_cells = loss_db.shape[0] > 0
    has_field = field_db.shape[0] > 0
    has_shadow = shadow_db.shape[0] > 0
    ny, nx = loss_db.shape
    my, mx = shadow_db.shape if has_shadow else field_db.shape
    ox, oy = origin_m[0], origin_m[1]
    cap = run_cap(has_field or has_shadow, h, dx, dy, n)
    # The paper's 32 waves (no mixture) or its Rician table (32 + the LOS wave): the fused
    # rotation of radio/fading.py, eight samples a call across the runs (the 33-wave kernel
    # gives both the LOS and the blocked power of each sample), the leg's last n mod 8 one at
    # a time; bit for bit rotate_and_power_los.
    fused32 = FUSED and generator == 1 and re.shape[0] == FUSED_WAVES and not mixture
    fused33 = FUSED and generator == 1 and re.shape[0] == FUSED_LOS_WAVES
    n_fused = n - n % FUSED_STEPS if fused32 or fused33 else 0
    powers32: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    powers33: tuple[float, ...] = (
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    )  # fmt: skip
    i = 0
    while i < n:
        # The next run (radio/site.py): its cell terms, and its smooth terms exactly at its
        # first and last sample. Each bound of the run (the cell's and the node lines', per
        # axis) is min(longest, its own count) (``_stay``), so they are taken apart, and the
        # smooth terms are looked up at the last sample of a run of ``longest`` beside them,
        # again only where an edge ends the run sooner: the lookups (square roots, divisions)
        # no longer wait for the bounds. The same numbers as bound after bound.
        longest = min(cap, n - i)
        count = longest
        gain0_db = 0.0
        los = True
        if has_cells:
            ix, count_x = cell_run(x, dx, cell_m, nx, longest)
            iy, count_y = cell_run(y, dy, cell_m, ny, longest)
            count = min(count, count_x, count_y)
            gain0_db -= loss_db[iy, ix]
            los = los_grid[iy, ix]
        slope_db = 0.0
        if has_field or has_shadow:
            count_nx = node_run(x, dx, ox, h, mx, longest)
            count_ny = node_run(y, dy, oy, h, my, longest)
            rho_side, rho_diag = (rho[0], rho[1]) if los else (rho[2], rho[3])
            first = 0.0
            last = 0.0
            for end in range(3 if longest > 1 else 1):
                if end == 2:  # the true last sample, where an edge ends the run sooner
                    count = min(count, count_nx, count_ny)
                    if count == longest or count == 1:
                        break
                k = 1 if end == 0 else (longest if end == 1 else count)
                j0, j1, tx = node_pair((x + k * dx - ox) / h, mx)
                i0, i1, ty = node_pair((y + k * dy - oy) / h, my)
                value = 0.0
                if has_field:
                    value += renormalised_bilinear(
                        field_db[i0, j0], field_db[i0, j1], field_db[i1, j0], field_db[i1, j1],
                        tx, ty, 1.0, 1.0,
                    )  # fmt: skip
                if has_shadow:
                    value += renormalised_bilinear(
                        shadow_db[i0, j0], shadow_db[i0, j1], shadow_db[i1, j0],
                        shadow_db[i1, j1], tx, ty, rho_side, rho_diag,
                    )  # fmt: skip
                if end == 0:
                    first = value
                else:
                    last = value
            count = min(count, count_nx, count_ny)
            if count > 1:
                slope_db = (last - first) / (count - 1)
            gain0_db += first
        diffuse = mixture and not los
        for j in range(count):
            x += dx
            y += dy
            gain_db = gain0_db + slope_db * j
            at = i + j
            if at < n_fused:
                k = at % FUSED_STEPS
                if fused33:
                    if k == 0:
                        powers33 = rotate33_powers8(re, im, rot_re, rot_im, k_plus_1)
                    power = powers33[FUSED_STEPS + k] if diffuse else powers33[k]
                else:
                    if k == 0:
                        powers32 = rotate32_powers8(re, im, rot_re, rot_im)
                    power = powers32[k]
            elif generator == 0:
                power = 1.0
            elif fused33:
                los_power, blocked_power = rotate33_powers(re, im, rot_re, rot_im, k_plus_1)
                power = blocked_power if diffuse else los_power
            elif fused32:
                power = rotate32_power(re, im, rot_re, rot_im)
            elif generator == 1:
                power = rotate_and_power_los(re, im, rot_re, rot_im, diffuse, k_plus_1)
            else:
                rotate_and_power(re, im, rot_re, rot_im)
                power = iid_power(iid_sigma, rng, re, im)
            power = max(power, POWER_FLOOR)
            ddx = x - source_x
            ddy = y - source_y
            d2 = ddx * ddx + ddy * ddy
            if floored:
                sample = (
                    p_tx_dbm - pathloss_db_from_d2(lines, d2) + 10.0 * math.log10(power)
                    + gain_db
                )  # fmt: skip
                if sample >= floor_dbm:
                    received += 1
                    sum_rx += 10.0 ** (sample / 10.0) if linear else sample
                else:
                    sample = math.nan
                if store:
                    out[out_offset + i + j] = sample
                continue
            if store:
                out[out_offset + i + j] = (
                    p_tx_dbm - pathloss_db_from_d2(lines, d2) + 10.0 * math.log10(power)
                    + gain_db
                )  # fmt: skip
            d2 = max(d2, d2_min)
            on_second = d2 > d2_cross if second_above else d2 < d2_cross
            if linear:
                weighted = power * 10.0 ** (gain_db / 10.0)
                if on_second:
                    lin2 += weighted * d2**exp2
                else:
                    lin1 += weighted * d2**exp1
            else:
                site_sum += gain_db
                prod_p, log_p = _fold_in(prod_p, log_p, power)
                if on_second:
                    n2 += 1
                    prod2, log2 = _fold_in(prod2, log2, d2)
                else:
                    n1 += 1
                    prod1, log1 = _fold_in(prod1, log1, d2)
        i += count
    if floored:
        return sum_rx, x, y, received
    if linear:
        acc = 0.0
        if n > 0:
            acc = lin1 * 10.0 ** ((p_tx_dbm - lines[0]) / 10.0)
            acc += lin2 * 10.0 ** ((p_tx_dbm - lines[2]) / 10.0)
        return acc, x, y, n
    acc = n1 * (p_tx_dbm - lines[0]) - lines[1] * (log1 + math.log10(prod1))
    if n2 > 0:
        acc += n2 * (p_tx_dbm - lines[2]) - lines[3] * (log2 + math.log10(prod2))
    acc += 10.0 * (log_p + math.log10(prod_p)) + site_sum
    return acc, x, y, n


@uncounted_inline
def sense_window(
    sensor: Sensor,
    table: npt.NDArray[np.float64],
    rng: np.random.Generator,
    site: Site | None,
    scratch: npt.NDArray[np.float64],
    source_x: float,
    source_y: float,
    x0: float,
    y0: float,
    t0_s: float,
    ux: float,
    uy: float,
    flown_m: float,
    speed_mps: float,
    window_s: float,
    n: int,
    out: npt.NDArray[np.float64],
    heading: int,
) -> float:
    """Window-averaged RSS [dBm] of one epoch: fly ``flown_m`` along (ux, uy), then hover.

    The epoch lasts ``window_s``; sample i = 1..n is taken at t0 + i·window_s/n, at the point
    reached by then (the UAV stops after ``flown_m`` and hovers for the rest of the window).
    The phasors are anchored directly at the epoch's start, so every epoch is exact to
    rounding. Samples go to ``out`` when it has room for n of them. ``scratch`` (4, M) is work
    space for the phasors and their rotors; a ``rotor_scratch`` of the episode also caches the
    rotors per ``heading`` (the index of (ux, uy); ``NO_ROTOR_SLOT``: not cached).

    With a receiver sensitivity on ``site`` (docs/model.md §3.3) the reading is the average
    over the received samples (those at or above it; the lost ones are stored as NaN), and an
    epoch that received none reads the sensitivity itself.
    """
    lines, p_tx_dbm, generator, iid_sigma = (
        sensor.lines, sensor.p_tx_dbm, sensor.generator, sensor.iid_sigma
    )  # fmt: skip
    temporal, linear = sensor.temporal, sensor.linear
    re, im = scratch[0], scratch[1]
    dt = window_s / n
    step = speed_mps * dt
    hover_slot = (scratch.shape[0] - PHASOR_ROWS) // 2 - 1  # the cache's last slot (-1: none)
    n_move = n if step * n <= flown_m else int(flown_m / step)
    # Effective coordinates: the position (spatial) or (v·t, 0) (temporal).
    if temporal:
        ex, ey, edx, edy = speed_mps * t0_s, 0.0, step, 0.0
        hdx, hdy = step, 0.0
        slot = hover_slot if heading >= 0 else NO_ROTOR_SLOT
    else:
        ex, ey, edx, edy = x0, y0, step * ux, step * uy
        hdx, hdy = 0.0, 0.0
        slot = heading if heading < hover_slot else NO_ROTOR_SLOT  # never the hover's slot
    anchor_phasors(table, ex, ey, re, im)
    row = _window_rotors(table, scratch, slot, edx, edy)
    rot_re, rot_im = scratch[row], scratch[row + 1]
    if site is not None:
        acc, x, y, received = _sense_leg_site(
            lines, p_tx_dbm, generator, iid_sigma, rng, site, re, im, rot_re, rot_im,
            source_x, source_y, x0, y0, step * ux, step * uy, n_move, linear, out, 0,
        )  # fmt: skip
    else:
        acc, x, y = sense_leg(
            lines, p_tx_dbm, generator, iid_sigma, rng, None, re, im, rot_re, rot_im,
            source_x, source_y, x0, y0, step * ux, step * uy, n_move, linear, out, 0,
        )  # fmt: skip
        received = n_move
    n_hover = n - n_move
    if n_hover > 0:
        # Finish the leg at the stop point, then hover there for the remaining samples.
        rest = flown_m - step * n_move
        x_stop, y_stop = x + rest * ux, y + rest * uy
        if temporal:
            anchor_phasors(table, speed_mps * (t0_s + n_move * dt), 0.0, re, im)
        else:
            anchor_phasors(table, x_stop, y_stop, re, im)
        row = _window_rotors(
            table, scratch, hover_slot if heading >= 0 else NO_ROTOR_SLOT, hdx, hdy
        )
        rot_re, rot_im = scratch[row], scratch[row + 1]
        if site is not None:
            acc2, _, _, received2 = _sense_leg_site(
                lines, p_tx_dbm, generator, iid_sigma, rng, site, re, im, rot_re, rot_im,
                source_x, source_y, x_stop, y_stop, 0.0, 0.0, n_hover, linear, out, n_move,
            )  # fmt: skip
        else:
            acc2, _, _ = sense_leg(
                lines, p_tx_dbm, generator, iid_sigma, rng, None, re, im, rot_re, rot_im,
                source_x, source_y, x_stop, y_stop, 0.0, 0.0, n_hover, linear, out, n_move,
            )  # fmt: skip
            received2 = n_hover
        acc += acc2
        received += received2
    if site is not None:  # noqa: SIM102 - numba prunes this test alone for site None
        if site.sensitivity_dbm > -math.inf:
            # The receiver's report: the average over the samples it received; none = the floor.
            if received == 0:
                return site.sensitivity_dbm
            if linear:
                return 10.0 * math.log10(max(acc / received, POWER_FLOOR))
            return acc / received
    if linear:
        return 10.0 * math.log10(max(acc / n, POWER_FLOOR))
    return acc / n


ANCHOR_BLOCK = 1024  # rss_line re-anchors the phasors at sample indices that are multiples of this


@nb.njit(cache=True, nogil=True)
def sense_line(
    sensor: Sensor,
    table: npt.NDArray[np.float64],
    rng: np.random.Generator,
    scratch: npt.NDArray[np.float64],
    source_x: float,
    source_y: float,
    x0: float,
    y0: float,
    ux: float,
    uy: float,
    speed_mps: float,
    t0_s: float,
    sample_rate_hz: float,
    first_sample: int,
    block: int,
    pathloss_db: npt.NDArray[np.float64],
    fading_db: npt.NDArray[np.float64],
) -> None:
    """Path loss and fading [dB] of samples ``first_sample …`` of a straight constant-speed line.

    Sample j is taken at t_j = t0 + j/f_rss at the point (x0, y0) + v·(j/f_rss)·(ux, uy); the
    effective coordinate is that point (spatial) or (v·t_j, 0) (temporal). The phasors are
    anchored by direct evaluation at every j that is a multiple of ``block`` and rotated one
    step per sample in between, so sample j depends on j alone: evaluating a line in chunks
    gives bit for bit what one call gives (``iid`` draws two normals per returned sample from
    ``rng``, so chunks must then be taken in order with the same generator). A chunk that starts
    inside a block anchors at the block's start and rotates forward to its first sample.
    ``sensor.p_tx_dbm`` and ``sensor.linear`` are not used; ``scratch`` is (4, M) work space.
    """
    lines, generator, iid_sigma = sensor.lines, sensor.generator, sensor.iid_sigma
    temporal = sensor.temporal
    re, im, rot_re, rot_im = scratch[0], scratch[1], scratch[2], scratch[3]
    n = fading_db.shape[0]
    step = speed_mps / sample_rate_hz
    if temporal:
        step_rotors(table, step, 0.0, rot_re, rot_im)
    else:
        step_rotors(table, step * ux, step * uy, rot_re, rot_im)
    j = first_sample - first_sample % block
    end = first_sample + n
    while j < end:
        tau = j / sample_rate_hz
        if j % block == 0:
            if temporal:
                anchor_phasors(table, speed_mps * (t0_s + tau), 0.0, re, im)
            else:
                along = speed_mps * tau
                anchor_phasors(table, x0 + along * ux, y0 + along * uy, re, im)
            power = phasor_power(re, im)
        else:
            power = rotate_and_power(re, im, rot_re, rot_im)
        if j >= first_sample:
            if generator == 0:
                power = 1.0
            elif generator == 2:
                power = iid_power(iid_sigma, rng, re, im)
            along = speed_mps * tau
            ddx = x0 + along * ux - source_x
            ddy = y0 + along * uy - source_y
            k = j - first_sample
            pathloss_db[k] = pathloss_db_from_d2(lines, ddx * ddx + ddy * ddy)
            fading_db[k] = 10.0 * math.log10(max(power, POWER_FLOOR))
        j += 1
