"""Statistics of the XZB fading a reviewer from the field would check, against theory.

Every test is seeded: realisations come from ``Fading.draw`` on children of one
``SeedSequence`` and are evaluated with ``FadingField.gain`` at effective coordinates or with
the compiled kernels (``rss_line``, ``sense_window``). Each tolerance is several times the
seed-to-seed spread of its estimate (measured over 8–12 seeds, quoted beside it).

Reference results for unit-power Rayleigh fading h (|h|² ~ Exp(1)):
  E|h|² = 1; E|h|⁴ = 2, and 2 − 1/N for the XZB statistical model with N sinusoids;
  E[h(t+τ)h*(t)] = J0(2π f_d τ), the I/Q cross-correlation is 0;
  10·log10|h|²: mean −10γ/ln 10 = −2.507 dB, std (10/ln 10)·π/√6 = 5.570 dB;
  level-crossing rate of ρ = |h|/rms: √(2π)·f_d·ρ·e^(−ρ²); average fade duration
  (e^(ρ²) − 1)/(ρ·f_d·√(2π)) (Jakes 1974; Rappaport, Wireless Communications, §5.7.3);
  mean in dB of K iid samples: −2.507 dB at every K; dB of their linear mean:
  (10/ln 10)·(ψ(K) − ln K), ψ the digamma function.
"""

from __future__ import annotations

import contextlib
import math
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from scipy import special, stats

from rfseek.radio import Channel, Fading, PathLoss
from rfseek.radio.sensing import NO_ROTOR_SLOT, rss_line, sense_window, sensor_of
from rfseek.radio.site import no_site

N = 32
FD_TS = 0.02  # f_d·T_s of the ensembles: 50 samples per wavelength
N_REAL = 200
N_SAMP = 2000
LAGS = (5, 10, 19, 25, 30, 40, 60)  # [samples]
DB_MEAN = -10.0 * np.euler_gamma / math.log(10.0)  # −2.507 dB
DB_STD = 10.0 / math.log(10.0) * math.pi / math.sqrt(6.0)  # 5.570 dB
Complex2D = npt.NDArray[np.complex128]


def gains_along_lines(
    fading: Fading,
    seed: int,
    *,
    n_real: int = N_REAL,
    n_samp: int = N_SAMP,
    fd_ts: float = FD_TS,
    heading_rad: float = 0.0,
) -> Complex2D:
    """(n_real, n_samp) h along straight lines sampled every f_d·T_s wavelengths.

    Temporal: effective coordinate x = v·t. Spatial: a line from a random start on the floor
    along ``heading_rad``. One realisation (and one start) per child of SeedSequence(seed).
    """
    step_m = fd_ts * fading.wavelength_m  # v·T_s, so k·step = 2π·f_d·T_s
    s = np.arange(n_samp) * step_m
    h = np.empty((n_real, n_samp), dtype=np.complex128)
    for r, child in enumerate(np.random.SeedSequence(seed).spawn(n_real)):
        rng = np.random.default_rng(child)
        field = fading.draw(rng)
        if fading.domain == "temporal":
            h[r] = field.gain(s, np.zeros_like(s))
        else:
            x0, y0 = rng.uniform(-60.0, 60.0, size=2)
            h[r] = field.gain(x0 + s * math.cos(heading_rad), y0 + s * math.sin(heading_rad))
    return h


def autocorrelation(h: Complex2D, lag: int) -> complex:
    """Ensemble and time average E[h(t+τ)·h*(t)] / E|h|² at τ = lag samples."""
    return complex(
        np.mean(h[:, lag:] * np.conj(h[:, : h.shape[1] - lag])) / np.mean(np.abs(h) ** 2)
    )


def iq_cross_correlation(h: Complex2D, lag: int) -> float:
    """Correlation coefficient of h_I(t+τ) and h_Q(t)."""
    i, q = h.real, h.imag
    c = np.mean(i[:, lag:] * q[:, : h.shape[1] - lag])
    return float(c / math.sqrt(np.mean(i**2) * np.mean(q**2)))


@pytest.fixture(scope="module")
def temporal_h() -> Complex2D:
    return gains_along_lines(Fading(domain="temporal", n_sinusoids=N), seed=2024)


@pytest.fixture(scope="module")
def spatial_h() -> Complex2D:
    return gains_along_lines(Fading(domain="spatial", n_sinusoids=N), seed=2025, heading_rad=0.9)


@pytest.mark.parametrize("domain", ["temporal", "spatial"])
def test_fading_mean_power_is_one(domain: str, temporal_h: Complex2D, spatial_h: Complex2D) -> None:
    h = temporal_h if domain == "temporal" else spatial_h
    assert np.mean(np.abs(h) ** 2) == pytest.approx(1.0, abs=0.05)  # seed spread 0.007


