"""Shadowing field: exact covariance of the embedding, statistics, determinism, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from rfseek.errors import ConfigError
from rfseek.radio.shadowing import (
    Shadowing,
    ShadowingMap,
    draw_shadowing,
    embedding_spectrum,
    shadow_at,
    unit_field,
    unit_fields,
)


class _BasisNormals:
    """Stands in for a Generator: returns a fixed array from standard_normal (one basis vector)."""

    def __init__(self, z: np.ndarray) -> None:
        self.z = z

    def standard_normal(self, shape: tuple[int, ...]) -> np.ndarray:
        assert shape == self.z.shape
        return self.z


def _generator_matrix(ny: int, nx: int, cell_m: float, d_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The linear maps (real part, imaginary part): field = A · z over all 2·m_y·m_x normals."""
    spec = embedding_spectrum(ny, nx, cell_m, d_m)
    n_in = 2 * spec.size
    a_re, a_im = np.zeros((ny * nx, n_in)), np.zeros((ny * nx, n_in))
    for k in range(n_in):
        z = np.zeros((2, *spec.shape))
        z.flat[k] = 1.0
        re, im = unit_fields(ny, nx, cell_m, d_m, _BasisNormals(z))  # type: ignore[arg-type]
        a_re[:, k], a_im[:, k] = re.ravel(), im.ravel()
    return a_re, a_im


@pytest.mark.parametrize(("ny", "nx", "cell_m", "d_m"), [(5, 7, 1.0, 4.0), (6, 4, 0.5, 2.0)])
def test_unit_fields_covariance_is_exactly_gudmundson(
    ny: int, nx: int, cell_m: float, d_m: float
) -> None:
    a_re, a_im = _generator_matrix(ny, nx, cell_m, d_m)
    iy, ix = np.divmod(np.arange(ny * nx), nx)
    lag_m = np.hypot(iy[:, None] - iy[None, :], ix[:, None] - ix[None, :]) * cell_m
    target = np.exp(-lag_m / d_m)
    np.testing.assert_allclose(a_re @ a_re.T, target, atol=1e-12)
    np.testing.assert_allclose(a_im @ a_im.T, target, atol=1e-12)
    np.testing.assert_allclose(a_re @ a_im.T, 0.0, atol=1e-12)  # the two parts are independent


@pytest.mark.parametrize(("ny", "nx", "cell_m", "d_m"), [(5, 7, 1.0, 4.0), (6, 4, 0.5, 2.0)])
def test_unit_field_is_the_real_part_of_the_complex_draw(
    ny: int, nx: int, cell_m: float, d_m: float
) -> None:
    """Same normals, same field (to rounding) as unit_fields' real part: exact covariance."""
    spec = embedding_spectrum(ny, nx, cell_m, d_m)
    a = np.zeros((ny * nx, 2 * spec.size))
    for k in range(2 * spec.size):  # the field is linear in the normals: a = its matrix
        z = np.zeros((2, *spec.shape))
        z.flat[k] = 1.0
        a[:, k] = unit_field(ny, nx, cell_m, d_m, _BasisNormals(z)).ravel()  # type: ignore[arg-type]
    a_re, _ = _generator_matrix(ny, nx, cell_m, d_m)
    np.testing.assert_allclose(a, a_re, atol=1e-14)
    iy, ix = np.divmod(np.arange(ny * nx), nx)
    lag_m = np.hypot(iy[:, None] - iy[None, :], ix[:, None] - ix[None, :]) * cell_m
    np.testing.assert_allclose(a @ a.T, np.exp(-lag_m / d_m), atol=1e-12)


def test_embedding_spectrum_is_cached_and_read_only() -> None:
    s1 = embedding_spectrum(76, 121, 1.0, 4.0)
    assert embedding_spectrum(76, 121, 1.0, 4.0) is s1
    assert not s1.flags.writeable
    assert s1.shape[0] >= 2 * 75 and s1.shape[1] >= 2 * 120
    assert np.all(np.isfinite(s1)) and np.all(s1 >= 0.0)


def test_shadowing_same_seed_same_field_and_same_point_same_value() -> None:
    sh = Shadowing(3.0, 8.03, 10.0, 6.0)
    a = draw_shadowing(sh, 120.0, 75.0, np.random.default_rng(7))
    b = draw_shadowing(sh, 120.0, 75.0, np.random.default_rng(7))
    np.testing.assert_array_equal(a.unit_los, b.unit_los)
    np.testing.assert_array_equal(a.unit_nlos, b.unit_nlos)
    x, y = np.array([3.3, 50.25, 119.9]), np.array([0.1, 40.0, 74.99])
    v = a.at(x, y, np.array([True, False, True]))
    np.testing.assert_array_equal(v, a.at(x, y, np.array([True, False, True])))
    np.testing.assert_array_equal(v, b.at(x, y, np.array([True, False, True])))
    c = draw_shadowing(sh, 120.0, 75.0, np.random.default_rng(8))
    assert not np.array_equal(a.unit_los, c.unit_los)


