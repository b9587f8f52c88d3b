"""Log-normal shadowing as a spatially consistent Gaussian random field [dB].

The shadow fading S(x) [dB] is a zero-mean stationary Gaussian field with the exponential
(Gudmundson 1991) autocorrelation E[S(x)S(x+Δ)] = σ²·exp(−|Δ|/d_corr), |Δ| the Euclidean
distance. It is generated **exactly** on a regular grid (the covariance of the grid values is
the target one, to the eigenvalue tolerance) by circulant embedding (Dietrich & Newsam 1997,
Wood & Chan 1994):

1. The n_y × n_x grid's covariance is a block-Toeplitz matrix; it is embedded in the
   block-circulant covariance of an m_y × m_x torus, m ≥ 2(n − 1), whose lags wrap
   (min(k, m − k)·h). Its eigenvalues are λ = FFT2 of its first row.
2. If min λ < −tol·max λ (tol = 1e-10) the torus is enlarged (×1.5 per axis, at most 8
   times); exponential covariance in 2-D needs little or no padding in practice. If negative
   eigenvalues remain, the ones below −1e-6·max λ raise ``ConfigError`` (the field would not
   be exact); smaller ones are set to 0 with a ``RuntimeWarning`` (variance error < 1e-6).
3. With Z a complex standard normal array (real and imaginary parts iid N(0, 1)),
   Y = FFT2(√(λ / m_x m_y) ∘ Z); the real and the imaginary part of Y restricted to the
   n_y × n_x corner are two independent fields with exactly the target covariance.

The spectrum √(λ / m_x m_y) is cached per (grid shape, cell size, d_corr). Per condition:
``draw_shadowing`` gives one unit field per condition (LOS, NLOS), independent of each other
and each with its own d_corr, as 3GPP TR 38.901 §7.5 generates the large-scale parameters of
LOS and NLOS links separately; the value at a sample is σ_cond · u_cond(x) for the sample's
condition. When both d_corr are equal, one complex FFT gives both (real part → LOS,
imaginary → NLOS); otherwise each condition takes the real part of its own draw, LOS first
(``unit_field``: two real FFTs, not a complex one, for the real part alone). Either way the
draws come from the one Generator passed in, in a fixed order.

Between grid nodes the value is interpolated bilinearly and renormalised to unit variance
(``shadow_at``): plain bilinear interpolation of a rough (exponential) field loses variance
mid-cell (σ² × 0.82 at the centre of a cell of d_corr/4), the renormalisation divides by the
exact standard deviation of the bilinear combination, √(Σ_ij w_i w_j ρ_ij), so the marginal at
any point is exactly N(0, 1). The grid spacing defaults to min(1 m, d_corr/4) of the shorter
d_corr (one field on the 120 m x 75 m floor in a few ms). Interpolation cannot reproduce the
exponential's cusp below the grid scale: off-node pairs are more correlated than exp(−Δ/d)
at short lags. Measured (d_corr 4 m, direction 30°, 600 maps, sd 0.014): with h = 1 m (the
default for d = 4 m) ρ = 0.93 / 0.70 / 0.50 / 0.25 at Δ = 0.7 / 1.9 / 3.3 / 6.1 m against
0.84 / 0.62 / 0.44 / 0.22; with h = 0.4 m (d/10) 0.87 / 0.65 / 0.45 / 0.23. Set
``grid_cell_m`` ≈ d_corr/10 where short-lag fidelity matters (≈ 6x the nodes). On the nodes
the covariance is exact. The same point always gives the same value (a pure function of the
field).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numba as nb
import numpy as np
import numpy.typing as npt
from scipy import fft as scipy_fft

from rfseek.errors import ConfigError, check_nonnegative, check_positive

EIGEN_TOLERANCE = 1e-10  # relative: eigenvalues ≥ −tol·max λ count as ≥ 0
EIGEN_CLIP_LIMIT = 1e-6  # relative: negative eigenvalues beyond this are refused
MAX_PADDINGS = 8


def _fast_len(n: int) -> int:
    """Smallest 2^a·3^b·5^c ≥ n (a fast FFT length)."""
    best = 1 << max(0, (n - 1).bit_length())
    p5 = 1
    while p5 < 2 * n:
        p35 = p5
        while p35 < 2 * n:
            p = p35
            while p < n:
                p *= 2
            best = min(best, p)
            p35 *= 3
        p5 *= 5
    return best


@lru_cache(maxsize=32)
def embedding_spectrum(ny: int, nx: int, cell_m: float, d_corr_m: float) -> npt.NDArray[np.float64]:
    """√(λ / m_y m_x) of the circulant embedding, shape (m_y, m_x) (cached, read-only)."""
    my, mx = _fast_len(max(2 * (ny - 1), 1)), _fast_len(max(2 * (nx - 1), 1))
    for _ in range(MAX_PADDINGS + 1):
        ky = np.minimum(np.arange(my), my - np.arange(my)) * cell_m
        kx = np.minimum(np.arange(mx), mx - np.arange(mx)) * cell_m
        lag_m = np.hypot(ky[:, None], kx[None, :])
        lam = np.fft.fft2(np.exp(-lag_m / d_corr_m)).real
        lam_max = float(lam.max())
        if float(lam.min()) >= -EIGEN_TOLERANCE * lam_max:
            break
        my, mx = _fast_len(int(my * 1.5)), _fast_len(int(mx * 1.5))
    lam_min = float(lam.min())
    if lam_min < -EIGEN_TOLERANCE * lam_max:
        if lam_min < -EIGEN_CLIP_LIMIT * lam_max:
            raise ConfigError(
                f"circulant embedding of the shadowing covariance is not non-negative "
                f"(min eigenvalue {lam_min / lam_max:.2e} of max) for a {nx}x{ny} grid at "
                f"{cell_m} m and d_corr {d_corr_m} m; use a finer grid or a smaller d_corr"
            )
        warnings.warn(
            f"shadowing embedding: eigenvalues down to {lam_min / lam_max:.1e} of max set to 0",
            RuntimeWarning,
            stacklevel=2,
        )
    spec = np.sqrt(np.maximum(lam, 0.0) / (my * mx))
    spec.setflags(write=False)
    return spec


def unit_fields(
    ny: int, nx: int, cell_m: float, d_corr_m: float, rng: np.random.Generator
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Two independent unit-variance fields (n_y, n_x) with correlation exp(−Δ/d_corr).

    One complex FFT: the real and the imaginary part. Draws m_y·m_x complex normals from rng
    (``rng.standard_normal((2, m_y, m_x))``: real parts, then imaginary parts).
    """
    if ny < 1 or nx < 1:
        raise ConfigError(f"shadowing grid must have at least 1x1 nodes, got {nx}x{ny}")
    check_positive("shadowing grid cell", cell_m, "m")
    check_positive("shadowing correlation distance d_corr", d_corr_m, "m")
    spec = embedding_spectrum(ny, nx, float(cell_m), float(d_corr_m))
    z = rng.standard_normal((2, *spec.shape))
    y = np.fft.fft2(spec * (z[0] + 1j * z[1]))[:ny, :nx]
    return np.ascontiguousarray(y.real), np.ascontiguousarray(y.imag)