def test_fading_fourth_moment_is_two_minus_one_over_n(temporal_h: Complex2D) -> None:
    # Seed spread of the estimate: 0.03 at 200 × 2000; 0.013 with the 800 × 2000 below.
    assert np.mean(np.abs(temporal_h) ** 4) == pytest.approx(2.0 - 1.0 / N, abs=0.1)
    for n in (8, 32):
        with pytest.warns(UserWarning) if n < 20 else contextlib.nullcontext():
            fad = Fading(domain="temporal", n_sinusoids=n)
        power = fading_power_along_lines(fad, seed=77 + n, n_real=800, n_samp=2000)
        assert np.mean(power**2) == pytest.approx(2.0 - 1.0 / n, abs=0.1)
        assert np.mean(power) == pytest.approx(1.0, abs=0.05)


def fading_power_along_lines(
    fading: Fading, seed: int, *, n_real: int, n_samp: int, fd_ts: float = FD_TS
) -> npt.NDArray[np.float64]:
    """(n_real, n_samp) |h|² through the compiled line kernel (``rss_line``) at speed 1 m/s."""
    speed_mps = 1.0
    channel = Channel(
        pathloss=PathLoss(carrier_hz=fading.carrier_hz),
        fading=fading,
        sample_rate_hz=fading.doppler_hz(speed_mps) / fd_ts,
    )
    out = np.empty((n_real, n_samp))
    for r, child in enumerate(np.random.SeedSequence(seed).spawn(n_real)):
        rng = np.random.default_rng(child)
        field = fading.draw(rng)
        x0, y0 = rng.uniform(-60.0, 60.0, size=2)
        trace = rss_line(
            channel, field, rng, start_m=(x0, y0), heading_rad=float(rng.uniform(0, 2 * np.pi)),
            speed_mps=speed_mps, source_m=(0.0, 0.0), n_samples=n_samp,
        )  # fmt: skip
        out[r] = 10.0 ** (trace.fading_db / 10.0)
    return out


def test_fading_temporal_autocorrelation_is_bessel_j0(temporal_h: Complex2D) -> None:
    for lag in LAGS:
        r = autocorrelation(temporal_h, lag)
        assert r.real == pytest.approx(
            special.j0(2 * np.pi * FD_TS * lag), abs=0.05
        )  # spread ≤ 0.005
        assert abs(r.imag) < 0.03  # spread 0.0013