def test_shadowing_map_covers_the_floor_and_scales_unit_fields_by_sigma() -> None:
    sh = Shadowing(3.0, 6.0, 6.0, 4.0)
    m = draw_shadowing(sh, 120.0, 75.0, np.random.default_rng(1), origin_m=(-2.0, 5.0))
    assert m.cell_m == 1.0  # min(1 m, 4 m / 4)
    assert m.unit_los.shape == (76, 121)
    # at a node the value is the node's own value times σ of the condition
    assert m.at(-2.0 + 10.0, 5.0 + 20.0, True) == pytest.approx(3.0 * m.unit_los[20, 10], abs=1e-12)
    assert m.at(-2.0 + 10.0, 5.0 + 20.0, False) == pytest.approx(
        6.0 * m.unit_nlos[20, 10], abs=1e-12
    )
    assert Shadowing.uniform(4.0, 2.0).cell_m == 0.5
    assert Shadowing.uniform(4.0, 2.0, grid_cell_m=0.25).cell_m == 0.25


def test_shadow_at_interpolates_bilinearly_and_renormalises() -> None:
    f = np.array([[0.0, 1.0], [2.0, 3.0]])
    o = np.zeros(2)
    # plain bilinear (ρ = 1): centre = mean of the four nodes = 1.5; edge midpoints
    assert shadow_at(f, o, 1.0, 0.5, 0.5, 1.0, 1.0) == pytest.approx(1.5, abs=1e-12)
    assert shadow_at(f, o, 1.0, 0.5, 0.0, 1.0, 1.0) == pytest.approx(0.5, abs=1e-12)
    # renormalised at the centre: Var = (4 + 8ρ1 + 4ρ2)/16 with ρ1 = e^-0.25, ρ2 = e^-0.354
    r1, r2 = math.exp(-0.25), math.exp(-math.sqrt(2) * 0.25)
    var = (4 + 8 * r1 + 4 * r2) / 16
    # (4 + 8·0.77880 + 4·0.70219)/16 = 0.81495: plain bilinear loses 18.5 % of σ² here
    assert var == pytest.approx(0.81495, abs=1e-5)
    assert shadow_at(f, o, 1.0, 0.5, 0.5, r1, r2) == pytest.approx(1.5 / math.sqrt(var), abs=1e-12)
    # the defaults ρ = 1, 1 are plain bilinear
    assert shadow_at(f, o, 1.0, 0.5, 0.5) == pytest.approx(1.5, abs=1e-12)
    # outside the grid the edge value is held
    assert shadow_at(f, o, 1.0, -5.0, 9.0, r1, r2) == pytest.approx(2.0, abs=1e-12)


def _pooled(fields: list[np.ndarray], lag: tuple[int, int]) -> float:
    """E[u(p) u(p + lag)] pooled over fields (lag in nodes, (dy, dx) with dy, dx ≥ 0)."""
    dy, dx = lag
    vals = [np.mean(f[: f.shape[0] - dy, : f.shape[1] - dx] * f[dy:, dx:]) for f in fields]
    return float(np.mean(vals))


