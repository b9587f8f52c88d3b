"""The site terms of the sensor: cell loss, smooth gain grids, the LOS/NLOS fading mixture."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rfseek.radio import Channel, Fading, FadingField, PathLoss, window_rss
from rfseek.radio.shadowing import shadow_at
from rfseek.radio.site import NO_GRID, NO_MASK, NO_RHO, Site, no_site

TOL_DB = 1e-9
CELL_M = 0.5
SHAPE = (40, 60)  # (ny, nx) floor cells: 30 m × 20 m


def _channel(k_factor: float = 0.0, average: str = "db") -> tuple[Channel, FadingField]:
    fading = Fading(k_factor=k_factor)
    channel = Channel(p_tx_dbm=0.0, pathloss=PathLoss(), fading=fading, average=average)
    return channel, fading.draw(np.random.default_rng(3))


def _site(
    loss_db: np.ndarray | None = None,
    los: np.ndarray | None = None,
    k_plus_1: float = 1.0,
    field_db: np.ndarray | None = None,
    shadow_db: np.ndarray | None = None,
    field_cell_m: float = 1.0,
) -> Site:
    cells = loss_db is not None or los is not None
    loss = np.zeros(SHAPE) if cells and loss_db is None else loss_db
    mask = np.ones(SHAPE, dtype=np.bool_) if cells and los is None else los
    return Site(
        True,
        NO_GRID if loss is None else loss,
        NO_MASK if mask is None else mask,
        CELL_M,
        k_plus_1,
        NO_GRID if field_db is None else field_db,
        NO_GRID if shadow_db is None else shadow_db,
        np.zeros(2),
        field_cell_m,
        NO_RHO,
    )


def _fly(channel: Channel, field: FadingField, site: Site | None, heading: float = 0.3):
    return window_rss(
        channel, field, np.random.default_rng(0), start_m=(2.0, 3.0), heading_rad=heading,
        speed_mps=4.0, window_s=4.0, source_m=(25.0, 15.0), site=site,
    )  # fmt: skip


def bilinear(grid: np.ndarray, x0: float, y0: float, cell: float, x: float, y: float) -> float:
    return shadow_at(grid, np.array([x0, y0]), cell, x, y, 1.0, 1.0)


def test_bilinear_reproduces_nodes_and_linear_functions() -> None:
    ny, nx, cell = 5, 7, 2.0
    jj, ii = np.mgrid[0:ny, 0:nx]
    grid = 3.0 + 0.5 * (ii * cell) - 0.25 * (jj * cell)  # linear in (x, y) from the origin
    rng = np.random.default_rng(1)
    for _ in range(200):
        x, y = rng.uniform(0.0, (nx - 1) * cell), rng.uniform(0.0, (ny - 1) * cell)
        assert bilinear(grid, 0.0, 0.0, cell, x, y) == pytest.approx(3.0 + 0.5 * x - 0.25 * y)
    assert bilinear(grid, 0.0, 0.0, cell, 4.0, 2.0) == grid[1, 2]
    # Outside the grid: the value at the nearest edge.
    assert bilinear(grid, 0.0, 0.0, cell, -5.0, -5.0) == grid[0, 0]
    assert bilinear(grid, 0.0, 0.0, cell, 100.0, 1.0) == pytest.approx(grid[0, -1] - 0.25)


def test_site_inactive_changes_nothing() -> None:
    channel, field = _channel()
    plain = _fly(channel, field, None)
    inactive = _fly(channel, field, no_site())
    assert plain.mean_dbm == inactive.mean_dbm
    np.testing.assert_array_equal(plain.samples_dbm, inactive.samples_dbm)


@pytest.mark.parametrize("average", ["db", "linear"])
def test_site_constant_cell_loss_shifts_every_sample(average: str) -> None:
    channel, field = _channel(average=average)
    plain = _fly(channel, field, None)
    lossy = _fly(channel, field, _site(loss_db=np.full(SHAPE, 7.5)))
    np.testing.assert_allclose(lossy.samples_dbm, plain.samples_dbm - 7.5, atol=TOL_DB)
    assert lossy.mean_dbm == pytest.approx(plain.mean_dbm - 7.5, abs=TOL_DB)


def test_site_cell_loss_is_piecewise_constant_per_cell() -> None:
    channel, field = _channel()
    loss = np.zeros(SHAPE)
    loss[:, 10:] = 12.0  # x ≥ 5 m
    plain = _fly(channel, field, None, heading=0.0)
    stepped = _fly(channel, field, _site(loss_db=loss), heading=0.0)
    expected = np.where(plain.x_m >= 5.0, 12.0, 0.0)
    assert 0 < np.count_nonzero(expected) < expected.size  # the flight crosses x = 5 m
    np.testing.assert_allclose(plain.samples_dbm - stepped.samples_dbm, expected, atol=TOL_DB)


@pytest.mark.parametrize("which", ["field", "shadow", "both"])
def test_site_smooth_grids_add_their_interpolated_gain(which: str) -> None:
    channel, field = _channel()
    jj, ii = np.mgrid[0:25, 0:35]
    grid = 0.2 * ii - 0.1 * jj  # [dB], linear: bilinear interpolation is exact
    site = _site(
        field_db=grid if which in ("field", "both") else None,
        shadow_db=grid if which in ("shadow", "both") else None,
    )
    plain = _fly(channel, field, None)
    shaded = _fly(channel, field, site)
    times = 2.0 if which == "both" else 1.0
    expected = times * (0.2 * plain.x_m - 0.1 * plain.y_m)
    np.testing.assert_allclose(shaded.samples_dbm - plain.samples_dbm, expected, atol=1e-8)
    assert shaded.mean_dbm == pytest.approx(plain.mean_dbm + expected.mean(), abs=1e-8)


def test_site_nlos_cells_take_the_diffuse_waves_at_unit_power() -> None:
    k = 3.0
    channel, field = _channel(k_factor=k)
    los_everywhere = _fly(channel, field, _site(los=np.ones(SHAPE, dtype=np.bool_), k_plus_1=k + 1))
    plain = _fly(channel, field, None)
    np.testing.assert_array_equal(los_everywhere.samples_dbm, plain.samples_dbm)
    nlos = _fly(channel, field, _site(los=np.zeros(SHAPE, dtype=np.bool_), k_plus_1=k + 1))
    diffuse = FadingField(table=np.ascontiguousarray(field.table[:, :-1]))
    h = diffuse.gain(nlos.x_m, nlos.y_m)
    direct_power = (k + 1.0) * np.abs(h) ** 2
    pl = channel.pathloss.loss_db(np.hypot(nlos.x_m - 25.0, nlos.y_m - 15.0))
    np.testing.assert_allclose(nlos.samples_dbm, -pl + 10 * np.log10(direct_power), atol=1e-8)


def test_site_nlos_fading_is_rayleigh_and_los_rician() -> None:
    """Power moments over many fields and points: E|h|² = 1 both; E|h|⁴ = 2 (Rayleigh) in
    NLOS, (2 + 4K + K²)/(1 + K)² = 1.5625 for K = 3 in LOS. Tolerance ≈ 5 × the spread."""
    k = 3.0
    fading = Fading(k_factor=k)
    channel = Channel(p_tx_dbm=0.0, fading=fading, pathloss=PathLoss(model="free-space"))
    powers: dict[bool, list[np.ndarray]] = {True: [], False: []}
    for seed in range(1000):
        field = fading.draw(np.random.default_rng(seed))
        for los in (True, False):
            site = _site(los=np.full(SHAPE, los), k_plus_1=k + 1)
            reading = window_rss(
                channel, field, np.random.default_rng(0), start_m=(1.0, 1.0),
                heading_rad=0.6, speed_mps=5.0, window_s=4.0, source_m=(0.0, 0.0), site=site,
            )  # fmt: skip
            pl = channel.pathloss.loss_db(np.hypot(reading.x_m, reading.y_m))
            powers[los].append(10.0 ** ((reading.samples_dbm + pl) / 10.0)[::20])
    for los, expected_m4 in ((False, 2.0), (True, (2 + 4 * k + k * k) / (1 + k) ** 2)):
        p = np.concatenate(powers[los])
        assert p.mean() == pytest.approx(1.0, abs=0.05)
        assert (p**2).mean() == pytest.approx(expected_m4, rel=0.08)
    assert math.isfinite(float(np.concatenate(powers[False]).min()))


def test_site_runs_keep_cell_terms_exact_and_shadowing_within_bound() -> None:
    """The sensor walks a leg in runs (one floor cell; smooth terms linear between the run's
    exact ends). Against the per-sample terms on a rough floor (an independent loss and LOS
    per cell, σ = 8 dB shadowing at d_corr 6 m on 1 m nodes): the cell terms are exact (a
    sample in a wrong cell would be off by dB), the shadowing within 0.05 dB (measured max
    0.028 dB over 180 000 samples; docs/model.md §9)."""
    from rfseek.radio.shadowing import unit_field

    rng = np.random.default_rng(5)
    loss = rng.uniform(0.0, 20.0, SHAPE)
    los = rng.random(SHAPE) < 0.5
    h, d_m = 1.0, 6.0
    rho = np.array([math.exp(-h / 10.0), math.exp(-math.sqrt(2.0) * h / 10.0),
                    math.exp(-h / d_m), math.exp(-math.sqrt(2.0) * h / d_m)])  # fmt: skip
    shadow = np.ascontiguousarray(8.0 * unit_field(21, 31, h, d_m, rng))
    site = Site(True, loss, los, CELL_M, 1.0, NO_GRID, shadow, np.zeros(2), h, rho)
    channel, field = _channel()
    errors = []
    for _ in range(120):
        kw = {
            "start_m": (rng.uniform(1.0, 29.0), rng.uniform(1.0, 19.0)),
            "heading_rad": rng.uniform(0.0, 2.0 * math.pi),
            "speed_mps": 1.0, "window_s": 1.0, "source_m": (25.0, 15.0),
        }  # fmt: skip
        shaded = window_rss(channel, field, np.random.default_rng(0), site=site, **kw)
        plain = window_rss(channel, field, np.random.default_rng(0), site=None, **kw)
        x, y = shaded.x_m, shaded.y_m
        fx, fy = x / CELL_M, y / CELL_M
        ix = np.clip(fx.astype(np.int64), 0, SHAPE[1] - 1)
        iy = np.clip(fy.astype(np.int64), 0, SHAPE[0] - 1)
        cond = los[iy, ix]
        exact = -loss[iy, ix] + np.array([
            shadow_at(shadow, np.zeros(2), h, xi, yi, rho[0 if c else 2], rho[1 if c else 3])
            for xi, yi, c in zip(x.tolist(), y.tolist(), cond.tolist(), strict=True)
        ])  # fmt: skip
        # positions within 1e-9 m of a cell edge may round into either cell
        clear = (np.abs(fx - np.round(fx)) > 1e-9) & (np.abs(fy - np.round(fy)) > 1e-9)
        errors.append(((shaded.samples_dbm - plain.samples_dbm) - exact)[clear])
    err = np.abs(np.concatenate(errors))
    assert err.size > 10_000
    assert err.max() < 0.05


def _stay_by_division(x: float, dx: float, lo: float, hi: float, cap: int) -> int:
    """``site._stay`` as it was written before its shortcut: always the division."""
    from rfseek.radio.site import EDGE_MARGIN_STEPS

    if dx > 0.0:
        r = (hi - x) / dx
        return cap if r - EDGE_MARGIN_STEPS > cap else max(1, math.ceil(r - EDGE_MARGIN_STEPS) - 1)
    if dx < 0.0:
        r = (x - lo) / -dx
        return cap if r - EDGE_MARGIN_STEPS >= cap else max(1, math.floor(r - EDGE_MARGIN_STEPS))
    return cap


def test_site_run_bound_skips_the_division_exactly_and_is_a_min_of_the_cap() -> None:
    """``_stay`` returns the cap without dividing when the edge is ≥ cap + 2 steps away, and
    the sensor takes each bound apart (min(longest, bound) per edge): both must give the
    division's count exactly, here on edges placed from well inside a run to cap + 3 steps
    away (either side of the shortcut's threshold and inside the edge margin, by a few ulps
    too), both directions."""
    from rfseek.radio.site import _stay

    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(4000):
        cap = int(rng.integers(1, 40))
        step = float(rng.choice([0.01, 0.04, 0.0070710678118654755, rng.uniform(1e-3, 0.3)]))
        x = float(rng.uniform(-50.0, 50.0))
        steps_to_edge = float(
            rng.choice([rng.uniform(0.0, cap + 3.0), cap + 2.0, cap + 1.0, cap, cap + 5e-7])
        )
        gap = steps_to_edge * step
        gap = float(np.nextafter(gap, gap + float(rng.choice([-1.0, 1.0])) * np.inf))
        for dx in (step, -step):
            lo, hi = (x - gap, math.inf) if dx < 0.0 else (-math.inf, x + gap)
            expected = _stay_by_division(x, dx, lo, hi, cap)
            assert _stay(x, dx, lo, hi, cap) == expected
            longer = cap + int(rng.integers(0, 20))
            assert min(cap, _stay(x, dx, lo, hi, longer)) == expected
            checked += 1
    assert _stay(1.0, 0.01, -math.inf, math.inf, 7) == 7
    assert _stay(1.0, 0.0, 0.0, 1.5, 7) == 7
    assert checked == 8000
