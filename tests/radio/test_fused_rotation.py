"""The fused rotations (radio/fading.py intrinsics: 32 waves, and 32 + the LOS wave) against
rotate_and_power and rotate_and_power_los, bit for bit."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import numpy.typing as npt
import pytest

from rfseek.radio import Channel, Fading, PathLoss, fading
from rfseek.radio.fading import (
    FUSED,
    FUSED_LOS_WAVES,
    FUSED_STEPS,
    FUSED_WAVES,
    anchor_phasors,
    rotate32_power,
    rotate32_powers8,
    rotate32_powers8_stored,
    rotate33_powers,
    rotate33_powers8,
    rotate_and_power,
    step_rotors,
)
from rfseek.radio.pathloss import pathloss_db_from_d2
from rfseek.radio.sensing import sense_leg
from rfseek.radio.sensing_kernels import rotate_and_power_los
from rfseek.radio.site import NO_GRID, NO_RHO, Site, no_site

pytestmark = pytest.mark.skipif(not FUSED, reason="the intrinsics need the JIT")


@nb.njit(cache=False)
def _general(s: npt.NDArray[np.float64], steps: int) -> npt.NDArray[np.float64]:
    out = np.empty(steps)
    for i in range(steps):
        out[i] = rotate_and_power(s[0], s[1], s[2], s[3])
    return out


@nb.njit(cache=False)
def _fused(s: npt.NDArray[np.float64], steps: int) -> npt.NDArray[np.float64]:
    out = np.empty(steps)
    i = 0
    while i + FUSED_STEPS <= steps:
        powers = rotate32_powers8(s[0], s[1], s[2], s[3])
        for k in range(FUSED_STEPS):
            out[i + k] = powers[k]
        i += FUSED_STEPS
    while i < steps:
        out[i] = rotate32_power(s[0], s[1], s[2], s[3])
        i += 1
    return out


def _scratch(seed: int, step_m: float, fading: Fading | None = None) -> npt.NDArray[np.float64]:
    """Phasors anchored at a random point and their rotors along a random heading."""
    rng = np.random.default_rng(seed)
    table = (fading or Fading()).draw(rng).table
    s = np.empty(table.shape)
    x, y, heading = rng.uniform(-50.0, 50.0, 3)
    anchor_phasors(table, x, y, s[0], s[1])
    step_rotors(table, step_m * math.cos(heading), step_m * math.sin(heading), s[2], s[3])
    return s


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("steps", [1, 7, 8, 100, 1003])
def test_fused_rotation_is_bit_for_bit_rotate_and_power(seed: int, steps: int) -> None:
    a = _scratch(seed, 0.01 * (1 + seed))
    assert a.shape == (4, FUSED_WAVES)
    b = a.copy()
    general, fused = _general(a, steps), _fused(b, steps)
    np.testing.assert_array_equal(fused.view(np.int64), general.view(np.int64))
    np.testing.assert_array_equal(b.view(np.int64), a.view(np.int64))  # the phasors too
    assert len(set(general.tolist())) == steps  # the power does move


@pytest.mark.parametrize("seed", range(4))
def test_fused_rotation_on_random_phasors_and_rotors(seed: int) -> None:
    """Not only unit rotors of a drawn table: arbitrary values, deep fades and big phasors."""
    rng = np.random.default_rng(100 + seed)
    a = rng.normal(size=(4, FUSED_WAVES)) * np.array([[1e-3], [1e-3], [1.0], [1.0]])
    a[:2, ::5] *= 1e6
    b = a.copy()
    general, fused = _general(a, 64), _fused(b, 64)
    np.testing.assert_array_equal(fused.view(np.int64), general.view(np.int64))
    np.testing.assert_array_equal(b.view(np.int64), a.view(np.int64))


def test_fused_rotation_intrinsics_refuse_other_arrays() -> None:
    @nb.njit(cache=False)
    def on_int_rows(s: npt.NDArray[np.int64]) -> float:
        return rotate32_power(s[0], s[1], s[2], s[3])

    with pytest.raises(nb.errors.TypingError):
        on_int_rows(np.zeros((4, FUSED_WAVES), dtype=np.int64))


@pytest.mark.parametrize("n", [1, 8, 100, 101])
def test_fused_sense_leg_matches_the_general_rotation(n: int) -> None:
    """sense_leg on the paper's table (fused) stores what rotate_and_power gives, bit for bit."""
    channel = Channel(pathloss=PathLoss(model="3gpp-36.814"))
    lines, p_tx = channel.pathloss.lines, float(channel.p_tx_dbm)
    s = _scratch(7, 0.01)
    ref = s.copy()
    out = np.empty(n)
    rng = np.random.default_rng(0)
    x0, y0, dx, dy, src = 3.0, 4.0, 0.006, 0.008, (40.0, -20.0)
    acc, x, y = sense_leg(
        lines, p_tx, 1, 0.0, rng, None, s[0], s[1], s[2], s[3], src[0], src[1], x0, y0, dx, dy,
        n, False, out, 0,
    )  # fmt: skip
    powers = np.maximum(_general(ref, n), 1e-30)
    xs, ys = np.empty(n), np.empty(n)
    for i in range(n):  # sequential adds, as the kernel
        x0, y0 = x0 + dx, y0 + dy
        xs[i], ys[i] = x0, y0
    d2 = (xs - src[0]) ** 2 + (ys - src[1]) ** 2
    expected = p_tx - channel.pathloss.loss_db(np.sqrt(d2)) + 10.0 * np.log10(powers)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(s.view(np.int64), ref.view(np.int64))
    assert acc == pytest.approx(float(np.sum(out)), abs=1e-9 * n)
    assert (x, y) == (xs[-1], ys[-1])


