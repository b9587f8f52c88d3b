"""Small-scale fading h (unit mean power): the Xiao–Zheng–Beaulieu sum of sinusoids.

Xiao, Zheng & Beaulieu (2006), "Novel sum-of-sinusoids simulation models for Rayleigh and
Rician fading channels", IEEE Trans. Wireless Commun. 5(12). The statistical model

    h = N^-½ Σ_n exp(j(θ_n + φ_n)),   α_n = (2πn + u_n) / N,   u_n, φ_n ~ U[−π, π)

has E|h|² = 1, Gaussian quadratures as N grows, and autocorrelation J0 along a straight line.
Two domains (docs/model.md §2):

- ``spatial`` (default): θ_n = k·(x·cos α_n + y·sin α_n), k = 2π/λ: a field over the floor; the
  same spot gives the same fade; along a straight flight at speed v it is J0(2π f_d τ),
  f_d = v/λ.
- ``temporal`` (the paper's wording): θ_n = 2π f_d t cos α_n, f_d = v·f_c/c.

Both are phases linear in an *effective coordinate* (x, y): the position in ``spatial``, and
(v·t, 0) in ``temporal``. The kernels therefore see one thing: a table of plane waves
``[amplitude, k·cos α, k·sin α, phase]`` evaluated at effective points.

Options: Rician fading with K-factor (one more plane wave of power K/(K+1), random phase,
given arrival angle) and ``iid`` (independent complex Gaussian per sample, for f_d·T ≫ 1), and
``none`` (|h|² = 1, path loss only).
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import cast

import llvmlite.binding as llvm_binding
import llvmlite.ir as llvm_ir
import numba as nb
import numpy as np
import numpy.typing as npt
from numba.core import cgutils
from numba.core import config as nb_config
from numba.core import types as nb_types
from numba.extending import intrinsic

from rfseek._compiled import uncounted
from rfseek.errors import ConfigError, check_choice, check_finite, check_nonnegative
from rfseek.errors import check_positive as _check_positive

from .pathloss import SPEED_OF_LIGHT_MPS

FADING_GENERATORS = ("sos", "iid", "none")
FADING_DOMAINS = ("spatial", "temporal")
GENERATOR_CODES = {"none": 0, "sos": 1, "iid": 2}
MIN_SINUSOIDS = 8
RECOMMENDED_MIN_SINUSOIDS = 20

# Rows of a plane-wave table (shape (4, M)).
AMP, KX, KY, PHASE = 0, 1, 2, 3


@dataclass(frozen=True)
class Fading:
    """How the small-scale fading is generated.

    Args:
        generator: ``sos`` (sum of sinusoids), ``iid`` (independent per sample) or ``none``.
        domain: ``spatial`` (field over the floor) or ``temporal`` (Doppler over time).
        n_sinusoids: N, the number of sinusoids of ``sos`` (≥ 8; < 20 warns).
        k_factor: Rician K = LOS power / diffuse power [-]; 0 is Rayleigh.
        los_angle_rad: arrival angle of the LOS wave against the x axis [rad].
        carrier_hz: carrier frequency f_c [Hz].
    """

    generator: str = "sos"
    domain: str = "spatial"
    n_sinusoids: int = 32
    k_factor: float = 0.0
    los_angle_rad: float = 0.0
    carrier_hz: float = 2.4e9

    def __post_init__(self) -> None:
        check_choice("fading generator", self.generator, FADING_GENERATORS)
        check_choice("fading domain", self.domain, FADING_DOMAINS)
        n = self.n_sinusoids
        if (
            isinstance(n, bool)
            or not isinstance(n, int | float | np.integer | np.floating)
            or not math.isfinite(n)
            or int(n) != n
        ):
            raise ConfigError(f"n_sinusoids must be an integer, got {self.n_sinusoids!r}")
        if self.n_sinusoids < MIN_SINUSOIDS:
            raise ConfigError(
                f"n_sinusoids must be >= {MIN_SINUSOIDS} (got {self.n_sinusoids}); "
                f"use {RECOMMENDED_MIN_SINUSOIDS} or more (32 is the default)"
            )
        if self.generator == "sos" and self.n_sinusoids < RECOMMENDED_MIN_SINUSOIDS:
            warnings.warn(
                f"n_sinusoids = {self.n_sinusoids} < {RECOMMENDED_MIN_SINUSOIDS}: the fading "
                "marginal is measurably non-Gaussian; use 32",
                stacklevel=2,
            )
        check_nonnegative("k_factor", self.k_factor)
        check_finite("los_angle_rad", self.los_angle_rad, "rad")
        _check_positive("carrier_hz", self.carrier_hz, "Hz")

    @property
    def wavelength_m(self) -> float:
        """λ = c / f_c [m]."""
        return SPEED_OF_LIGHT_MPS / self.carrier_hz

    @property
    def wavenumber_rad_per_m(self) -> float:
        """k = 2π / λ [rad/m]."""
        return 2.0 * math.pi / self.wavelength_m

    @property
    def generator_code(self) -> int:
        """Integer code of the generator for the compiled kernels."""
        return GENERATOR_CODES[self.generator]

    @property
    def iid_sigma(self) -> float:
        """Std of each quadrature of the iid diffuse part (0 unless ``iid``): √(1/(2(K+1)))."""
        return math.sqrt(0.5 / (self.k_factor + 1.0)) if self.generator == "iid" else 0.0

    def doppler_hz(self, speed_mps: float) -> float:
        """Maximum Doppler shift f_d = v·f_c / c [Hz] (= v/λ)."""
        return speed_mps * self.carrier_hz / SPEED_OF_LIGHT_MPS

    def draw(self, rng: np.random.Generator) -> FadingField:
        """One realisation of the channel, drawn from ``rng`` (one per episode).

        ``sos``: N arrival angles α_n = (2πn + u_n)/N and phases φ_n, u and φ uniform on
        [−π, π) (u first), amplitudes √(1/(N(K + 1))); then, for K > 0, the LOS wave
        (√(K/(K + 1)), the LOS angle, a uniform phase). Written into the table in place:
        the per-episode cost is NumPy's call overhead, so it makes few calls."""
        k = self.wavenumber_rad_per_m
        n = int(self.n_sinusoids) if self.generator == "sos" else 0
        los = self.k_factor > 0.0
        table = np.empty((4, n + 1 if los else n))
        if n:
            u = rng.uniform(-math.pi, math.pi, size=n)
            phi = rng.uniform(-math.pi, math.pi, size=n)
            alpha = _wave_grid(n) + u
            alpha /= n
            table[AMP, :n] = math.sqrt(1.0 / (self.k_factor + 1.0) / n)
            kx, ky = table[KX, :n], table[KY, :n]
            np.cos(alpha, out=kx)
            kx *= k
            np.sin(alpha, out=ky)
            ky *= k
            table[PHASE, :n] = phi
        if los:
            phi0 = rng.uniform(-math.pi, math.pi)
            a0 = self.los_angle_rad
            table[:, n] = (math.sqrt(self.k_factor / (self.k_factor + 1.0)), k * math.cos(a0),
                           k * math.sin(a0), phi0)  # fmt: skip
        return FadingField(
            table=table,
            iid_sigma=self.iid_sigma,
            generator=self.generator,
            temporal=self.domain == "temporal",
        )


