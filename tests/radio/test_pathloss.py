"""Path loss: analytic values at known distances, the clamp, the kernel, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rfseek.errors import ConfigError
from rfseek.radio import PATHLOSS_MODELS, SPEED_OF_LIGHT_MPS, PathLoss
from rfseek.radio.pathloss import pathloss_db_from_d2


def fspl_db(d_m: float, f_hz: float) -> float:
    """Friis free-space loss 20·log10(4π·d/λ), written independently of the module."""
    return 20.0 * math.log10(4.0 * math.pi * d_m * f_hz / 299_792_458.0)


def test_pathloss_3gpp_matches_tr36814_at_known_distances() -> None:
    pl = PathLoss("3gpp-36.814")
    assert pl.loss_db(1000.0) == pytest.approx(128.1, abs=1e-12)
    assert pl.loss_db(10.0) == pytest.approx(52.9, abs=1e-12)  # 128.1 − 2·37.6
    assert pl.loss_db(100.0) == pytest.approx(90.5, abs=1e-12)
    assert pl.loss_db(2000.0) == pytest.approx(128.1 + 37.6 * math.log10(2.0), abs=1e-12)


def test_pathloss_free_space_matches_friis() -> None:
    assert SPEED_OF_LIGHT_MPS == 299_792_458.0
    pl = PathLoss("free-space", carrier_hz=2.4e9)
    assert pl.loss_db(1.0) == pytest.approx(40.052, abs=1e-3)  # the textbook 40.05 dB
    for d in (1.0, 3.7, 25.0, 100.0, 1234.5):
        assert pl.loss_db(d) == pytest.approx(fspl_db(d, 2.4e9), abs=1e-12)
    # FSPL [dB] = 20·log10(d / km) + 20·log10(f / MHz) + 32.45: 1 km at 1 GHz is 92.45 dB.
    assert PathLoss("free-space", carrier_hz=1e9).loss_db(1000.0) == pytest.approx(92.45, abs=5e-3)


def test_pathloss_free_space_grows_20_db_per_decade_and_6_db_per_octave_of_frequency() -> None:
    pl = PathLoss("free-space")
    assert pl.loss_db(300.0) - pl.loss_db(30.0) == pytest.approx(20.0, abs=1e-12)
    pl2 = PathLoss("free-space", carrier_hz=4.8e9)
    assert pl2.loss_db(30.0) - pl.loss_db(30.0) == pytest.approx(20 * math.log10(2), abs=1e-12)


def test_pathloss_max_model_is_the_larger_of_3gpp_and_free_space() -> None:
    g, fs, mx = (PathLoss(m) for m in ("3gpp-36.814", "free-space", "max-3gpp-fs"))
    # The lines cross where 17.6·log10(d) = FSPL(1 m) − PL_3gpp(1 m): about 25.5 m at 2.4 GHz.
    d_cross = 10 ** ((fspl_db(1.0, 2.4e9) - (128.1 - 3 * 37.6)) / 17.6)
    assert 25.0 < d_cross < 26.0
    assert g.loss_db(d_cross) == pytest.approx(fs.loss_db(d_cross), abs=1e-9)
    d = np.geomspace(1.0, 2000.0, 200)
    np.testing.assert_array_equal(mx.loss_db(d), np.maximum(g.loss_db(d), fs.loss_db(d)))
    assert np.all(mx.loss_db(d[d < d_cross]) == fs.loss_db(d[d < d_cross]))
    assert np.all(mx.loss_db(d[d > d_cross]) == g.loss_db(d[d > d_cross]))
    assert g.loss_db(10.0) < fs.loss_db(10.0)  # why the max exists: 52.9 dB < 68.1 dB


def test_pathloss_log_distance_uses_the_exponent_and_the_reference() -> None:
    pl = PathLoss("log-distance", exponent=2.5, ref_distance_m=2.0)
    assert pl.loss_db(2.0) == pytest.approx(fspl_db(2.0, 2.4e9), abs=1e-12)  # PL(d0) = FSPL
    assert pl.loss_db(20.0) - pl.loss_db(2.0) == pytest.approx(25.0, abs=1e-12)  # 10·n per decade
    given_ref = PathLoss("log-distance", exponent=3.3, ref_distance_m=1.0, ref_loss_db=46.0)
    assert given_ref.loss_db(1.0) == pytest.approx(46.0, abs=1e-12)
    assert given_ref.loss_db(100.0) == pytest.approx(46.0 + 66.0, abs=1e-12)
    # Exponent 2 with the free-space reference is free space.
    np.testing.assert_allclose(
        PathLoss("log-distance", exponent=2.0, ref_distance_m=5.0).loss_db([1.0, 9.0, 90.0]),
        PathLoss("free-space").loss_db([1.0, 9.0, 90.0]),
        atol=1e-12,
    )


@pytest.mark.parametrize("model", PATHLOSS_MODELS)
def test_pathloss_clamps_distances_below_the_minimum(model: str) -> None:
    pl = PathLoss(model)
    at_1m = pl.loss_db(1.0)
    np.testing.assert_array_equal(pl.loss_db([0.0, 1e-9, 0.5, 1.0]), np.full(4, at_1m))
    assert pl.loss_db(1.5) > at_1m
    wide = PathLoss(model, min_distance_m=3.0)
    np.testing.assert_array_equal(wide.loss_db([0.0, 2.0, 3.0]), np.full(3, wide.loss_db(3.0)))


@pytest.mark.parametrize("model", PATHLOSS_MODELS)
def test_pathloss_is_vectorised_over_any_shape(model: str) -> None:
    pl = PathLoss(model)
    d = np.array([[1.0, 10.0, 100.0], [5.0, 50.0, 500.0]])
    out = pl.loss_db(d)
    assert out.shape == (2, 3)
    assert out.dtype == np.float64
    for idx in np.ndindex(d.shape):
        assert out[idx] == pl.loss_db(float(d[idx]))
    assert pl.loss_db(7.0).shape == ()


@pytest.mark.parametrize("model", PATHLOSS_MODELS)
def test_pathloss_kernel_equals_loss_db(model: str) -> None:
    pl = PathLoss(model, exponent=2.7, ref_distance_m=1.5)
    lines = pl.lines
    d = np.concatenate([[0.0, 0.3, 1.0], np.geomspace(1.01, 5000.0, 500)])
    kernel = np.array([pathloss_db_from_d2(lines, float(x * x)) for x in d])
    np.testing.assert_allclose(kernel, pl.loss_db(d), rtol=0.0, atol=1e-12)


@given(
    model=st.sampled_from(PATHLOSS_MODELS),
    d1=st.floats(0.0, 1e4, allow_nan=False),
    d2=st.floats(0.0, 1e4, allow_nan=False),
)
def test_pathloss_never_decreases_with_distance(model: str, d1: float, d2: float) -> None:
    pl = PathLoss(model)
    lo, hi = sorted((d1, d2))
    assert pl.loss_db(lo) <= pl.loss_db(hi)


def test_pathloss_rejects_nan_distance() -> None:
    with pytest.raises(ConfigError, match="distance_m"):
        PathLoss().loss_db([10.0, math.nan])


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("carrier_hz", math.nan),
        ("carrier_hz", 0.0),
        ("exponent", math.nan),
        ("exponent", -2.0),
        ("ref_distance_m", math.nan),
        ("ref_distance_m", 0.0),
        ("ref_loss_db", math.nan),
        ("min_distance_m", math.nan),
        ("min_distance_m", -1.0),
    ],
)
def test_pathloss_rejects_bad_parameters_naming_them(field: str, value: float) -> None:
    with pytest.raises(ConfigError, match=field):
        PathLoss(**{field: value})  # type: ignore[arg-type]


def test_pathloss_rejects_unknown_model() -> None:
    with pytest.raises(ConfigError, match="path-loss model"):
        PathLoss("okumura")