def _fma_exact(a: float, b: float, c: float) -> float:
    """a·b + c rounded once (exact rational arithmetic, then one rounding to float)."""
    from fractions import Fraction

    return float(Fraction(a) * Fraction(b) + Fraction(c))


def _sum_in_documented_order(values: list[float]) -> float:
    """docs/model.md §2.4: eight lanes over the first 8·⌊N/8⌋ waves, the tree, then one by one."""
    n8 = len(values) - len(values) % 8
    total = 0.0
    if n8:
        lanes = list(values[:8])
        for base in range(8, n8, 8):
            for j in range(8):
                lanes[j] += values[base + j]
        s = lanes
        total = ((s[0] + s[4]) + (s[2] + s[6])) + ((s[1] + s[5]) + (s[3] + s[7]))
    for v in values[n8:]:
        total += v
    return total


@pytest.mark.parametrize("waves", [3, 8, 13, 32, 33, 40])
def test_rotation_follows_the_written_order_on_any_cpu(waves: int) -> None:
    """rotate_and_power against a pure-Python evaluation of the documented order, bit for bit:
    no reassociation is left for the compiler's choice of vector width (AVX2 vs AVX-512)."""
    rng = np.random.default_rng(waves)
    a = rng.normal(size=(4, waves))
    expect_re = [_fma_exact(a[0, m], a[2, m], -(a[1, m] * a[3, m])) for m in range(waves)]
    expect_im = [_fma_exact(a[0, m], a[3, m], a[1, m] * a[2, m]) for m in range(waves)]
    sr, si = _sum_in_documented_order(expect_re), _sum_in_documented_order(expect_im)
    power = rotate_and_power(a[0], a[1], a[2], a[3])
    assert power == _fma_exact(si, si, sr * sr)
    np.testing.assert_array_equal(a[0], np.array(expect_re))
    np.testing.assert_array_equal(a[1], np.array(expect_im))


# --- The Rician table of N = 32: 32 diffuse waves and the LOS wave (rotate33_*) ------------

K_PLUS_1 = 1.0 + 10.0**0.7  # K = 7 dB, the realistic channel's LOS K-factor