@functools.lru_cache(maxsize=8)
def _wave_grid(n: int) -> npt.NDArray[np.float64]:
    """2π·(1, 2, …, n), the sos angles' grid (read-only, cached per N)."""
    grid: npt.NDArray[np.float64] = 2.0 * math.pi * np.arange(1, n + 1, dtype=np.float64)
    grid.setflags(write=False)
    return grid


@dataclass(frozen=True)
class FadingField:
    """One drawn realisation: a table of plane waves plus, for ``iid``, the diffuse σ.

    Attributes:
        table: (4, M) float64, rows ``[amplitude, k·cos α [rad/m], k·sin α [rad/m], phase]``.
        iid_sigma: standard deviation of each quadrature of the iid diffuse part (0 if none).
        generator: ``sos``, ``iid`` or ``none``.
        temporal: True if the effective coordinate is (v·t, 0) rather than the position.
    """

    table: npt.NDArray[np.float64]
    iid_sigma: float = 0.0
    generator: str = "sos"
    temporal: bool = False

    def __post_init__(self) -> None:
        self.table.setflags(write=False)

    @property
    def generator_code(self) -> int:
        """Integer code of the generator for the compiled kernels."""
        return GENERATOR_CODES[self.generator]

    def gain(
        self,
        x_m: npt.ArrayLike,
        y_m: npt.ArrayLike,
        rng: np.random.Generator | None = None,
    ) -> npt.NDArray[np.complex128]:
        """Complex gain h at effective points (x, y) [m], by direct evaluation (any shape).

        For ``temporal`` fields pass x = v·t and y = 0. ``iid`` needs ``rng`` for its diffuse
        part (two normals per point, real then imaginary, in C order: what the kernels draw,
        so the same generator state gives the same samples); every other generator is a
        deterministic function of the point.
        """
        x = np.asarray(x_m, dtype=np.float64)
        y = np.asarray(y_m, dtype=np.float64)
        amp, kx, ky, ph = self.table
        theta = np.multiply.outer(x, kx) + np.multiply.outer(y, ky) + ph
        h = np.asarray((amp * np.exp(1j * theta)).sum(axis=-1), dtype=np.complex128)
        if self.generator == "iid":
            if rng is None:
                raise ConfigError("iid fading needs a random generator to evaluate")
            # Two normals per point, real part first, in C order: the kernels' draw order, so
            # a generator in the same state gives the same diffuse samples here and there.
            z = rng.standard_normal((*np.broadcast(x, y).shape, 2))
            h = h + self.iid_sigma * (z[..., 0] + 1j * z[..., 1])
        elif self.generator == "none":
            h = np.ones(np.broadcast(x, y).shape, dtype=np.complex128)
        return h


