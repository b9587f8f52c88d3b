"""Fading: parameters, the drawn plane-wave table, and the kernels against direct evaluation."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from rfseek.errors import ConfigError
from rfseek.radio import SPEED_OF_LIGHT_MPS, Fading, FadingField
from rfseek.radio.fading import (
    AMP,
    KX,
    KY,
    MIN_SINUSOIDS,
    RECOMMENDED_MIN_SINUSOIDS,
    anchor_phasors,
    phasor_power,
    rotate_and_power,
    step_rotors,
)


@pytest.mark.parametrize("n", [0, 4, 7])
def test_fading_rejects_fewer_than_eight_sinusoids(n: int) -> None:
    assert MIN_SINUSOIDS == 8
    with pytest.raises(ConfigError, match="n_sinusoids"):
        Fading(n_sinusoids=n)


@pytest.mark.parametrize("n", [8, 12, 19])
def test_fading_warns_below_twenty_sinusoids(n: int) -> None:
    assert RECOMMENDED_MIN_SINUSOIDS == 20
    with pytest.warns(UserWarning, match="n_sinusoids"):
        Fading(n_sinusoids=n)


@pytest.mark.parametrize(("n", "generator"), [(20, "sos"), (32, "sos"), (10, "iid")])
def test_fading_does_not_warn_at_twenty_or_more_or_without_sinusoids(
    n: int, generator: str
) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Fading(n_sinusoids=n, generator=generator)


@pytest.mark.parametrize("n", [math.nan, math.inf, 32.5, "32", True])
def test_fading_rejects_a_non_integer_sinusoid_count_naming_it(n: object) -> None:
    with pytest.raises(ConfigError, match="n_sinusoids"):
        Fading(n_sinusoids=n)  # type: ignore[arg-type]


def test_fading_accepts_an_integral_float_sinusoid_count() -> None:
    field = Fading(n_sinusoids=32.0).draw(np.random.default_rng(0))  # type: ignore[arg-type]
    assert field.table.shape == (4, 32)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("k_factor", math.nan),
        ("k_factor", -1.0),
        ("los_angle_rad", math.nan),
        ("carrier_hz", math.nan),
        ("carrier_hz", 0.0),
    ],
)
def test_fading_rejects_bad_parameters_naming_them(field: str, value: float) -> None:
    with pytest.raises(ConfigError, match=field):
        Fading(**{field: value})  # type: ignore[arg-type]


@pytest.mark.parametrize(("field", "value"), [("generator", "jakes"), ("domain", "frequency")])
def test_fading_rejects_unknown_choices(field: str, value: str) -> None:
    with pytest.raises(ConfigError, match=f"fading {field}"):
        Fading(**{field: value})  # type: ignore[arg-type]


def test_fading_doppler_is_speed_times_carrier_over_c() -> None:
    fad = Fading(carrier_hz=2.4e9)
    assert fad.wavelength_m == pytest.approx(0.1249135242, rel=1e-9)
    assert fad.doppler_hz(2.0) == pytest.approx(2.0 * 2.4e9 / SPEED_OF_LIGHT_MPS, rel=1e-15)
    assert fad.doppler_hz(2.0) == pytest.approx(2.0 / fad.wavelength_m, rel=1e-15)
    assert fad.doppler_hz(4.0) == pytest.approx(32.02, abs=0.01)


@pytest.mark.parametrize(
    ("generator", "k_factor", "n_waves"),
    [("sos", 0.0, 32), ("sos", 3.0, 33), ("iid", 0.0, 0), ("iid", 2.0, 1), ("none", 0.0, 0)],
)
def test_fading_draw_has_unit_mean_power(generator: str, k_factor: float, n_waves: int) -> None:
    field = Fading(generator=generator, k_factor=k_factor).draw(np.random.default_rng(1))
    assert field.table.shape == (4, n_waves)
    assert field.table.flags.c_contiguous
    assert not field.table.flags.writeable
    total = float(np.sum(field.table[AMP] ** 2)) + 2.0 * field.iid_sigma**2
    if generator != "none":
        assert total == pytest.approx(1.0, abs=1e-14)
    if k_factor > 0:
        assert field.table[AMP, -1] ** 2 == pytest.approx(k_factor / (k_factor + 1.0))


def test_fading_sos_angles_follow_xzb() -> None:
    fad = Fading(n_sinusoids=32)
    field = fad.draw(np.random.default_rng(2))
    kx, ky = field.table[KX], field.table[KY]
    np.testing.assert_allclose(np.hypot(kx, ky), fad.wavenumber_rad_per_m, rtol=1e-14)
    n = np.arange(1, 33)
    alpha = np.arctan2(ky, kx)
    # α_n = (2πn + u_n)/N with u_n in [−π, π): each angle in its own sector of width 2π/N.
    offset = np.angle(np.exp(1j * (alpha - 2 * np.pi * n / 32)))
    assert np.all(np.abs(offset) <= np.pi / 32 + 1e-12)
    np.testing.assert_allclose(field.table[AMP], 32**-0.5)


def test_fading_draw_is_one_deterministic_realisation_per_generator() -> None:
    fad = Fading(k_factor=1.0)
    a = fad.draw(np.random.default_rng(7))
    b = fad.draw(np.random.default_rng(7))
    c = fad.draw(np.random.default_rng(8))
    np.testing.assert_array_equal(a.table, b.table)
    assert not np.array_equal(a.table, c.table)


def test_fading_spatial_field_is_a_function_of_position() -> None:
    field = Fading().draw(np.random.default_rng(3))
    x = np.array([1.0, 2.5, 1.0])
    y = np.array([-4.0, 0.3, -4.0])
    h = field.gain(x, y)
    assert h.shape == (3,)
    assert h[0] == h[2]
    assert field.gain(x.reshape(3, 1), y.reshape(3, 1)).shape == (3, 1)


def test_fading_gain_of_none_is_one_and_iid_needs_a_generator() -> None:
    none = Fading(generator="none").draw(np.random.default_rng(0))
    np.testing.assert_array_equal(none.gain([0.0, 5.0], [1.0, 2.0]), [1.0, 1.0])
    iid = Fading(generator="iid").draw(np.random.default_rng(0))
    with pytest.raises(ConfigError, match="random generator"):
        iid.gain([0.0], [0.0])
    a = iid.gain([0.0, 0.0], [0.0, 0.0], rng=np.random.default_rng(4))
    assert a[0] != a[1]  # independent per sample, even at one point


def test_fading_generator_codes() -> None:
    table = np.zeros((4, 0))
    codes = {
        g: FadingField(table.copy(), generator=g).generator_code for g in ("none", "sos", "iid")
    }
    assert codes == {"none": 0, "sos": 1, "iid": 2}


@pytest.mark.parametrize("k_factor", [0.0, 4.0])
def test_fading_kernels_match_direct_evaluation(k_factor: float) -> None:
    field = Fading(k_factor=k_factor).draw(np.random.default_rng(5))
    m = field.table.shape[1]
    re, im, rot_re, rot_im = (np.empty(m) for _ in range(4))
    x0, y0, dx, dy = 12.3, -7.1, 0.013, -0.004
    anchor_phasors(field.table, x0, y0, re, im)
    h0 = field.gain(x0, y0)
    assert complex(re.sum(), im.sum()) == pytest.approx(complex(h0), abs=1e-14)
    assert phasor_power(re, im) == pytest.approx(abs(h0) ** 2, abs=1e-14)
    step_rotors(field.table, dx, dy, rot_re, rot_im)
    np.testing.assert_allclose(np.hypot(rot_re, rot_im), 1.0, rtol=1e-15)
    for i in range(1, 200):
        power = rotate_and_power(re, im, rot_re, rot_im)
        assert power == pytest.approx(abs(field.gain(x0 + i * dx, y0 + i * dy)) ** 2, abs=1e-12)


@pytest.mark.parametrize("scale_m", [1.0, 100.0, 5_000.0, 2e6])
def test_anchor_phasors_match_numpy_at_any_range(scale_m: float) -> None:
    # The fast sin/cos (and its libm fallback beyond FAST_SINCOS_LIMIT) against numpy.
    from rfseek.radio.fading import anchor_phasors, step_rotors

    rng = np.random.default_rng(5)
    field = Fading(k_factor=1.0).draw(rng)
    amp, kx, ky, ph = field.table
    for _ in range(50):
        ex, ey = rng.uniform(-scale_m, scale_m, size=2)
        re, im = np.empty(amp.shape[0]), np.empty(amp.shape[0])
        anchor_phasors(field.table, ex, ey, re, im)
        theta = kx * ex + ky * ey + ph
        np.testing.assert_allclose(re, amp * np.cos(theta), rtol=0, atol=1e-15)
        np.testing.assert_allclose(im, amp * np.sin(theta), rtol=0, atol=1e-15)
        step_rotors(field.table, ex, ey, re, im)
        np.testing.assert_allclose(re, np.cos(kx * ex + ky * ey), rtol=0, atol=1e-15)
        np.testing.assert_allclose(im, np.sin(kx * ex + ky * ey), rtol=0, atol=1e-15)


def _sincos_integer_quadrant(theta: float) -> tuple[float, float]:
    """The fast sin/cos as it was written before its quadrant became a float (rfseek ≤ 7bc3684):
    the reference of ``test_sincos_quadrant_as_a_float_is_the_integer_form_bit_for_bit``."""
    from rfseek.radio import fading as f

    n = math.floor(theta * f._TWO_OVER_PI + 0.5)
    r = (theta - n * f._PIO2_HI) - n * f._PIO2_LO
    z = r * r
    s = r + r * z * (f._S1 + z * (f._S2 + z * (f._S3 + z * (f._S4 + z * (f._S5 + z * f._S6)))))
    c = (
        1.0
        - 0.5 * z
        + z * z * (f._C1 + z * (f._C2 + z * (f._C3 + z * (f._C4 + z * (f._C5 + z * f._C6)))))
    )
    q = int(n) & 3
    odd = q & 1
    sin_q = c if odd else s
    cos_q = s if odd else c
    return sin_q * (1.0 - 2.0 * ((q >> 1) & 1)), cos_q * (1.0 - 2.0 * (((q + 1) >> 1) & 1))


def test_sincos_quadrant_as_a_float_is_the_integer_form_bit_for_bit() -> None:
    """``_sincos`` (compiled: the vectorised loop of ``anchor_phasors``) keeps n and n mod 4 as
    floats: the same bits as the integer form, in every quadrant, for negative phases, at the
    quadrant edges and near the fast path's limit."""
    import numba as nb

    from rfseek.radio.fading import FAST_SINCOS_LIMIT, _sincos

    @nb.njit(cache=False)
    def compiled(thetas: np.ndarray) -> np.ndarray:  # type: ignore[type-arg]
        out = np.empty((thetas.shape[0], 2))
        for i in range(thetas.shape[0]):
            out[i, 0], out[i, 1] = _sincos(thetas[i])
        return out

    rng = np.random.default_rng(11)
    edges = np.arange(-40, 41) * (math.pi / 4)  # quadrant edges (k·π/2) and their midpoints
    thetas = np.concatenate([
        rng.uniform(-10.0, 10.0, 20_000),
        rng.uniform(-FAST_SINCOS_LIMIT, FAST_SINCOS_LIMIT, 20_000),
        edges, np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf),
        [0.0, -0.0, 1e-300, -1e-300, FAST_SINCOS_LIMIT, -FAST_SINCOS_LIMIT],
    ])  # fmt: skip
    expected = np.array([_sincos_integer_quadrant(float(t)) for t in thetas])
    got = compiled(thetas)
    np.testing.assert_array_equal(got.view(np.int64), expected.view(np.int64))
    # ... and the vectorised loop of the engine's anchoring, wave by wave
    field = Fading().draw(rng)
    amp, kx, ky, ph = field.table
    re, im = np.empty(amp.shape[0]), np.empty(amp.shape[0])
    for ex, ey in rng.uniform(-200.0, 200.0, size=(200, 2)):
        anchor_phasors(field.table, ex, ey, re, im)
        ref = np.array([_sincos_integer_quadrant(float(t)) for t in (kx * ex + ky * ey) + ph])
        np.testing.assert_array_equal((amp * ref[:, 1]).view(np.int64), re.view(np.int64))
        np.testing.assert_array_equal((amp * ref[:, 0]).view(np.int64), im.view(np.int64))