@nb.njit(cache=False)
def _general_los(s: npt.NDArray[np.float64], steps: int, diffuse: bool) -> npt.NDArray[np.float64]:
    out = np.empty(steps)
    for i in range(steps):
        out[i] = rotate_and_power_los(s[0], s[1], s[2], s[3], diffuse, K_PLUS_1)
    return out


@nb.njit(cache=False)
def _fused_los(s: npt.NDArray[np.float64], steps: int) -> npt.NDArray[np.float64]:
    """(steps, 2): each step's LOS power and blocked (diffuse) power from the fused kernels."""
    out = np.empty((steps, 2))
    i = 0
    while i + FUSED_STEPS <= steps:
        powers = rotate33_powers8(s[0], s[1], s[2], s[3], K_PLUS_1)
        for k in range(FUSED_STEPS):
            out[i + k, 0] = powers[k]
            out[i + k, 1] = powers[FUSED_STEPS + k]
        i += FUSED_STEPS
    while i < steps:
        out[i, 0], out[i, 1] = rotate33_powers(s[0], s[1], s[2], s[3], K_PLUS_1)
        i += 1
    return out


def _los_scratch(seed: int, step_m: float) -> npt.NDArray[np.float64]:
    s = _scratch(seed, step_m, Fading(k_factor=K_PLUS_1 - 1.0, los_angle_rad=0.4))
    assert s.shape == (4, FUSED_LOS_WAVES)
    return s


def _assert_los_kernels_match(a: npt.NDArray[np.float64], steps: int) -> None:
    fused_s, los_s, blocked_s = a.copy(), a.copy(), a.copy()
    fused = _fused_los(fused_s, steps)
    los, blocked = _general_los(los_s, steps, False), _general_los(blocked_s, steps, True)
    np.testing.assert_array_equal(fused[:, 0].view(np.int64), los.view(np.int64))
    np.testing.assert_array_equal(fused[:, 1].view(np.int64), blocked.view(np.int64))
    np.testing.assert_array_equal(fused_s.view(np.int64), los_s.view(np.int64))  # the phasors
    np.testing.assert_array_equal(fused_s.view(np.int64), blocked_s.view(np.int64))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("steps", [1, 7, 8, 100, 1003])
def test_fused_los_rotation_is_bit_for_bit_rotate_and_power_los(seed: int, steps: int) -> None:
    a = _los_scratch(seed, 0.01 * (1 + seed))
    _assert_los_kernels_match(a, steps)
    assert len(set(_general_los(a.copy(), steps, True).tolist())) == steps  # the power moves


@pytest.mark.parametrize("seed", range(4))
def test_fused_los_rotation_on_random_phasors_and_rotors(seed: int) -> None:
    """Arbitrary values, deep fades, big phasors, and a LOS wave that dominates the sum."""
    rng = np.random.default_rng(200 + seed)
    a = rng.normal(size=(4, FUSED_LOS_WAVES)) * np.array([[1e-3], [1e-3], [1.0], [1.0]])
    a[:2, ::5] *= 1e6
    a[:2, -1] *= 1e9  # the LOS wave: Σ + w − w is not Σ here
    _assert_los_kernels_match(a, 64)


def test_fused_los_rotation_follows_the_written_order() -> None:
    """rotate33_powers against a pure-Python evaluation of the documented order (docs/model.md
    §2.4): the 32 waves in lanes and the tree, then the LOS wave; blocked: (Σ + w) − w."""
    rng = np.random.default_rng(33)
    a = rng.normal(size=(4, FUSED_LOS_WAVES))
    a[:2, -1] *= 1e3
    w_re = [_fma_exact(a[0, m], a[2, m], -(a[1, m] * a[3, m])) for m in range(FUSED_LOS_WAVES)]
    w_im = [_fma_exact(a[0, m], a[3, m], a[1, m] * a[2, m]) for m in range(FUSED_LOS_WAVES)]
    sr, si = _sum_in_documented_order(w_re), _sum_in_documented_order(w_im)
    dr, di = sr - w_re[-1], si - w_im[-1]

    @nb.njit(cache=False)
    def once(s: npt.NDArray[np.float64]) -> tuple[float, float]:
        return rotate33_powers(s[0], s[1], s[2], s[3], K_PLUS_1)

    los, blocked = once(a)
    assert los == _fma_exact(si, si, sr * sr)
    assert blocked == K_PLUS_1 * _fma_exact(di, di, dr * dr)
    np.testing.assert_array_equal(a[0], np.array(w_re))
    np.testing.assert_array_equal(a[1], np.array(w_im))