# sin and cos together, fdlibm's kernels after a Cody–Waite reduction by π/2: within 2.3e-16
# of libm (tested) for |θ| ≤ FAST_SINCOS_LIMIT, branch-free so that a loop over the waves
# vectorises; larger phases (e.g. very long temporal traces) fall back to libm.
_PIO2_HI = 1.57079632673412561417e00  # 33 leading bits of π/2: n·_PIO2_HI is exact
_PIO2_LO = 6.07710050650619224932e-11  # π/2 − _PIO2_HI
_TWO_OVER_PI = 6.36619772367581382433e-01
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
FAST_SINCOS_LIMIT = 5.0e5  # [rad] below 2^19·π/2, where the two-part reduction is exact


@nb.njit(inline="always")
def _sincos(theta: float) -> tuple[float, float]:
    """(sin θ, cos θ) for |θ| ≤ FAST_SINCOS_LIMIT.

    The quadrant n and q = n mod 4 stay floating-point numbers (integers, exact far beyond
    the limit): converting them to integers and back took scalar instructions per lane of
    the vectorised loop on AVX2 (no packed float64 ↔ int64 conversion before AVX-512). The
    same values as the integer form: n·(π/2) exactly as before, q = n − 4·⌊n/4⌋ = n & 3,
    the signs −1 where (q >> 1) & 1 (sin) and ((q + 1) >> 1) & 1 (cos)."""
    n = np.floor(theta * _TWO_OVER_PI + 0.5)
    r = (theta - n * _PIO2_HI) - n * _PIO2_LO
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    c = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    q = n - 4.0 * np.floor(n * 0.25)
    odd = (q == 1.0) | (q == 3.0)
    sin_q = c if odd else s
    cos_q = s if odd else c
    sin_sign = -1.0 if q >= 2.0 else 1.0
    cos_sign = -1.0 if (q == 1.0) | (q == 2.0) else 1.0
    return sin_q * sin_sign, cos_q * cos_sign


@uncounted
def _plane_waves(
    table: npt.NDArray[np.float64],
    ex: float,
    ey: float,
    amplitude: bool,
    out_re: npt.NDArray[np.float64],
    out_im: npt.NDArray[np.float64],
    with_phase: bool,
) -> None:
    """out = (a·)exp(j(k_x·ex + k_y·ey (+ phase))) for every wave of the table."""
    big = False
    for m in range(table.shape[1]):
        theta = table[KX, m] * ex + table[KY, m] * ey + (table[PHASE, m] if with_phase else 0.0)
        big |= abs(theta) > FAST_SINCOS_LIMIT
    for m in range(table.shape[1]):
        theta = table[KX, m] * ex + table[KY, m] * ey + (table[PHASE, m] if with_phase else 0.0)
        if big:
            s, c = math.sin(theta), math.cos(theta)
        else:
            s, c = _sincos(theta)
        a = table[AMP, m] if amplitude else 1.0
        out_re[m] = a * c
        out_im[m] = a * s


@uncounted
def anchor_phasors(
    table: npt.NDArray[np.float64],
    ex: float,
    ey: float,
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
) -> None:
    """Set each wave's phasor a·exp(jθ) at effective point (ex, ey), by direct evaluation."""
    _plane_waves(table, ex, ey, True, re, im, True)


@uncounted
def step_rotors(
    table: npt.NDArray[np.float64],
    edx: float,
    edy: float,
    rot_re: npt.NDArray[np.float64],
    rot_im: npt.NDArray[np.float64],
) -> None:
    """Unit rotors exp(j·(k_x·edx + k_y·edy)) that advance each phasor by one step."""
    _plane_waves(table, edx, edy, False, rot_re, rot_im, False)


# --- The rotation's arithmetic, written out ------------------------------------------------
#
# Every |h|² comes from one fixed order of operations, the same on any CPU: a reassociating
# loop (fast-math "reassoc") lets LLVM pick the summation order from the host's vector width
# and cost model, and an AVX2 host then sums the 32 waves differently from an AVX-512 one (at
# rounding level; seen on AMD EPYC against the Intel Xeon the fused kernels below were written
# on). The order is the one that vectorised loop took on the AVX-512 host (4-wide vectors, two
# per trip), so results there are unchanged:
#
#   re' = fma(re, rot_re, −(im·rot_im)),  im' = fma(re, rot_im, im·rot_re)   (per wave)
#   N ≥ 8: lane j = 0..7 over the waves m ≡ j (mod 8) of the first 8·⌊N/8⌋, in order;
#          Σ = ((s_0 + s_4) + (s_2 + s_6)) + ((s_1 + s_5) + (s_3 + s_7)), then the remaining
#          waves added one by one;
#   N < 8: the waves added one by one;
#   |h|² = fma(Σ_im, Σ_im, Σ_re²).