def _fields(n_pairs: int, d_m: float, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out: list[np.ndarray] = []
    for _ in range(n_pairs):
        out.extend(unit_fields(76, 121, 1.0, d_m, rng))
    return out


def test_shadowing_sigma_and_autocorrelation_quick() -> None:
    # 40 fields 121x76 at 1 m, d_corr 4 m. Seed-to-seed sd (measured over 30 seeds):
    # E[u²] 0.014, ρ(lag) ≤ 0.02; tolerances 0.06 / 0.08 are 4 sd.
    fields = _fields(20, 4.0, seed=11)
    assert _pooled(fields, (0, 0)) == pytest.approx(1.0, abs=0.06)
    for lag in ((0, 2), (2, 0), (2, 2), (0, 6)):
        expect = math.exp(-math.hypot(*lag) / 4.0)
        assert _pooled(fields, lag) == pytest.approx(expect, abs=0.08)


@pytest.mark.slow
def test_shadowing_autocorrelation_along_0_45_90_degrees() -> None:
    # 400 fields: sd of ρ ≈ 0.02/√10 = 0.0063; tolerance 0.03 ≈ 5 sd.
    fields = _fields(200, 4.0, seed=12)
    assert _pooled(fields, (0, 0)) == pytest.approx(1.0, abs=0.02)
    for k in (1, 2, 4, 8):
        assert _pooled(fields, (0, k)) == pytest.approx(math.exp(-k / 4.0), abs=0.03)  # 0°
        assert _pooled(fields, (k, 0)) == pytest.approx(math.exp(-k / 4.0), abs=0.03)  # 90°
        d45 = k * math.sqrt(2.0)
        assert _pooled(fields, (k, k)) == pytest.approx(math.exp(-d45 / 4.0), abs=0.03)  # 45°


@pytest.mark.slow
def test_shadowing_autocorrelation_off_grid_through_interpolation() -> None:
    # Direction 30° (off the lattice), pairs at random off-node positions, on a fine grid
    # (h = d/16 = 0.25 m) where interpolation is close to the exponential: 400 maps of
    # 40 m x 30 m, 20 pairs each (8 m apart). Estimate sd ≈ 0.017 (measured over 600 maps);
    # interpolation bias ≤ 0.03 at h = d/10 (measured), less here. Tolerance 0.07 ≈ bias + 3 sd.
    sh = Shadowing.uniform(1.0, 4.0, grid_cell_m=0.25)
    rng = np.random.default_rng(13)
    e = np.array([math.cos(math.radians(30)), math.sin(math.radians(30))])
    lags = np.array([0.0, 0.7, 1.9, 3.3, 6.1])
    gx, gy = np.meshgrid(np.arange(5) * 8.0 + 1.0, np.arange(4) * 6.0 + 1.0)
    prods = np.zeros((400, lags.size))
    for s in range(400):
        m = draw_shadowing(sh, 40.0, 30.0, rng)
        p = np.stack([gx.ravel(), gy.ravel()], axis=1) + rng.uniform(0, 1, (20, 2))
        base = m.at(p[:, 0], p[:, 1], True)
        for j, lag in enumerate(lags):
            q = p + lag * e
            prods[s, j] = np.mean(base * m.at(q[:, 0], q[:, 1], True))
    rho = prods.mean(axis=0)
    np.testing.assert_allclose(rho, np.exp(-lags / 4.0), atol=0.07)
    assert rho[0] == pytest.approx(1.0, abs=0.04)  # unit variance off the nodes too


@pytest.mark.slow
def test_shadowing_marginal_is_gaussian_ks() -> None:
    # Points 24 m apart (ρ = e^-6 = 0.0025) at random off-node offsets, σ = 6 dB, 60 maps:
    # ≈ 2400 nearly independent N(0, 36) values.
    sh = Shadowing.uniform(6.0, 4.0)
    rng = np.random.default_rng(14)
    vals = []
    for _ in range(60):
        m = draw_shadowing(sh, 120.0, 75.0, rng)
        gx, gy = np.meshgrid(np.arange(5) * 24.0 + 2.0, np.arange(3) * 24.0 + 2.0)
        off = rng.uniform(0, 1, (2, gx.size))
        vals.append(m.at(gx.ravel() + off[0], gy.ravel() + off[1], False))
    v = np.concatenate(vals) / 6.0
    assert stats.kstest(v, "norm").pvalue > 1e-3
    assert np.std(v) == pytest.approx(1.0, abs=0.06)


def test_shadowing_seeds_and_parts_are_independent() -> None:
    # Correlation of two fields ≈ 0: N_eff ≈ 9000 m² / (2π·16 m²) ≈ 90 per field, 20 fields:
    # sd ≈ 1/√1800 = 0.024; tolerance 0.1 ≈ 4 sd.
    a = _fields(10, 4.0, seed=21)
    b = _fields(10, 4.0, seed=22)
    cross_seed = np.mean([np.mean(x * y) for x, y in zip(a, b, strict=True)])
    cross_part = np.mean([np.mean(a[2 * i] * a[2 * i + 1]) for i in range(10)])
    assert abs(cross_seed) < 0.1
    assert abs(cross_part) < 0.1
    m = draw_shadowing(Shadowing(3.0, 8.0, 10.0, 6.0), 120.0, 75.0, np.random.default_rng(3))
    assert abs(np.corrcoef(m.unit_los.ravel(), m.unit_nlos.ravel())[0, 1]) < 0.15


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((-1.0, 3.0, 4.0, 4.0), "sigma .LOS. must be >= 0"),
        ((3.0, -0.5, 4.0, 4.0), "sigma .NLOS. must be >= 0"),
        ((3.0, 3.0, 0.0, 4.0), "correlation distance .LOS. must be > 0"),
        ((3.0, 3.0, 4.0, -2.0), "correlation distance .NLOS. must be > 0"),
        ((float("nan"), 3.0, 4.0, 4.0), "finite"),
        ((3.0, 3.0, float("nan"), 4.0), "finite"),
    ],
)
def test_shadowing_bad_input_is_one_clear_line(args: tuple[float, ...], match: str) -> None:
    with pytest.raises(ConfigError, match=match) as info:
        Shadowing(*args)
    assert "\n" not in str(info.value)


def test_shadowing_bad_grid_and_queries_refused() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ConfigError, match="d_corr"):
        unit_fields(4, 4, 1.0, 0.0, rng)
    with pytest.raises(ConfigError, match="cell"):
        Shadowing(3.0, 3.0, 4.0, 4.0, grid_cell_m=0.0)
    with pytest.raises(ConfigError, match="width"):
        draw_shadowing(Shadowing.uniform(3.0, 4.0), float("nan"), 10.0, rng)
    m = draw_shadowing(Shadowing.uniform(3.0, 4.0), 10.0, 10.0, rng)
    assert isinstance(m, ShadowingMap)
    with pytest.raises(ConfigError, match="NaN"):
        m.at(float("nan"), 1.0, True)
    with pytest.raises(ConfigError, match="origin"):
        draw_shadowing(Shadowing.uniform(3.0, 4.0), 10.0, 10.0, rng, origin_m=(0.0, float("nan")))