def test_fused_los_rotation_intrinsics_refuse_other_arguments() -> None:
    @nb.njit(cache=False)
    def on_int_rows(s: npt.NDArray[np.int64]) -> tuple[float, float]:
        return rotate33_powers(s[0], s[1], s[2], s[3], 2.0)

    @nb.njit(cache=False)
    def on_int_k(s: npt.NDArray[np.float64]) -> tuple[float, float]:
        return rotate33_powers(s[0], s[1], s[2], s[3], 2)  # type: ignore[arg-type]

    with pytest.raises(nb.errors.TypingError):
        on_int_rows(np.zeros((4, FUSED_LOS_WAVES), dtype=np.int64))
    with pytest.raises(nb.errors.TypingError):
        on_int_k(np.zeros((4, FUSED_LOS_WAVES)))


# A site leg in the engine's form: the site's runs, cells half LOS and half blocked.
SITE_CELL_M = 0.5


def _mixed_site(k_plus_1: float) -> Site:
    los = np.zeros((40, 60), dtype=np.bool_)
    los[:, ::2] = True  # columns of cells alternate LOS and blocked
    return Site(
        True, np.zeros(los.shape), los, SITE_CELL_M, k_plus_1, NO_GRID, NO_GRID, np.zeros(2),
        1.0, NO_RHO,
    )  # fmt: skip


@nb.njit(cache=False)
def _site_leg_reference(
    lines: npt.NDArray[np.float64], p_tx_dbm: float, site: Site, s: npt.NDArray[np.float64],
    src: tuple[float, float], x: float, y: float, dx: float, dy: float, n: int,
) -> npt.NDArray[np.float64]:  # fmt: skip
    """The site leg's samples, one rotate_and_power_los per sample (zero losses, no grids)."""
    out = np.empty(n)
    for i in range(n):
        x += dx
        y += dy
        los = site.los[int(y / site.cell_m), int(x / site.cell_m)]
        diffuse = site.k_plus_1 > 1.0 and not los
        power = rotate_and_power_los(s[0], s[1], s[2], s[3], diffuse, site.k_plus_1)
        power = max(power, 1e-30)
        d2 = (x - src[0]) ** 2 + (y - src[1]) ** 2
        out[i] = p_tx_dbm - pathloss_db_from_d2(lines, d2) + 10.0 * math.log10(power) + 0.0
    return out


@pytest.mark.parametrize("waves", [FUSED_WAVES, FUSED_LOS_WAVES])
@pytest.mark.parametrize("n", [1, 7, 8, 13, 100, 403])
def test_fused_site_leg_matches_the_general_rotation(waves: int, n: int) -> None:
    """sense_leg with a site stores what rotate_and_power_los gives, bit for bit: the Rician
    table across LOS and blocked cells (the 33-wave kernel), the Rayleigh one (32 waves)."""
    channel = Channel(pathloss=PathLoss(model="3gpp-36.814"))
    lines, p_tx = channel.pathloss.lines, float(channel.p_tx_dbm)
    s = _los_scratch(5, 0.01) if waves == FUSED_LOS_WAVES else _scratch(5, 0.01)
    site = _mixed_site(K_PLUS_1 if waves == FUSED_LOS_WAVES else 1.0)
    ref = s.copy()
    out = np.empty(n)
    x0, y0, dx, dy, src = 3.0031, 4.0017, 0.0097, 0.0041, (25.0, 15.0)  # samples off cell edges
    sense_leg(
        lines, p_tx, 1, 0.0, np.random.default_rng(0), site, s[0], s[1], s[2], s[3], src[0],
        src[1], x0, y0, dx, dy, n, False, out, 0,
    )  # fmt: skip
    expected = _site_leg_reference(lines, p_tx, site, ref, src, x0, y0, dx, dy, n)
    np.testing.assert_array_equal(out.view(np.int64), expected.view(np.int64))
    np.testing.assert_array_equal(s.view(np.int64), ref.view(np.int64))
    if n >= 100:  # the leg crosses LOS and blocked cells
        xs = x0 + dx * np.arange(1, n + 1)
        assert len(set((xs / SITE_CELL_M).astype(int) % 2)) == 2