@intrinsic
def _fma_intrinsic(typingctx, a, b, c):
    """a·b + c rounded once (LLVM's llvm.fma.f64)."""
    if not all(t == nb_types.float64 for t in (a, b, c)):
        return None
    sig = nb_types.float64(nb_types.float64, nb_types.float64, nb_types.float64)

    def codegen(context, builder, signature, args):
        f64 = llvm_ir.DoubleType()
        fma = cgutils.get_or_insert_function(
            builder.module, llvm_ir.FunctionType(f64, [f64, f64, f64]), "llvm.fma.f64"
        )
        return builder.call(fma, args)

    return sig, codegen


def _fma_python(a: float, b: float, c: float) -> float:
    """Pure Python (NUMBA_DISABLE_JIT=1): a·b + c, rounded twice (within 1e-9 dB of the JIT)."""
    return a * b + c


# Pure Python has no intrinsics: the JIT-free reference takes the twice-rounded form.
fma = cast(
    "Callable[[float, float, float], float]",
    _fma_python if getattr(nb_config, "DISABLE_JIT", 0) else _fma_intrinsic,
)


@nb.njit(cache=True, nogil=True, inline="always")
def _rotate_wave(
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
    rot_re: npt.NDArray[np.float64],
    rot_im: npt.NDArray[np.float64],
    m: int,
) -> tuple[float, float]:
    """Advance phasor m by its rotor (the header's fma form); return the new phasor."""
    a = re[m]
    b = im[m]
    na = fma(a, rot_re[m], -(b * rot_im[m]))
    nb_ = fma(a, rot_im[m], b * rot_re[m])
    re[m] = na
    im[m] = nb_
    return na, nb_


@uncounted
def rotate_and_sum(
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
    rot_re: npt.NDArray[np.float64],
    rot_im: npt.NDArray[np.float64],
) -> tuple[float, float]:
    """Advance every phasor by its rotor; return Σ phasors (re, im): the complex gain h, summed
    in the order of the header above."""
    n = re.shape[0]
    n8 = n - n % 8
    sr = 0.0
    si = 0.0
    if n8 > 0:
        r0, i0 = _rotate_wave(re, im, rot_re, rot_im, 0)
        r1, i1 = _rotate_wave(re, im, rot_re, rot_im, 1)
        r2, i2 = _rotate_wave(re, im, rot_re, rot_im, 2)
        r3, i3 = _rotate_wave(re, im, rot_re, rot_im, 3)
        r4, i4 = _rotate_wave(re, im, rot_re, rot_im, 4)
        r5, i5 = _rotate_wave(re, im, rot_re, rot_im, 5)
        r6, i6 = _rotate_wave(re, im, rot_re, rot_im, 6)
        r7, i7 = _rotate_wave(re, im, rot_re, rot_im, 7)
        for base in range(8, n8, 8):
            a, b = _rotate_wave(re, im, rot_re, rot_im, base)
            r0 += a
            i0 += b
            a, b = _rotate_wave(re, im, rot_re, rot_im, base + 1)
            r1 += a
            i1 += b
            a, b = _rotate_wave(re, im, rot_re, rot_im, base + 2)
            r2 += a
            i2 += b
            a, b = _rotate_wave(re, im, rot_re, rot_im, base + 3)
            r3 += a
            i3 += b
            a, b = _rotate_wave(re, im, rot_re, rot_im, base + 4)
            r4 += a
            i4 += b
            a, b = _rotate_wave(re, im, rot_re, rot_im, base + 5)
            r5 += a
            i5 += b
            a, b = _rotate_wave(re, im, rot_re, rot_im, base + 6)
            r6 += a
            i6 += b
            a, b = _rotate_wave(re, im, rot_re, rot_im, base + 7)
            r7 += a
            i7 += b
        sr = ((r0 + r4) + (r2 + r6)) + ((r1 + r5) + (r3 + r7))
        si = ((i0 + i4) + (i2 + i6)) + ((i1 + i5) + (i3 + i7))
    for m in range(n8, n):
        a, b = _rotate_wave(re, im, rot_re, rot_im, m)
        sr += a
        si += b
    return sr, si


@uncounted
def rotate_and_power(
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
    rot_re: npt.NDArray[np.float64],
    rot_im: npt.NDArray[np.float64],
) -> float:
    """Advance every phasor by its rotor and return |Σ phasors|² (the power gain |h|²)."""
    sr, si = rotate_and_sum(re, im, rot_re, rot_im)
    return fma(si, si, sr * sr)


@uncounted
def phasor_power(re: npt.NDArray[np.float64], im: npt.NDArray[np.float64]) -> float:
    """|Σ phasors|² without advancing them."""
    sr = 0.0
    si = 0.0
    for m in range(re.shape[0]):
        sr += re[m]
        si += im[m]
    return sr * sr + si * si