@pytest.mark.parametrize("heading_rad", [0.0, 0.9, math.pi / 2, 2.5])
def test_fading_spatial_autocorrelation_is_j0_of_k_delta_in_every_direction(
    heading_rad: float,
) -> None:
    fad = Fading(domain="spatial", n_sinusoids=N)
    h = gains_along_lines(fad, seed=300 + round(10 * heading_rad), heading_rad=heading_rad)
    step_m = FD_TS * fad.wavelength_m
    for lag in LAGS:
        expected = special.j0(fad.wavenumber_rad_per_m * lag * step_m)  # J0(k·Δ)
        assert autocorrelation(h, lag).real == pytest.approx(expected, abs=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("domain", ["temporal", "spatial"])
def test_fading_in_phase_and_quadrature_are_uncorrelated(domain: str) -> None:
    # Spread of one lag's coefficient: 0.007 at 200 realisations, 0.003 at the 1000 used here.
    h = gains_along_lines(Fading(domain=domain, n_sinusoids=N), seed=41, n_real=1000)
    for lag in (0, *LAGS):
        assert abs(iq_cross_correlation(h, lag)) < 0.03
        assert abs(iq_cross_correlation(np.conj(h) * 1j, lag)) < 0.03  # Q(t+τ) against I(t)


@pytest.mark.parametrize("domain", ["temporal", "spatial"])
def test_fading_db_mean_and_std_match_exponential_power(
    domain: str, temporal_h: Complex2D, spatial_h: Complex2D
) -> None:
    h = temporal_h if domain == "temporal" else spatial_h
    db = 10.0 * np.log10(np.abs(h) ** 2)
    assert db.mean() == pytest.approx(DB_MEAN, abs=0.2)  # −2.47 ± 0.04 over seeds
    assert db.std() == pytest.approx(DB_STD, abs=0.2)  # 5.55 ± 0.02 over seeds
    assert abs(DB_MEAN + 2.507) < 1e-3
    assert abs(DB_STD - 5.570) < 1e-3


def test_fading_power_passes_ks_test_against_exponential() -> None:
    fad = Fading(n_sinusoids=N)
    power = np.empty(5000)
    for r, child in enumerate(np.random.SeedSequence(99).spawn(power.size)):
        rng = np.random.default_rng(child)
        x, y = rng.uniform(-60.0, 60.0, size=2)
        power[r] = abs(complex(fad.draw(rng).gain(x, y))) ** 2  # one sample per realisation
    assert stats.kstest(power, "expon").pvalue > 1e-4  # p ∈ [0.1, 0.7] over 6 seeds
    # The test has power: the same samples are rejected against a 10 % wrong mean.
    assert stats.kstest(power, "expon", args=(0.0, 1.1)).pvalue < 1e-4


def level_crossings(
    power: npt.NDArray[np.float64], rho: float, sample_rate_hz: float
) -> tuple[float, float]:
    """(downward crossings per second per realisation, average fade duration [s]) of ρ."""
    envelope = np.sqrt(power / power.mean())  # |h| normalised by its RMS
    below = envelope < rho
    down = np.count_nonzero(below[:, 1:] & ~below[:, :-1])
    duration_s = power.shape[1] / sample_rate_hz
    return down / (power.shape[0] * duration_s), below.sum() / sample_rate_hz / down


@pytest.mark.slow
@pytest.mark.parametrize("domain", ["temporal", "spatial"])
def test_fading_level_crossing_rate_and_fade_duration_match_theory(domain: str) -> None:
    fad = Fading(domain=domain, n_sinusoids=N)
    fd_ts = 0.005  # 200 samples per wavelength: no crossing is missed
    power = fading_power_along_lines(fad, seed=5, n_real=100, n_samp=40_000, fd_ts=fd_ts)
    f_d = fad.doppler_hz(1.0)
    for rho in (1.0, 0.316):
        lcr, afd = level_crossings(power, rho, f_d / fd_ts)
        lcr_theory = math.sqrt(2 * math.pi) * f_d * rho * math.exp(-(rho**2))
        afd_theory = (math.exp(rho**2) - 1.0) / (rho * f_d * math.sqrt(2 * math.pi))
        # Over 8 seeds: LCR +1.8 ± 0.2 % (ρ = 1), +0.7 ± 0.5 % (ρ = 0.316);
        # AFD −2.3 ± 0.2 %, −2.1 ± 0.6 % (the offsets: N = 32 and sampling at λ/200).
        assert lcr == pytest.approx(lcr_theory, rel=0.06)
        assert afd == pytest.approx(afd_theory, rel=0.08)


@pytest.mark.slow
@pytest.mark.parametrize("average", ["db", "linear"])
def test_fading_window_average_bias_of_independent_samples(average: str) -> None:
    """K iid samples through the engine's ``sense_window`` (hovering, so PL is constant)."""
    fad = Fading(generator="iid")
    channel = Channel(fading=fad, sample_rate_hz=100.0, average=average)
    rng = np.random.default_rng(11)
    field = fad.draw(rng)
    sensor = sensor_of(channel, field)
    scratch = np.empty((4, field.table.shape[1]))
    source, uav = (0.0, 0.0), (20.0, 0.0)
    no_fading_dbm = channel.p_tx_dbm - float(channel.pathloss.loss_db(20.0))
    for k in (1, 2, 5, 20, 100):
        window_s = k / channel.sample_rate_hz
        assert channel.samples_per_window(window_s) == k
        n_windows = max(60_000 // k, 4000)  # spread of the mean ≤ 0.025 dB at every K
        means = np.array([
            sense_window(
                sensor, field.table, rng, no_site(), scratch, *source, *uav, 0.0, 1.0, 0.0,
                0.0, 1.0, window_s, k, np.empty(0), NO_ROTOR_SLOT,
            )
            for _ in range(n_windows)
        ])  # fmt: skip
        bias_db = means.mean() - no_fading_dbm
        if average == "db":
            expected = DB_MEAN
        else:
            expected = 10.0 / math.log(10.0) * (special.digamma(k) - math.log(k))
        assert bias_db == pytest.approx(expected, abs=0.1), f"K = {k}"
    if average == "linear":
        # K = 100: −0.022 dB, far from the −2.5 dB of the dB mean: the test tells them apart.
        assert abs(expected - DB_MEAN) > 2.0


def test_fading_autocorrelation_first_zero_is_at_0_3827_over_doppler() -> None:
    fad = Fading(domain="temporal", n_sinusoids=N)
    sample_rate_hz = 1000.0
    first_zero_s = []
    for speed_mps in (1.0, 2.0):
        f_d = speed_mps * fad.carrier_hz / 299_792_458.0  # f_d = v·f_c/c
        # Effective coordinate v·t at t = j / f_rss, so f_d·T_s = f_d / f_rss.
        h = gains_along_lines(fad, seed=8, n_real=400, n_samp=1000, fd_ts=f_d / sample_rate_hz)
        acf = np.array([autocorrelation(h, lag).real for lag in range(80)])
        j = int(np.argmax(acf < 0.0))  # first negative lag
        assert j > 0
        zero_lag = j - 1 + acf[j - 1] / (acf[j - 1] - acf[j])  # linear interpolation
        first_zero_s.append(zero_lag / sample_rate_hz)
        # Seed spread of the estimate: 0.6 % (0.9 % at 200 realisations).
        assert zero_lag / sample_rate_hz * f_d == pytest.approx(2.4048 / (2 * np.pi), rel=0.03)
    assert abs(2.4048 / (2 * np.pi) - 0.3827) < 1e-4
    assert first_zero_s[0] / first_zero_s[1] == pytest.approx(2.0, rel=0.04)  # twice as fast


def test_fading_spatial_fades_depend_on_distance_not_speed() -> None:
    fad = Fading(domain="spatial", n_sinusoids=N)
    channel = Channel(fading=fad, sample_rate_hz=100.0)
    field = fad.draw(np.random.default_rng(12))
    kw: dict[str, Any] = {"start_m": (3.0, 4.0), "heading_rad": 0.4, "source_m": (0.0, 0.0)}
    slow = rss_line(channel, field, np.random.default_rng(0), speed_mps=1.0, n_samples=4000, **kw)
    fast = rss_line(channel, field, np.random.default_rng(0), speed_mps=2.0, n_samples=2000, **kw)
    # Sample 2j at 1 m/s and sample j at 2 m/s are the same point, 0.02·j m along the line,
    # reached at t = 2j/f_rss and j/f_rss: the same fade against distance, twice as fast in time.
    np.testing.assert_allclose(fast.x_m, slow.x_m[::2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(2.0 * fast.times_s, slow.times_s[::2], rtol=1e-15)
    np.testing.assert_allclose(
        10 ** (fast.fading_db / 10), 10 ** (slow.fading_db[::2] / 10), rtol=0, atol=1e-11
    )
    assert np.ptp(slow.fading_db) > 30.0  # a real fading trace, with deep fades


def test_fading_temporal_fade_rate_scales_with_speed() -> None:
    fad = Fading(domain="temporal", n_sinusoids=N)
    sample_rate_hz = 2000.0
    rates = []
    for speed_mps in (1.0, 2.0):
        channel = Channel(fading=fad, sample_rate_hz=sample_rate_hz)
        power = np.empty((50, 20_000))
        for r, child in enumerate(np.random.SeedSequence(13).spawn(50)):
            rng = np.random.default_rng(child)
            trace = rss_line(
                channel, fad.draw(rng), rng, start_m=(0.0, 0.0), heading_rad=0.0,
                speed_mps=speed_mps, source_m=(5.0, 5.0), n_samples=20_000,
            )  # fmt: skip
            power[r] = 10 ** (trace.fading_db / 10)
        lcr, _ = level_crossings(power, 1.0, sample_rate_hz)
        rates.append(lcr)
        f_d = fad.doppler_hz(speed_mps)
        assert lcr == pytest.approx(math.sqrt(2 * math.pi) * f_d * math.exp(-1.0), rel=0.06)
    assert rates[1] / rates[0] == pytest.approx(2.0, rel=0.05)


@pytest.mark.parametrize(("k_factor", "domain"), [(3.0, "temporal"), (10.0, "spatial")])
def test_fading_rician_has_unit_power_and_its_k_factor(k_factor: float, domain: str) -> None:
    fad = Fading(domain=domain, k_factor=k_factor, los_angle_rad=0.7)
    h = gains_along_lines(fad, seed=21, heading_rad=0.3)
    power = np.abs(h) ** 2
    m2, m4 = power.mean(), (power**2).mean()
    assert m2 == pytest.approx(1.0, abs=0.05)  # spread 0.01
    # Moment method (Greenstein et al. 1999): γ = Var(|h|²)/E²|h|², K = √(1−γ)/(1 − √(1−γ)).
    root = math.sqrt(1.0 - (m4 / m2**2 - 1.0))
    assert root / (1.0 - root) == pytest.approx(k_factor, rel=0.1)  # spread 1.7 % (K=3), 1 % (K=10)
    # The LOS phase is random per realisation: the ensemble mean of h is near 0, not √(K/(K+1)).
    assert abs(h[:, 0].mean()) < 0.25 < math.sqrt(k_factor / (k_factor + 1.0))