@pytest.mark.parametrize("n", [1, 7, 8, 13, 100, 403])
def test_rician_leg_on_the_empty_site_matches_the_site_free_loop(n: int) -> None:
    """The Rician N = 32 table (32 + the LOS wave) on the empty site (the site sensor's fused
    33-wave kernel: what the engine gives such a channel, engine/site.py) and without a site
    (the general rotation) store the same samples, bit for bit, and advance the phasors alike."""
    channel = Channel(pathloss=PathLoss(model="3gpp-36.814"))
    lines, p_tx = channel.pathloss.lines, float(channel.p_tx_dbm)
    x0, y0, dx, dy, src = 3.0, 4.0, 0.006, 0.008, (40.0, -20.0)
    runs = []
    for site in (no_site(), None):
        s = _los_scratch(11, 0.01)
        out = np.empty(n)
        acc, x, y = sense_leg(
            lines, p_tx, 1, 0.0, np.random.default_rng(0), site, s[0], s[1], s[2], s[3],
            src[0], src[1], x0, y0, dx, dy, n, False, out, 0,
        )  # fmt: skip
        runs.append((out, s, acc, x, y))
    (out_a, s_a, *end_a), (out_b, s_b, *end_b) = runs
    np.testing.assert_array_equal(out_a.view(np.int64), out_b.view(np.int64))
    np.testing.assert_array_equal(s_a.view(np.int64), s_b.view(np.int64))
    assert end_a == end_b
    # and both are the general rotation, sample by sample
    ref = _los_scratch(11, 0.01)
    expected = _site_leg_reference(lines, p_tx, _mixed_site(1.0), ref, src, x0, y0, dx, dy, n)
    np.testing.assert_array_equal(out_a.view(np.int64), expected.view(np.int64))
    assert len(set(out_a.tolist())) == n  # the fading moves


# --- The two schedules of the eight-step block, and the engine's own sample loop ----------


def _powers_with_schedule(passes: bool, s: npt.NDArray[np.float64], steps: int):  # type: ignore[no-untyped-def]
    """(rotate32_powers8's powers, rotate32_powers8_stored's) over ``steps`` (a multiple of 8),
    compiled afresh with ``FUSED_PASSES`` = ``passes`` (the intrinsics read it at compile time)."""

    def run(s: npt.NDArray[np.float64], steps: int) -> npt.NDArray[np.float64]:
        out = np.empty((2, steps))
        t = s.copy()
        for i in range(0, steps, FUSED_STEPS):
            powers = rotate32_powers8(s[0], s[1], s[2], s[3])
            stored = rotate32_powers8_stored(t[0], t[1], t[2], t[3])
            for k in range(FUSED_STEPS):
                out[0, i + k] = powers[k]
                out[1, i + k] = stored[k]
        return out

    saved = fading.FUSED_PASSES
    fading.FUSED_PASSES = passes
    try:
        return nb.njit(cache=False)(run)(s, steps)
    finally:
        fading.FUSED_PASSES = saved