# --- The fused rotation of the paper's N = 32 waves ----------------------------------------
#
# ``rotate_and_power`` is a compiled call per sample: numba does not inline it, and the call
# (four arrays passed by value, the aliasing checks of its vectorised loop) costs more than its
# 32 complex rotations. For a table of exactly FUSED_WAVES waves the sensor instead emits the
# rotation into its own loop (the intrinsics below), with the very arithmetic the vectorised
# ``rotate_and_power`` performs, so every |h|² is bit for bit the same (tests/radio):
#
#   re' = fma(re, rot_re, −(im·rot_im)),  im' = fma(re, rot_im, im·rot_re)   (per wave)
#   lane j = 0..7:  s_j = ((w_j + w_{8+j}) + w_{16+j}) + w_{24+j}            (re and im apart)
#   Σ = ((s_0 + s_4) + (s_2 + s_6)) + ((s_1 + s_5) + (s_3 + s_7)),  |h|² = fma(Σ_im, Σ_im, Σ_re²)
#
# (the order of ``rotate_and_sum`` above, for N = 32). No fast-math flag is involved: the
# order is written out. ``rotate32_powers8`` keeps
# the phasors in registers over eight samples, loading and storing them once.
#
# The Rician table of N = 32 (32 diffuse waves, then the LOS wave: FUSED_LOS_WAVES = 33) has
# ``rotate33_powers`` and ``rotate33_powers8``: the same 32-wave vectors, the LOS wave rotated
# beside them in the same fma form, added after the tree (Σ + w_32, the "one by one" of
# ``rotate_and_sum``), and both powers of ``rotate_and_power_los`` per step: |h|² and
# (K + 1)·|(Σ + w_32) − w_32|² (the diffuse waves alone, where the site blocks the LOS), so a
# caller may switch between them sample by sample.

FUSED_WAVES = 32  # the table width the fused kernels are written for: N = 32, no LOS wave
FUSED_LOS_WAVES = FUSED_WAVES + 1  # ... and with the Rician LOS wave (rotate33_*)
FUSED_STEPS = 8  # samples per call of rotate32_powers8
# Pure Python (NUMBA_DISABLE_JIT=1) has no intrinsics: the sensor then takes the general loop.
FUSED = not getattr(nb_config, "DISABLE_JIT", 0)

_LANES = 8
_BLOCKS = FUSED_WAVES // _LANES


def _phasor_rows(*arrays: nb_types.Type) -> bool:
    """The intrinsics' argument check: four 1-d C-contiguous float64 arrays."""
    return all(
        isinstance(a, nb_types.Array)
        and a.ndim == 1
        and a.layout == "C"
        and a.dtype == nb_types.float64
        for a in arrays
    )