def unit_field(
    ny: int, nx: int, cell_m: float, d_corr_m: float, rng: np.random.Generator
) -> npt.NDArray[np.float64]:
    """The real part of ``unit_fields``' draw alone, at half its cost: the same normals
    (``rng.standard_normal((2, m_y, m_x))``: real parts Z_r, then imaginary parts Z_i) and,
    to rounding, the same field, Re FFT2(S·(Z_r + i·Z_i)) = Re FFT2(S·Z_r) − Im FFT2(S·Z_i)
    with S = √(λ / m_x m_y): two real FFTs of the n_x ≤ m_x/2 + 1 columns needed.
    """
    if ny < 1 or nx < 1:
        raise ConfigError(f"shadowing grid must have at least 1x1 nodes, got {nx}x{ny}")
    check_positive("shadowing grid cell", cell_m, "m")
    check_positive("shadowing correlation distance d_corr", d_corr_m, "m")
    spec = embedding_spectrum(ny, nx, float(cell_m), float(d_corr_m))
    z = rng.standard_normal((2, *spec.shape))
    f_re = scipy_fft.rfft2(spec * z[0], overwrite_x=True)[:ny, :nx]
    f_im = scipy_fft.rfft2(spec * z[1], overwrite_x=True)[:ny, :nx]
    return np.ascontiguousarray(f_re.real - f_im.imag)


