"""The receiver sensitivity: a sample below it is lost, the window averages the received ones."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rfseek.errors import ConfigError
from rfseek.params import MAX_SENSITIVITY_DBM, MIN_SENSITIVITY_DBM, check_sensitivity_dbm
from rfseek.radio import Channel, Fading, PathLoss, rss_direct, window_rss
from rfseek.radio.site import NO_GRID, Site

SOURCE_M = (0.0, 0.0)
TOL_DB = 1e-9


def _reading(channel: Channel, *, seed: int = 1, flown_m: float | None = 1.2, site=None):
    field = channel.fading.draw(np.random.default_rng(seed))
    r = window_rss(
        channel, field, np.random.default_rng(2), start_m=(30.0, 5.0), heading_rad=0.3,
        speed_mps=2.0, window_s=1.0, source_m=SOURCE_M, flown_m=flown_m, site=site,
    )  # fmt: skip
    return field, r


def _report(samples_dbm: np.ndarray, floor_dbm: float, average: str) -> float:
    """What the receiver reports, by hand: the average of the samples at or above the floor."""
    rx = samples_dbm[samples_dbm >= floor_dbm]
    if rx.size == 0:
        return floor_dbm
    if average == "db":
        return float(rx.mean())
    return float(10.0 * np.log10(np.mean(10.0 ** (rx / 10.0))))


@pytest.mark.parametrize("average", ["db", "linear"])
@pytest.mark.parametrize("flown_m", [None, 1.2])  # a full leg; a leg that ends in a hover
def test_sense_window_sensitivity_matches_direct_evaluation(
    average: str, flown_m: float | None
) -> None:
    plain = Channel(average=average)
    field, r0 = _reading(plain, flown_m=flown_m)
    direct = rss_direct(
        plain, field, x_m=r0.x_m, y_m=r0.y_m, times_s=r0.times_s, speed_mps=2.0,
        source_m=SOURCE_M,
    )  # fmt: skip
    # A floor inside the window's spread: some samples lost, some received.
    floor = float(np.median(direct))
    ch = Channel(average=average, sensitivity_dbm=floor)
    _, r = _reading(ch, flown_m=flown_m)
    lost = direct < floor
    assert 0 < lost.sum() < lost.size
    assert r.mean_dbm == pytest.approx(_report(direct, floor, average), abs=TOL_DB)
    np.testing.assert_array_equal(np.isnan(r.samples_dbm), lost)
    np.testing.assert_allclose(r.samples_dbm[~lost], direct[~lost], atol=TOL_DB, rtol=0)
    # Received samples only: the report lies above the plain average of every sample.
    assert r.mean_dbm > r0.mean_dbm


def test_sense_window_sensitivity_above_every_sample_reads_the_floor() -> None:
    _, r0 = _reading(Channel())
    floor = math.ceil(float(np.max(r0.samples_dbm))) + 1.0
    _, r = _reading(Channel(sensitivity_dbm=floor))
    assert r.mean_dbm == floor
    assert np.isnan(r.samples_dbm).all()


def test_sense_window_sensitivity_below_every_sample_changes_nothing_but_rounding() -> None:
    _, r0 = _reading(Channel())
    _, r = _reading(Channel(sensitivity_dbm=MIN_SENSITIVITY_DBM))
    assert r.mean_dbm == pytest.approx(r0.mean_dbm, abs=TOL_DB)
    np.testing.assert_array_equal(r.samples_dbm, r0.samples_dbm)


def test_sense_window_sensitivity_none_is_the_paper_channel_bit_for_bit() -> None:
    _, r0 = _reading(Channel())
    _, r = _reading(Channel(sensitivity_dbm=None))
    assert r.mean_dbm == r0.mean_dbm
    np.testing.assert_array_equal(r.samples_dbm, r0.samples_dbm)


@pytest.mark.parametrize("average", ["db", "linear"])
def test_sense_window_sensitivity_applies_on_a_site(average: str) -> None:
    """With site terms (cell loss, shadowing, LOS mixture) the floor selects exactly the
    samples the site's sensor gives without one."""
    rng = np.random.default_rng(5)
    shape, cell_m = (40, 80), 0.5
    loss = rng.uniform(0.0, 12.0, shape)
    los = rng.random(shape) < 0.5
    shadow = rng.normal(0.0, 6.0, (22, 42))
    rho = np.array([0.8, 0.7, 0.8, 0.7])
    site = Site(True, loss, los, cell_m, 6.0, NO_GRID, shadow, np.zeros(2), 1.0, rho)
    fading = Fading(k_factor=5.0)
    plain = Channel(pathloss=PathLoss(), fading=fading, average=average)
    _, r0 = _reading(plain, site=site, flown_m=None)
    floor = float(np.quantile(r0.samples_dbm, 0.4))
    ch = Channel(pathloss=PathLoss(), fading=fading, average=average, sensitivity_dbm=floor)
    _, r = _reading(ch, site=site, flown_m=None)
    lost = r0.samples_dbm < floor
    assert 0 < lost.sum() < lost.size
    np.testing.assert_array_equal(np.isnan(r.samples_dbm), lost)
    np.testing.assert_array_equal(r.samples_dbm[~lost], r0.samples_dbm[~lost])
    assert r.mean_dbm == pytest.approx(_report(r0.samples_dbm, floor, average), abs=1e-11)


@pytest.mark.parametrize(
    ("value", "what"),
    [
        (math.nan, "must be a finite number"),
        (math.inf, "must be a finite number"),
        (MAX_SENSITIVITY_DBM + 1.0, "out of range"),
        (MIN_SENSITIVITY_DBM - 1.0, "out of range"),
        ("-95", "valid number"),
    ],
)
def test_channel_sensitivity_refused_in_one_line(value: object, what: str) -> None:
    with pytest.raises(ConfigError) as err:
        Channel(sensitivity_dbm=value)  # type: ignore[arg-type]
    text = str(err.value)
    assert "\n" not in text
    assert text.startswith("sensitivity_dbm = ")
    assert what in text
    assert "-200 ≤ x ≤ 0 [dBm]" in text


def test_check_sensitivity_accepts_none_and_integers() -> None:
    assert check_sensitivity_dbm(None) is None
    assert check_sensitivity_dbm(-95) == -95.0
    assert Channel(sensitivity_dbm=-95).sensitivity_dbm == -95.0