def _emit_wave_sums(context, builder, signature, args, steps, tail):
    """LLVM IR of ``steps`` (1 or 8) rotations of FUSED_WAVES + ``tail`` (0 or 1) phasors.

    Returns each step's (Σ re, Σ im, tail re, tail im): the sums in the header's order (the
    32 waves in eight lanes and the tree, then the tail wave added) and the rotated tail wave
    (None without one). The first four arguments are the phasor rows."""
    assert steps in (1, _LANES) and tail in (0, 1)
    f64 = llvm_ir.DoubleType()
    vec = llvm_ir.VectorType(f64, _LANES)
    i32, i64 = llvm_ir.IntType(32), llvm_ir.IntType(64)
    fma_vec = cgutils.get_or_insert_function(
        builder.module, llvm_ir.FunctionType(vec, [vec, vec, vec]), "llvm.fma.v8f64"
    )
    fma_f64 = cgutils.get_or_insert_function(
        builder.module, llvm_ir.FunctionType(f64, [f64, f64, f64]), "llvm.fma.f64"
    )
    blocks, tails = [], []
    for ty, value in zip(signature.args[:4], args[:4], strict=True):
        scalars = context.make_array(ty)(context, builder, value).data
        data = builder.bitcast(scalars, vec.as_pointer())
        blocks.append([builder.gep(data, [llvm_ir.Constant(i64, t)]) for t in range(_BLOCKS)])
        if tail:
            tails.append(builder.gep(scalars, [llvm_ir.Constant(i64, FUSED_WAVES)]))
    re, im, rot_re, rot_im = ([builder.load(ptr, align=8) for ptr in row] for row in blocks)
    t_re = t_im = t_rot_re = t_rot_im = None
    if tail:
        t_re, t_im, t_rot_re, t_rot_im = (builder.load(ptr, align=8) for ptr in tails)

    def take(v, w, lanes):
        mask = llvm_ir.Constant(llvm_ir.VectorType(i32, len(lanes)), lanes)
        return builder.shuffle_vector(v, w, mask)

    def lane_sums(sums):
        """Each vector's lane sum in the tree order of the header, eight vectors at a time
        side by side (each level pairs two vectors' halves in one add); one sum alone for
        a single step."""
        if len(sums) == 1:
            v = sums[0]
            half = builder.fadd(take(v, v, [0, 1, 2, 3]), take(v, v, [4, 5, 6, 7]))
            quarter = builder.fadd(take(half, half, [0, 1]), take(half, half, [2, 3]))
            first = builder.extract_element(quarter, llvm_ir.Constant(i32, 0))
            second = builder.extract_element(quarter, llvm_ir.Constant(i32, 1))
            return [builder.fadd(second, first)]
        # Level 1: s_j + s_{j+4} of vectors 2p and 2p+1 in one vector (lanes 0-3 and 4-7).
        halves = [
            builder.fadd(
                take(sums[2 * p], sums[2 * p + 1], [0, 1, 2, 3, 8, 9, 10, 11]),
                take(sums[2 * p], sums[2 * p + 1], [4, 5, 6, 7, 12, 13, 14, 15]),
            )
            for p in range(4)
        ]
        # Level 2: (s_0 + s_4) + (s_2 + s_6) and (s_1 + s_5) + (s_3 + s_7), four vectors.
        quarters = [
            builder.fadd(
                take(halves[2 * p], halves[2 * p + 1], [0, 1, 4, 5, 8, 9, 12, 13]),
                take(halves[2 * p], halves[2 * p + 1], [2, 3, 6, 7, 10, 11, 14, 15]),
            )
            for p in range(2)
        ]
        # Level 3: the two quarter sums of each of the eight vectors.
        total = builder.fadd(
            take(quarters[0], quarters[1], [1, 3, 5, 7, 9, 11, 13, 15]),
            take(quarters[0], quarters[1], [0, 2, 4, 6, 8, 10, 12, 14]),
        )
        return [builder.extract_element(total, llvm_ir.Constant(i32, k)) for k in range(_LANES)]

    if FUSED_PASSES and not tail and steps == _LANES:
        return _emit_wave_passes(builder, blocks, fma_vec, lane_sums, steps)
    sums_re, sums_im, last = [], [], []
    for _ in range(steps):
        sum_re = sum_im = None
        for t in range(_BLOCKS):
            a, b, c, d = re[t], im[t], rot_re[t], rot_im[t]
            re[t] = builder.call(fma_vec, [a, c, builder.fneg(builder.fmul(b, d))])
            im[t] = builder.call(fma_vec, [a, d, builder.fmul(b, c)])
            sum_re = re[t] if sum_re is None else builder.fadd(sum_re, re[t])
            sum_im = im[t] if sum_im is None else builder.fadd(sum_im, im[t])
        sums_re.append(sum_re)
        sums_im.append(sum_im)
        if tail:
            a, b = t_re, t_im
            t_re = builder.call(fma_f64, [a, t_rot_re, builder.fneg(builder.fmul(b, t_rot_im))])
            t_im = builder.call(fma_f64, [a, t_rot_im, builder.fmul(b, t_rot_re)])
        last.append((t_re, t_im) if tail else (None, None))
    steps_out = []
    for sr, si, (l_re, l_im) in zip(lane_sums(sums_re), lane_sums(sums_im), last, strict=True):
        if tail:  # the remaining wave added after the tree (header: "one by one")
            sr, si = builder.fadd(sr, l_re), builder.fadd(si, l_im)
        steps_out.append((sr, si, l_re, l_im))
    for t in range(_BLOCKS):
        builder.store(re[t], blocks[0][t], align=8)
        builder.store(im[t], blocks[1][t], align=8)
    if tail:
        builder.store(t_re, tails[0], align=8)
        builder.store(t_im, tails[1], align=8)
    return steps_out


def _wide_vector_registers() -> bool:
    """Whether numba compiles for AVX-512 (32 vector registers of 8 doubles).

    numba targets the host CPU unless NUMBA_CPU_NAME / NUMBA_CPU_FEATURES say otherwise: the
    features are NUMBA_CPU_FEATURES where set, none beyond the baseline for a named CPU
    without them, else the host's (llvmlite)."""
    features = getattr(nb_config, "CPU_FEATURES", None)
    if not features:
        name = getattr(nb_config, "CPU_NAME", None)
        if name and name != "host":
            return False
        features = llvm_binding.get_host_cpu_features().flatten()
    return "+avx512f" in features.split(",")


# The eight-step block's schedule, chosen once at import (the same arithmetic either way, so
# the same bits on any CPU; tests/radio/test_fused_rotation.py runs both):
# - AVX-512 (32 registers of 8 doubles): step by step, all 32 waves' phasors and rotors (32
#   vectors) held in registers over the eight steps (``_emit_wave_sums``).
# - otherwise (AVX2: 16 registers of 4 doubles, where those 32 vectors are 64 registers' worth
#   and spill): two passes of 16 waves each (``_emit_wave_passes``), each pass the eight steps
#   of its 8 phasor and 8 rotor registers, its partial sums of every step kept in memory.
FUSED_PASSES = not _wide_vector_registers()