@dataclass(frozen=True)
class Shadowing:
    """Shadow-fading parameters per condition.

    Args:
        sigma_los_db: σ_SF in LOS [dB] (≥ 0; 0 = no shadowing there).
        sigma_nlos_db: σ_SF in NLOS [dB].
        corr_los_m: decorrelation distance d_corr in LOS [m] (> 0).
        corr_nlos_m: d_corr in NLOS [m].
        grid_cell_m: grid spacing [m]; None = min(1 m, min(d_corr)/4).
    """

    sigma_los_db: float
    sigma_nlos_db: float
    corr_los_m: float
    corr_nlos_m: float
    grid_cell_m: float | None = None

    def __post_init__(self) -> None:
        check_nonnegative("shadowing sigma (LOS)", self.sigma_los_db, "dB")
        check_nonnegative("shadowing sigma (NLOS)", self.sigma_nlos_db, "dB")
        check_positive("shadowing correlation distance (LOS)", self.corr_los_m, "m")
        check_positive("shadowing correlation distance (NLOS)", self.corr_nlos_m, "m")
        if self.grid_cell_m is not None:
            check_positive("shadowing grid cell", self.grid_cell_m, "m")

    @classmethod
    def uniform(cls, sigma_db: float, corr_m: float, grid_cell_m: float | None = None) -> Shadowing:
        """The same σ and d_corr in both conditions (``--shadowing-db σ --shadowing-corr-m d``)."""
        return cls(sigma_db, sigma_db, corr_m, corr_m, grid_cell_m)

    @property
    def cell_m(self) -> float:
        """Grid spacing [m]."""
        if self.grid_cell_m is not None:
            return self.grid_cell_m
        return min(1.0, min(self.corr_los_m, self.corr_nlos_m) / 4.0)