@pytest.mark.parametrize("seed", range(4))
def test_both_schedules_of_the_block_give_the_same_bits(seed: int) -> None:
    """Step by step (AVX-512 hosts) and in two passes of 16 waves (AVX2 hosts): the same |h|²,
    bit for bit, as rotate_and_power, whichever this host uses (``FUSED_PASSES``)."""
    a = _scratch(20 + seed, 0.013 * (1 + seed))
    if seed == 3:  # arbitrary values too: deep fades and big phasors
        a = np.random.default_rng(seed).normal(size=(4, FUSED_WAVES))
        a[:2, ::3] *= 1e5
    expected = _general(a.copy(), 96)
    for passes in (False, True):
        got = _powers_with_schedule(passes, a.copy(), 96)
        np.testing.assert_array_equal(got[0].view(np.int64), expected.view(np.int64))
        np.testing.assert_array_equal(got[1].view(np.int64), expected.view(np.int64))


def test_the_schedule_follows_the_vector_registers(monkeypatch: pytest.MonkeyPatch) -> None:
    """AVX-512 features: step by step; otherwise (AVX2, a named CPU without features): passes."""
    monkeypatch.setattr(fading.nb_config, "CPU_FEATURES", "+avx2,+fma,+avx512f,+avx512dq")
    assert fading._wide_vector_registers()
    monkeypatch.setattr(fading.nb_config, "CPU_FEATURES", "+avx2,+fma,-avx512f")
    assert not fading._wide_vector_registers()
    monkeypatch.setattr(fading.nb_config, "CPU_FEATURES", "")
    monkeypatch.setattr(fading.nb_config, "CPU_NAME", "generic")
    assert not fading._wide_vector_registers()
    monkeypatch.setattr(fading.nb_config, "CPU_NAME", None)
    host = fading.llvm_binding.get_host_cpu_features().flatten()
    assert fading._wide_vector_registers() == ("+avx512f" in host.split(","))


@pytest.mark.parametrize(
    ("model", "scale", "n"),
    [
        ("3gpp-36.814", 1.0, 100),  # the paper's: 12 blocks of eight, four samples alone
        ("3gpp-36.814", 1.0, 1003),  # Π d² folded into its log many times
        ("max-3gpp-fs", 1.0, 1003),  # two lines: the leg crosses from one to the other
        ("max-3gpp-fs", 1.0, 1004),  # two lines, four samples after the last block
        ("3gpp-36.814", 1e16, 203),  # |h|² > FACTOR_MAX: the factor's own log
        ("3gpp-36.814", 1e16, 205),  # ... in the samples after the last block too
        ("3gpp-36.814", 1e-20, 203),  # |h|² floored at 1e-30: Π |h|² folded every few samples
        ("3gpp-36.814", 1e-20, 12),  # one block, then four samples alone
        ("log-distance", 1.0, 96),
        ("log-distance", 1.0, 7),  # too short for a block: the general loop alone
    ],
)
def test_the_engines_sample_loop_is_the_general_loop(model: str, scale: float, n: int) -> None:
    """sense_leg without stored samples (the engine's case: ``_fused_log_sums``) and with them
    (the general loop) return the same sum, end point and phasors, bit for bit."""
    lines = Channel(pathloss=PathLoss(model=model)).pathloss.lines
    s0 = _scratch(9, 0.01)
    s0[:2] *= scale
    x0, y0, dx, dy, src = 2.0, 1.5, 0.031, 0.017, (10.0, 8.0)  # passes the source at ~1.4 m
    if model == "max-3gpp-fs":
        assert lines[5] == 1.0
        x0, y0 = -40.0, -25.0  # from ~60 m to ~5 m: across the crossover (~25 m)
    runs = []
    for out in (np.empty(0), np.empty(n)):
        s = s0.copy()
        end = sense_leg(
            lines, 20.0, 1, 0.0, np.random.default_rng(0), None, s[0], s[1], s[2], s[3],
            src[0], src[1], x0, y0, dx, dy, n, False, out, 0,
        )  # fmt: skip
        runs.append((np.array(end), s))
    (end_a, s_a), (end_b, s_b) = runs
    np.testing.assert_array_equal(end_a.view(np.int64), end_b.view(np.int64))
    np.testing.assert_array_equal(s_a.view(np.int64), s_b.view(np.int64))