def _emit_wave_passes(builder, blocks, fma_vec, lane_sums, steps, group=_BLOCKS // 2):
    """The eight steps of 32 waves in passes of ``group`` blocks of 8 waves (``FUSED_PASSES``).

    Pass p rotates blocks p·group … (p + 1)·group − 1 through all eight steps, adding each
    step's rotated block into that step's running sums (re and im): Σ = ((w_0 + w_1) + w_2)
    + w_3 over the blocks, the very operations of ``_emit_wave_sums``. Between the passes the
    sums go to a stack buffer behind a compiler barrier (an empty ``asm`` that may read it),
    so LLVM keeps one pass's vectors in registers at a time instead of scheduling all
    passes together and spilling. Returns what ``_emit_wave_sums`` returns (no tail wave)."""
    f64 = llvm_ir.DoubleType()
    vec = llvm_ir.VectorType(f64, _LANES)
    i64 = llvm_ir.IntType(64)
    buffer = cgutils.alloca_once(builder, llvm_ir.ArrayType(vec, 2 * steps))
    slots = [
        builder.gep(buffer, [llvm_ir.Constant(i64, 0), llvm_ir.Constant(i64, k)])
        for k in range(2 * steps)
    ]
    barrier = llvm_ir.FunctionType(llvm_ir.VoidType(), [buffer.type])
    sums_re: list = [None] * steps
    sums_im: list = [None] * steps
    for first in range(0, _BLOCKS, group):
        last_pass = first + group >= _BLOCKS
        phasors = {
            t: [builder.load(blocks[row][t], align=8) for row in range(4)]
            for t in range(first, first + group)
        }
        for step in range(steps):
            sr = si = None
            if first > 0:
                sr = builder.load(slots[2 * step], align=64)
                si = builder.load(slots[2 * step + 1], align=64)
            for t in range(first, first + group):
                a, b, c, d = phasors[t]
                a, b = (
                    builder.call(fma_vec, [a, c, builder.fneg(builder.fmul(b, d))]),
                    builder.call(fma_vec, [a, d, builder.fmul(b, c)]),
                )
                phasors[t][0], phasors[t][1] = a, b
                sr = a if sr is None else builder.fadd(sr, a)
                si = b if si is None else builder.fadd(si, b)
            if last_pass:
                sums_re[step], sums_im[step] = sr, si
            else:
                builder.store(sr, slots[2 * step], align=64)
                builder.store(si, slots[2 * step + 1], align=64)
        for t in range(first, first + group):
            builder.store(phasors[t][0], blocks[0][t], align=8)
            builder.store(phasors[t][1], blocks[1][t], align=8)
        if not last_pass:
            builder.asm(barrier, "", "r,~{memory}", [buffer], True)
    sums = zip(lane_sums(sums_re), lane_sums(sums_im), strict=True)
    return [(sr, si, None, None) for sr, si in sums]


def _emit_power(builder, sr, si):
    """|h|² = fma(Σ_im, Σ_im, Σ_re²)."""
    f64 = llvm_ir.DoubleType()
    fma_f64 = cgutils.get_or_insert_function(
        builder.module, llvm_ir.FunctionType(f64, [f64, f64, f64]), "llvm.fma.f64"
    )
    return builder.call(fma_f64, [si, si, builder.fmul(sr, sr)])


def _emit_rotations(context, builder, signature, args, steps):
    """LLVM IR of ``steps`` (1 or 8) rotations of 32 phasors; returns each step's |h|²."""
    sums = _emit_wave_sums(context, builder, signature, args, steps, 0)
    return [_emit_power(builder, sr, si) for sr, si, _, _ in sums]


def _emit_los_rotations(context, builder, signature, args, steps):
    """LLVM IR of ``steps`` (1 or 8) rotations of 32 diffuse phasors and the LOS wave (the
    33rd); returns each step's |h|², then each step's (K + 1)·|h − LOS wave|² (the diffuse
    waves alone, ``rotate_and_power_los``), K + 1 the fifth argument."""
    k_plus_1 = args[4]
    sums = _emit_wave_sums(context, builder, signature, args, steps, 1)
    full = [_emit_power(builder, sr, si) for sr, si, _, _ in sums]
    diffuse = [
        builder.fmul(k_plus_1, _emit_power(builder, builder.fsub(sr, l_re), builder.fsub(si, l_im)))
        for sr, si, l_re, l_im in sums
    ]
    return full + diffuse


@intrinsic
def _rotate32_power(typingctx, re, im, rot_re, rot_im):
    """``rotate_and_power`` for exactly 32 waves, inlined into the caller (bit for bit).

    The caller guarantees 32 elements per array (nothing is checked at run time)."""
    if not _phasor_rows(re, im, rot_re, rot_im):
        return None
    sig = nb_types.float64(re, im, rot_re, rot_im)

    def codegen(context, builder, signature, args):
        return _emit_rotations(context, builder, signature, args, 1)[0]

    return sig, codegen


@intrinsic
def _rotate32_powers8(typingctx, re, im, rot_re, rot_im):
    """Eight ``rotate32_power`` steps, the phasors held in registers: the eight |h|²."""
    if not _phasor_rows(re, im, rot_re, rot_im):
        return None
    sig = nb_types.UniTuple(nb_types.float64, FUSED_STEPS)(re, im, rot_re, rot_im)

    def codegen(context, builder, signature, args):
        powers = _emit_rotations(context, builder, signature, args, FUSED_STEPS)
        return context.make_tuple(builder, signature.return_type, powers)

    return sig, codegen


@intrinsic
def _rotate32_powers8_stored(typingctx, re, im, rot_re, rot_im):
    """``rotate32_powers8``, the eight |h|² stored to a stack buffer of the caller: returns a
    pointer p to them (p[0] … p[7], valid in the calling function until its next call of
    this intrinsic). A compiler barrier after the stores keeps LLVM from carrying the
    eight values in registers through the caller's loop over them."""
    if not _phasor_rows(re, im, rot_re, rot_im):
        return None
    sig = nb_types.CPointer(nb_types.float64)(re, im, rot_re, rot_im)

    def codegen(context, builder, signature, args):
        powers = _emit_rotations(context, builder, signature, args, FUSED_STEPS)
        f64 = llvm_ir.DoubleType()
        i64 = llvm_ir.IntType(64)
        buffer = cgutils.alloca_once(builder, llvm_ir.ArrayType(f64, FUSED_STEPS))
        for k, power in enumerate(powers):
            slot = builder.gep(buffer, [llvm_ir.Constant(i64, 0), llvm_ir.Constant(i64, k)])
            builder.store(power, slot)
        barrier = llvm_ir.FunctionType(llvm_ir.VoidType(), [buffer.type])
        builder.asm(barrier, "", "r,~{memory}", [buffer], True)
        return builder.bitcast(buffer, f64.as_pointer())

    return sig, codegen


@intrinsic
def _stack_buffer8(typingctx):
    """A pointer to eight float64 of stack space in the calling function (one buffer per call
    site, valid until that function returns; uninitialised)."""
    sig = nb_types.CPointer(nb_types.float64)()

    def codegen(context, builder, signature, args):
        f64 = llvm_ir.DoubleType()
        buffer = cgutils.alloca_once(builder, llvm_ir.ArrayType(f64, FUSED_STEPS))
        return builder.bitcast(buffer, f64.as_pointer())

    return sig, codegen


def _los_args(re, im, rot_re, rot_im, k_plus_1) -> bool:
    """The LOS intrinsics' argument check: four phasor rows and a float64 K + 1."""
    return _phasor_rows(re, im, rot_re, rot_im) and k_plus_1 == nb_types.float64


@intrinsic
def _rotate33_powers(typingctx, re, im, rot_re, rot_im, k_plus_1):
    """``rotate_and_power_los`` for exactly 33 waves (32 diffuse + the LOS wave), inlined
    into the caller, bit for bit: (|h|², (K + 1)·|h_diffuse|²), the LOS and the blocked power.

    The caller guarantees 33 elements per array (nothing is checked at run time)."""
    if not _los_args(re, im, rot_re, rot_im, k_plus_1):
        return None
    sig = nb_types.UniTuple(nb_types.float64, 2)(re, im, rot_re, rot_im, k_plus_1)

    def codegen(context, builder, signature, args):
        powers = _emit_los_rotations(context, builder, signature, args, 1)
        return context.make_tuple(builder, signature.return_type, powers)

    return sig, codegen


@intrinsic
def _rotate33_powers8(typingctx, re, im, rot_re, rot_im, k_plus_1):
    """Eight ``rotate33_powers`` steps, the phasors held in registers: the eight |h|², then
    the eight (K + 1)·|h_diffuse|²."""
    if not _los_args(re, im, rot_re, rot_im, k_plus_1):
        return None
    sig = nb_types.UniTuple(nb_types.float64, 2 * FUSED_STEPS)(re, im, rot_re, rot_im, k_plus_1)

    def codegen(context, builder, signature, args):
        powers = _emit_los_rotations(context, builder, signature, args, FUSED_STEPS)
        return context.make_tuple(builder, signature.return_type, powers)

    return sig, codegen


_Phasors = npt.NDArray[np.float64]
# The intrinsics under their typed names (what callers, and mypy, see).
rotate32_power = cast("Callable[[_Phasors, _Phasors, _Phasors, _Phasors], float]", _rotate32_power)
rotate32_powers8 = cast(
    "Callable[[_Phasors, _Phasors, _Phasors, _Phasors], tuple[float, ...]]", _rotate32_powers8
)
rotate32_powers8_stored = cast(
    "Callable[[_Phasors, _Phasors, _Phasors, _Phasors], _Phasors]", _rotate32_powers8_stored
)
stack_buffer8 = cast("Callable[[], _Phasors]", _stack_buffer8)
rotate33_powers = cast(
    "Callable[[_Phasors, _Phasors, _Phasors, _Phasors, float], tuple[float, float]]",
    _rotate33_powers,
)
rotate33_powers8 = cast(
    "Callable[[_Phasors, _Phasors, _Phasors, _Phasors, float], tuple[float, ...]]",
    _rotate33_powers8,
)