@dataclass(frozen=True)
class ShadowingMap:
    """One realisation: unit fields per condition on a grid of nodes, and their σ.

    Node (i, j) sits at (origin_x + j·cell, origin_y + i·cell); fields have shape (n_y, n_x).
    """

    unit_los: npt.NDArray[np.float64]
    unit_nlos: npt.NDArray[np.float64]
    origin_m: npt.NDArray[np.float64]  # (2,) [m]
    cell_m: float
    shadowing: Shadowing

    @property
    def rho_los(self) -> tuple[float, float]:
        """(ρ(h), ρ(√2·h)) of the LOS field: the renormalisation's neighbour correlations."""
        return _rhos(self.cell_m, self.shadowing.corr_los_m)

    @property
    def rho_nlos(self) -> tuple[float, float]:
        """(ρ(h), ρ(√2·h)) of the NLOS field."""
        return _rhos(self.cell_m, self.shadowing.corr_nlos_m)

    def at(
        self, x_m: npt.ArrayLike, y_m: npt.ArrayLike, los: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        """Shadowing [dB] at points (x, y) [m] under condition ``los`` (arrays broadcast)."""
        x, y, b = np.broadcast_arrays(
            np.asarray(x_m, dtype=np.float64), np.asarray(y_m, dtype=np.float64), np.asarray(los)
        )
        if np.any(np.isnan(x)) or np.any(np.isnan(y)):
            raise ConfigError("shadowing query contains NaN coordinates")
        out = np.empty(x.shape, dtype=np.float64)
        r_l, r_n = self.rho_los, self.rho_nlos
        s_l, s_n = self.shadowing.sigma_los_db, self.shadowing.sigma_nlos_db
        for k in np.ndindex(x.shape):
            if b[k]:
                out[k] = s_l * shadow_at(
                    self.unit_los, self.origin_m, self.cell_m, float(x[k]), float(y[k]), *r_l
                )
            else:
                out[k] = s_n * shadow_at(
                    self.unit_nlos, self.origin_m, self.cell_m, float(x[k]), float(y[k]), *r_n
                )
        return out


def _rhos(cell_m: float, d_corr_m: float) -> tuple[float, float]:
    return math.exp(-cell_m / d_corr_m), math.exp(-math.sqrt(2.0) * cell_m / d_corr_m)


def draw_shadowing(
    shadowing: Shadowing,
    width_m: float,
    height_m: float,
    rng: np.random.Generator,
    origin_m: tuple[float, float] = (0.0, 0.0),
) -> ShadowingMap:
    """One shadowing realisation covering [x0, x0 + width] × [y0, y0 + height] [m]."""
    check_positive("shadowing area width", width_m, "m")
    check_positive("shadowing area height", height_m, "m")
    origin = np.array(origin_m, dtype=np.float64)
    if origin.shape != (2,) or not np.all(np.isfinite(origin)):
        raise ConfigError(f"shadowing origin must be two finite numbers [m], got {origin_m!r}")
    h = shadowing.cell_m
    nx, ny = math.ceil(width_m / h - 1e-9) + 1, math.ceil(height_m / h - 1e-9) + 1
    d_l, d_n = shadowing.corr_los_m, shadowing.corr_nlos_m
    if d_l == d_n:
        u_los, u_nlos = unit_fields(ny, nx, h, d_l, rng)
    else:
        u_los = unit_field(ny, nx, h, d_l, rng)
        u_nlos = unit_field(ny, nx, h, d_n, rng)
    return ShadowingMap(u_los, u_nlos, origin, h, shadowing)


@nb.njit(cache=True, nogil=True, inline="always")
def node_pair(f: float, n: int) -> tuple[int, int, float]:
    """Nodes (k, k1) either side of grid coordinate ``f`` on an axis of ``n`` nodes and the
    fraction t past k: k1 = k + 1 (k = n − 2 at the far edge; k = k1 = 0 for one node), f
    clamped to [0, n − 1] (beyond the grid the edge value holds)."""
    f = min(max(f, 0.0), n - 1.0)
    k = min(int(f), n - 2) if n > 1 else 0
    return k, (k + 1 if n > 1 else k), f - k


@nb.njit(cache=True, nogil=True, inline="always")
def renormalised_bilinear(
    f00: float,
    f01: float,
    f10: float,
    f11: float,
    tx: float,
    ty: float,
    rho_side: float,
    rho_diag: float,
) -> float:
    """Bilinear combination of the four nodes (f_ij: row i, column j) at fractions (tx, ty),
    divided by its standard deviation for unit-variance nodes with side/diagonal correlations
    ``rho_side``/``rho_diag`` (1 and 1: plain bilinear)."""
    w00 = (1.0 - tx) * (1.0 - ty)
    w01 = tx * (1.0 - ty)
    w10 = (1.0 - tx) * ty
    w11 = tx * ty
    v = w00 * f00 + w01 * f01 + w10 * f10 + w11 * f11
    var = (
        w00 * w00
        + w01 * w01
        + w10 * w10
        + w11 * w11
        + 2.0 * rho_side * (w00 * w01 + w10 * w11 + w00 * w10 + w01 * w11)
        + 2.0 * rho_diag * (w00 * w11 + w01 * w10)
    )
    return v / math.sqrt(var)


@nb.njit(cache=True, nogil=True, inline="always")
def shadow_at(
    field: npt.NDArray[np.float64],
    origin: npt.NDArray[np.float64],
    cell: float,
    x: float,
    y: float,
    rho_side: float = 1.0,
    rho_diag: float = 1.0,
) -> float:
    """Unit-variance field at (x, y) [m]: bilinear in the nodes, renormalised to variance 1.

    ``rho_side`` = exp(−h/d_corr), ``rho_diag`` = exp(−√2·h/d_corr) (``ShadowingMap.rho_*``);
    1 and 1 give plain bilinear interpolation. Outside the grid the nearest edge value is used.
    """
    ny, nx = field.shape
    j, j1, tx = node_pair((x - origin[0]) / cell, nx)
    i, i1, ty = node_pair((y - origin[1]) / cell, ny)
    return renormalised_bilinear(
        field[i, j], field[i, j1], field[i1, j], field[i1, j1], tx, ty, rho_side, rho_diag
    )
