"""Sensing: window readings and line traces against direct evaluation, chunking, bad input."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt
import pytest

from rfseek.errors import ConfigError
from rfseek.radio import (
    PATHLOSS_MODELS,
    Channel,
    Fading,
    FadingField,
    PathLoss,
    average_window,
    rss_direct,
    window_rss,
)
from rfseek.radio.fading import anchor_phasors, phasor_power, rotate_and_power, step_rotors
from rfseek.radio.sensing import (
    ANCHOR_BLOCK,
    NO_ROTOR_SLOT,
    POWER_FLOOR,
    LineTrace,
    rotor_scratch,
    rss_line,
    sense_leg,
    sense_window,
    sensor_of,
)
from rfseek.radio.site import no_site

TOL_DB = 1e-9


def make(
    generator: str = "sos",
    domain: str = "spatial",
    k_factor: float = 0.0,
    model: str = "3gpp-36.814",
    average: str = "db",
    sample_rate_hz: float = 100.0,
    seed: int = 0,
) -> tuple[Channel, FadingField]:
    fading = Fading(generator=generator, domain=domain, k_factor=k_factor)
    channel = Channel(
        p_tx_dbm=3.0,
        pathloss=PathLoss(model=model),
        fading=fading,
        sample_rate_hz=sample_rate_hz,
        average=average,
    )
    return channel, fading.draw(np.random.default_rng(seed))


def direct_of(
    channel: Channel,
    field: FadingField,
    x_m: npt.ArrayLike,
    y_m: npt.ArrayLike,
    times_s: npt.ArrayLike,
    speed_mps: float,
    source_m: tuple[float, float],
    rng: np.random.Generator | None = None,
) -> npt.NDArray[np.float64]:
    return rss_direct(
        channel, field, x_m=x_m, y_m=y_m, times_s=times_s, speed_mps=speed_mps,
        source_m=source_m, rng=rng,
    )  # fmt: skip


WINDOW: dict[str, Any] = {
    "start_m": (12.0, -5.0),
    "heading_rad": 2.2,
    "speed_mps": 2.0,
    "window_s": 1.0,
    "source_m": (-20.0, 14.0),
    "t0_s": 7.5,
}


@pytest.mark.parametrize(
    ("window_s", "rate_hz", "n"),
    [(1.0, 100.0, 100), (0.25, 100.0, 25), (4.0, 100.0, 400), (0.004, 100.0, 1), (2.0, 7.0, 14)],
)
def test_sensing_samples_per_window_is_max_one_round(
    window_s: float, rate_hz: float, n: int
) -> None:
    channel = Channel(sample_rate_hz=rate_hz)
    assert channel.samples_per_window(window_s) == n
    reading = window_rss(
        channel, *make()[1:], np.random.default_rng(0), **{**WINDOW, "window_s": window_s}
    )
    assert reading.samples_dbm.shape == reading.times_s.shape == reading.x_m.shape == (n,)


@pytest.mark.parametrize("domain", ["spatial", "temporal"])
@pytest.mark.parametrize("generator", ["sos", "none"])
@pytest.mark.parametrize("model", PATHLOSS_MODELS)
@pytest.mark.parametrize("average", ["db", "linear"])
def test_sensing_window_matches_direct_evaluation(
    domain: str, generator: str, model: str, average: str
) -> None:
    channel, field = make(generator, domain, model=model, average=average, seed=3)
    reading = window_rss(channel, field, np.random.default_rng(0), **WINDOW)
    direct = direct_of(
        channel, field, reading.x_m, reading.y_m, reading.times_s, 2.0, WINDOW["source_m"]
    )
    assert np.max(np.abs(reading.samples_dbm - direct)) < TOL_DB
    assert reading.mean_dbm == pytest.approx(average_window(direct, average), abs=TOL_DB)
    # The kernel's mean equals the average of its own samples in the chosen mode.
    assert reading.mean_dbm == pytest.approx(
        average_window(reading.samples_dbm, average), abs=1e-11
    )


@pytest.mark.parametrize("k_factor", [1.0, 10.0])
@pytest.mark.parametrize("domain", ["spatial", "temporal"])
def test_sensing_rician_window_matches_direct_evaluation(k_factor: float, domain: str) -> None:
    channel, field = make("sos", domain, k_factor=k_factor, seed=4)
    reading = window_rss(channel, field, np.random.default_rng(0), **WINDOW)
    direct = direct_of(
        channel, field, reading.x_m, reading.y_m, reading.times_s, 2.0, WINDOW["source_m"]
    )
    assert np.max(np.abs(reading.samples_dbm - direct)) < TOL_DB


@pytest.mark.parametrize("k_factor", [0.0, 2.0])
def test_sensing_iid_window_matches_direct_with_the_same_generator_state(k_factor: float) -> None:
    channel, field = make("iid", "spatial", k_factor=k_factor, seed=5)
    reading = window_rss(channel, field, np.random.default_rng(42), **WINDOW)
    direct = direct_of(
        channel, field, reading.x_m, reading.y_m, reading.times_s, 2.0, WINDOW["source_m"],
        rng=np.random.default_rng(42),
    )  # fmt: skip
    assert np.max(np.abs(reading.samples_dbm - direct)) < TOL_DB


@pytest.mark.parametrize("domain", ["spatial", "temporal"])
@pytest.mark.parametrize("flown_m", [0.0, 0.73, 1.5])
def test_sensing_hover_after_a_short_flight_matches_direct(domain: str, flown_m: float) -> None:
    channel, field = make("sos", domain, seed=6)
    reading = window_rss(channel, field, np.random.default_rng(0), **WINDOW, flown_m=flown_m)
    ux, uy = math.cos(WINDOW["heading_rad"]), math.sin(WINDOW["heading_rad"])
    stop = (WINDOW["start_m"][0] + flown_m * ux, WINDOW["start_m"][1] + flown_m * uy)
    hovering = reading.times_s - WINDOW["t0_s"] >= flown_m / WINDOW["speed_mps"]
    assert hovering.sum() >= 25
    np.testing.assert_allclose(reading.x_m[hovering], stop[0], atol=1e-12)
    np.testing.assert_allclose(reading.y_m[hovering], stop[1], atol=1e-12)
    direct = direct_of(
        channel, field, reading.x_m, reading.y_m, reading.times_s, 2.0, WINDOW["source_m"]
    )
    assert np.max(np.abs(reading.samples_dbm - direct)) < TOL_DB
    hover_spread = np.ptp(reading.samples_dbm[hovering])
    if domain == "spatial":
        assert hover_spread < 1e-10  # a field over the floor: hovering freezes the fade
    else:
        assert hover_spread > 1.0  # Doppler over time: the fade goes on while hovering


def test_sensing_single_sample_window() -> None:
    channel, field = make(seed=7)
    reading = window_rss(channel, field, np.random.default_rng(0), **{**WINDOW, "window_s": 0.004})
    assert reading.samples_dbm.shape == (1,)
    assert reading.times_s[0] == pytest.approx(WINDOW["t0_s"] + 0.004)
    assert reading.mean_dbm == reading.samples_dbm[0]
    direct = direct_of(
        channel, field, reading.x_m, reading.y_m, reading.times_s, 2.0, WINDOW["source_m"]
    )
    assert abs(reading.mean_dbm - direct[0]) < TOL_DB


def test_sensing_two_second_flight_at_two_mps_ends_four_metres_on() -> None:
    channel, field = make(seed=8)
    reading = window_rss(channel, field, np.random.default_rng(0), **{**WINDOW, "window_s": 2.0})
    travelled = np.hypot(
        reading.x_m[-1] - WINDOW["start_m"][0], reading.y_m[-1] - WINDOW["start_m"][1]
    )
    assert travelled == pytest.approx(4.0, abs=1e-12)
    assert reading.times_s[-1] == pytest.approx(WINDOW["t0_s"] + 2.0)
    np.testing.assert_allclose(np.diff(reading.times_s), 0.01, atol=1e-12)


def test_sensing_linear_average_is_the_db_of_the_mean_power() -> None:
    channel_db, field = make(average="db", seed=9)
    channel_lin, _ = make(average="linear", seed=9)
    db = window_rss(channel_db, field, np.random.default_rng(0), **WINDOW)
    lin = window_rss(channel_lin, field, np.random.default_rng(0), **WINDOW)
    np.testing.assert_array_equal(db.samples_dbm, lin.samples_dbm)
    assert lin.mean_dbm == pytest.approx(average_window(lin.samples_dbm, "linear"), abs=TOL_DB)
    assert db.mean_dbm == pytest.approx(np.mean(db.samples_dbm), abs=TOL_DB)
    assert lin.mean_dbm > db.mean_dbm + 1.0  # Jensen: fades pull the dB mean down


def _kernel_args(channel: Channel, field: FadingField) -> tuple[Any, ...]:
    """sense_window's leading arguments: (sensor, table, rng, site, scratch)."""
    return (
        sensor_of(channel, field), field.table, np.random.default_rng(0), no_site(),
        np.empty((4, field.table.shape[1])),
    )  # fmt: skip


@pytest.mark.parametrize("model", PATHLOSS_MODELS)
@pytest.mark.parametrize("linear", [False, True])
def test_sensing_window_mean_does_not_depend_on_keeping_the_samples(
    model: str, linear: bool
) -> None:
    channel, field = make(model=model, seed=10, average="linear" if linear else "db")
    geometry = (-20.0, 14.0, 12.0, -5.0, 7.5, 0.6, -0.8, 2.0, 2.0, 1.0, 100)
    kept = sense_window(*_kernel_args(channel, field), *geometry, np.empty(100), NO_ROTOR_SLOT)
    not_kept = sense_window(*_kernel_args(channel, field), *geometry, np.empty(0), NO_ROTOR_SLOT)
    assert kept == not_kept


@pytest.mark.parametrize("model", ["3gpp-36.814", "max-3gpp-fs"])
def test_sensing_long_leg_folds_products_without_losing_accuracy(model: str) -> None:
    """200 000 samples in one leg, passing within the 1 m clamp of the source."""
    channel, field = make(model=model, seed=11)
    sensor, table, rng, site, scratch = _kernel_args(channel, field)
    re, im, rot_re, rot_im = scratch
    n, step = 200_000, 0.0005
    x0, y0 = -50.0, 0.3
    anchor_phasors(table, x0, y0, re, im)
    step_rotors(table, step, 0.0, rot_re, rot_im)
    out = np.empty(n)
    total, x_end, _ = sense_leg(
        sensor.lines, sensor.p_tx_dbm, sensor.generator, sensor.iid_sigma, rng, site, re, im,
        rot_re, rot_im, 0.0, 0.0, x0, y0, step, 0.0, n, False, out, 0,
    )  # fmt: skip
    assert x_end == pytest.approx(x0 + n * step)
    x = x0 + step * np.arange(1, n + 1)
    direct = direct_of(channel, field, x, np.full(n, y0), np.zeros(n), 0.0, (0.0, 0.0))
    assert total / n == pytest.approx(direct.mean(), abs=TOL_DB)
    # 200 000 rotations without re-anchoring: the samples drift to ~1e-8 dB in fades (see the
    # drift test below); the engine never rotates that far.
    assert np.max(np.abs(out - direct)) < 1e-7


@pytest.mark.parametrize(
    "lines",
    [
        [-10.0, 18.8, 40.0, 10.0],  # crossing, the second line wins below it (3GPP vs FS)
        [40.0, 10.0, -10.0, 18.8],  # crossing, the second line wins above it
        [30.0, 12.0, 35.0, 12.0],  # parallel, the second line always larger
        [35.0, 12.0, 30.0, 12.0],  # parallel, the second line never larger
        [30.0, 12.0, 30.0, 12.0],  # identical lines
    ],
)
@pytest.mark.parametrize("linear", [False, True])
def test_sensing_leg_sum_handles_every_two_line_layout(lines: list[float], linear: bool) -> None:
    """The summed path loss picks, sample by sample, the larger of two lines, as the kernel does."""
    kernel_lines = np.array([*lines, 1.0, 1.0])
    field = FadingField(table=np.zeros((4, 0)), generator="none")
    m = 0
    re, im, rot_re, rot_im = (np.empty(m) for _ in range(4))
    n, step, x0 = 4000, 0.02, -60.0
    rng = np.random.default_rng(0)
    out = np.empty(n)
    total, _, _ = sense_leg(
        kernel_lines, 2.0, field.generator_code, 0.0, rng, no_site(), re, im, rot_re, rot_im,
        0.0, 0.5,
        x0, 0.0, step, 0.0, n, linear, out, 0,
    )  # fmt: skip
    x = x0 + step * np.arange(1, n + 1)
    log_d2 = np.log10(np.maximum(x**2 + 0.25, 1.0))
    a1, b1, a2, b2 = lines
    direct = 2.0 - np.maximum(a1 + b1 * log_d2, a2 + b2 * log_d2)
    np.testing.assert_allclose(out, direct, atol=1e-11)
    if linear:
        assert 10 * math.log10(total / n) == pytest.approx(
            average_window(direct, "linear"), abs=TOL_DB
        )
    else:
        assert total / n == pytest.approx(direct.mean(), abs=TOL_DB)


def test_sensing_power_floor_guards_an_exact_null() -> None:
    # Two equal waves in antiphase with no spatial dependence: h = 0 everywhere.
    amp = 2**-0.5
    table = np.array([[amp, amp], [0.0, 0.0], [0.0, 0.0], [0.0, math.pi]])
    field = FadingField(table=table, generator="sos")
    channel = Channel()
    reading = window_rss(channel, field, np.random.default_rng(0), **WINDOW)
    no_fading = direct_of(
        channel, Fading(generator="none").draw(np.random.default_rng(0)),
        reading.x_m, reading.y_m, reading.times_s, 2.0, WINDOW["source_m"],
    )  # fmt: skip
    floor_db = 10 * math.log10(POWER_FLOOR)
    np.testing.assert_allclose(reading.samples_dbm, no_fading + floor_db, atol=1e-9)
    assert reading.mean_dbm == pytest.approx(np.mean(no_fading) + floor_db, abs=1e-9)


def test_sensing_spatial_field_gives_the_same_fade_at_the_same_spot() -> None:
    channel, field = make("sos", "spatial", seed=12)
    out = window_rss(channel, field, np.random.default_rng(0), **{**WINDOW, "heading_rad": 0.0})
    # Fly back over the same line later: every sample point of the way out is met again.
    back = window_rss(
        channel, field, np.random.default_rng(0),
        **{**WINDOW, "heading_rad": math.pi, "start_m": (out.x_m[-1], out.y_m[-1]), "t0_s": 99.0},
    )  # fmt: skip
    np.testing.assert_allclose(back.samples_dbm[:-1], out.samples_dbm[-2::-1], atol=1e-8)


# --- rss_line: long straight traces, chunked ------------------------------------------------


LINE: dict[str, Any] = {
    "start_m": (-40.0, 3.0),
    "heading_rad": -0.3,
    "speed_mps": 2.5,
    "source_m": (5.0, -2.0),
}


def line(
    channel: Channel, field: FadingField, rng: np.random.Generator, first: int, n: int, **kw: Any
) -> LineTrace:
    return rss_line(channel, field, rng, **{**LINE, **kw}, first_sample=first, n_samples=n)


def concat(traces: list[LineTrace]) -> dict[str, npt.NDArray[np.generic]]:
    names = (
        "sample_index",
        "times_s",
        "x_m",
        "y_m",
        "distance_m",
        "pathloss_db",
        "fading_db",
        "rss_dbm",
    )
    return {k: np.concatenate([getattr(t, k) for t in traces]) for k in names}


@pytest.mark.parametrize(
    ("generator", "domain", "k_factor"),
    [
        ("sos", "spatial", 0.0),
        ("sos", "temporal", 0.0),
        ("sos", "spatial", 5.0),
        ("iid", "spatial", 0.0),
        ("iid", "temporal", 3.0),
        ("none", "spatial", 0.0),
    ],
)
@pytest.mark.parametrize("block", [ANCHOR_BLOCK, 64, 1])
def test_sensing_line_in_chunks_is_bit_identical_to_one_call(
    generator: str, domain: str, k_factor: float, block: int
) -> None:
    channel, field = make(generator, domain, k_factor=k_factor, seed=13)
    n = 5000
    whole = concat([line(channel, field, np.random.default_rng(1), 0, n, block=block)])
    cuts_list = [
        [0, 1, n],
        [0, 1024, 2048, n],  # on block boundaries
        [0, 1000, 1030, 1031, 3100, 4097, n],  # inside blocks, across boundaries, one-sample chunk
        [0, *sorted(np.random.default_rng(2).choice(np.arange(1, n), 25, replace=False)), n],
    ]
    for cuts in cuts_list:
        rng = np.random.default_rng(1)  # iid: chunks in order with the same generator
        chunks = [
            line(channel, field, rng, a, b - a, block=block) for a, b in itertools.pairwise(cuts)
        ]
        got = concat(chunks)
        for key, value in whole.items():
            np.testing.assert_array_equal(got[key], value, err_msg=f"{key}, cuts {cuts}")


@pytest.mark.parametrize(
    ("generator", "domain", "k_factor"),
    [
        ("sos", "spatial", 0.0),
        ("sos", "temporal", 0.0),
        ("sos", "spatial", 2.0),
        ("iid", "spatial", 0.0),
        ("iid", "temporal", 2.0),
        ("none", "temporal", 0.0),
    ],
)
def test_sensing_line_matches_direct_evaluation(
    generator: str, domain: str, k_factor: float
) -> None:
    channel, field = make(generator, domain, k_factor=k_factor, seed=14)
    tr = line(channel, field, np.random.default_rng(5), 3000, 4000, t0_s=12.0)
    assert tr.sample_index[0] == 3000
    np.testing.assert_allclose(tr.times_s, 12.0 + np.arange(3000, 7000) / 100.0, rtol=1e-15)
    direct = direct_of(
        channel, field, tr.x_m, tr.y_m, tr.times_s, LINE["speed_mps"], LINE["source_m"],
        rng=np.random.default_rng(5),  # iid: the kernel draws in the order gain() does
    )  # fmt: skip
    assert np.max(np.abs(tr.rss_dbm - direct)) < TOL_DB
    np.testing.assert_allclose(tr.pathloss_db, channel.pathloss.loss_db(tr.distance_m), atol=1e-12)
    np.testing.assert_allclose(tr.rss_dbm, channel.p_tx_dbm - tr.pathloss_db + tr.fading_db, atol=0)


def test_sensing_line_samples_are_the_window_samples() -> None:
    """A window from t0 with n samples at t0 + i·T/n is samples 1 … n of a line at f = n/T."""
    channel, field = make("sos", "temporal", seed=15)
    reading = window_rss(channel, field, np.random.default_rng(0), **WINDOW)
    start = WINDOW["start_m"]
    tr = rss_line(
        channel, field, np.random.default_rng(0), start_m=start, heading_rad=WINDOW["heading_rad"],
        speed_mps=WINDOW["speed_mps"], source_m=WINDOW["source_m"], t0_s=WINDOW["t0_s"],
        first_sample=1, n_samples=100,
    )  # fmt: skip
    np.testing.assert_allclose(tr.times_s, reading.times_s, atol=1e-12)
    np.testing.assert_allclose(tr.x_m, reading.x_m, atol=1e-12)
    assert np.max(np.abs(tr.rss_dbm - reading.samples_dbm)) < TOL_DB


@pytest.mark.parametrize("domain", ["spatial", "temporal"])
def test_sensing_line_over_ten_million_samples_stays_on_direct_evaluation(domain: str) -> None:
    """10^7 samples through the re-anchored kernel, 2 × 10^4 of them checked directly.

    The line is 100 m long (1 m/s, f_rss = 100 kHz) so that the sample coordinates themselves
    are exact to ~1e-14 m; on a 100 km line a double locates a point only to ~1e-11 m, which
    moves the phase by ~1e-9 rad, and no evaluation, direct or not, is then good to 1e-9 dB
    in a deep fade.
    """
    channel, field = make("sos", domain, sample_rate_hz=1e5, seed=16)
    n, chunk = 10**7, 10**6
    checked = np.sort(np.random.default_rng(3).choice(n, 20_000, replace=False))
    got, xs, ys, ts = [], [], [], []
    for first in range(0, n, chunk):
        tr = rss_line(
            channel, field, np.random.default_rng(0), start_m=(3.0, -2.0), heading_rad=0.3,
            speed_mps=1.0, source_m=(0.0, 0.0), first_sample=first, n_samples=chunk,
        )  # fmt: skip
        k = checked[(checked >= first) & (checked < first + chunk)] - first
        got.append(tr.fading_db[k])
        xs.append(tr.x_m[k])
        ys.append(tr.y_m[k])
        ts.append(tr.times_s[k])
    assert tr.x_m[-1] == pytest.approx(3.0 + (n - 1) / 1e5 * math.cos(0.3), abs=1e-9)
    x, y, t = np.concatenate(xs), np.concatenate(ys), np.concatenate(ts)
    h = field.gain(t, np.zeros_like(t)) if domain == "temporal" else field.gain(x, y)
    direct_db = 10 * np.log10(np.abs(h) ** 2)
    assert direct_db.min() < -30.0  # deep fades are among the checked samples
    assert np.max(np.abs(np.concatenate(got) - direct_db)) < TOL_DB  # measured: 3e-10


@nb.njit(cache=False)
def _rotate_many(
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
    rot_re: npt.NDArray[np.float64],
    rot_im: npt.NDArray[np.float64],
    n: int,
) -> float:
    power = 0.0
    for _ in range(n):
        power = rotate_and_power(re, im, rot_re, rot_im)
    return power


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sensing_incremental_drift_over_ten_million_steps(seed: int) -> None:
    """10^7 rotations without re-anchoring, against direct evaluation at the end point.

    The phasors stay within 1e-10 of direct evaluation (each rotor carries a ~1e-16 rounding
    that compounds over the steps), but |h|² = |Σ phasors|² can drift by ~1e-9 and, in a fade,
    its dB by more. This is why the kernels never rotate far: ``sense_window`` anchors every
    epoch (≤ a few hundred steps) and ``sense_line`` every ``ANCHOR_BLOCK`` = 1024 samples,
    where the drift is ~1e-13.
    """
    field = Fading().draw(np.random.default_rng(seed))
    m = field.table.shape[1]
    re, im, rot_re, rot_im, re_end, im_end = (np.empty(m) for _ in range(6))
    n, step = 10**7, 1e-5  # a 100 m line, so the direct end point is itself exact to ~1e-12
    ux, uy = math.cos(0.3), math.sin(0.3)
    anchor_phasors(field.table, 3.0, -2.0, re, im)
    step_rotors(field.table, step * ux, step * uy, rot_re, rot_im)
    power = _rotate_many(re, im, rot_re, rot_im, n)
    anchor_phasors(field.table, 3.0 + n * step * ux, -2.0 + n * step * uy, re_end, im_end)
    phasor_drift = float(np.max(np.hypot(re - re_end, im - im_end)))
    assert phasor_drift < 1e-9  # measured: 9e-11 for seeds 0–2
    assert abs(power - phasor_power(re_end, im_end)) < 1e-8  # measured: 1e-11 … 1.5e-9
    # Re-anchored after ANCHOR_BLOCK steps instead, the drift is four orders smaller.
    anchor_phasors(field.table, 3.0, -2.0, re, im)
    _rotate_many(re, im, rot_re, rot_im, ANCHOR_BLOCK)
    anchor_phasors(
        field.table, 3.0 + ANCHOR_BLOCK * step * ux, -2.0 + ANCHOR_BLOCK * step * uy, re_end, im_end
    )
    assert float(np.max(np.hypot(re - re_end, im - im_end))) < 1e-13


# --- bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("override", "name"),
    [
        ({"speed_mps": -1.0}, "speed_mps"),
        ({"speed_mps": 0.0}, "speed_mps"),
        ({"speed_mps": math.nan}, "speed_mps"),
        ({"heading_rad": math.nan}, "heading_rad"),
        ({"window_s": 0.0}, "window_s"),
        ({"window_s": math.nan}, "window_s"),
        ({"t0_s": math.nan}, "t0_s"),
        ({"start_m": (math.nan, 0.0)}, "start_m"),
        ({"source_m": (0.0, math.inf)}, "source_m"),
        ({"flown_m": -0.5}, "flown_m"),
        ({"flown_m": math.nan}, "flown_m"),
    ],
)
def test_sensing_window_rejects_bad_input_naming_it(override: dict[str, Any], name: str) -> None:
    channel, field = make()
    with pytest.raises(ConfigError, match=name):
        window_rss(channel, field, np.random.default_rng(0), **{**WINDOW, **override})


@pytest.mark.parametrize(
    ("override", "name"),
    [
        ({"speed_mps": -2.0}, "speed_mps"),
        ({"speed_mps": math.nan}, "speed_mps"),
        ({"heading_rad": math.inf}, "heading_rad"),
        ({"t0_s": math.nan}, "t0_s"),
        ({"start_m": (0.0, math.nan)}, "start_m"),
        ({"source_m": (math.nan, 0.0)}, "source_m"),
        ({"n_samples": -1}, "n_samples"),
        ({"n_samples": 2.5}, "n_samples"),
        ({"n_samples": True}, "n_samples"),
        ({"first_sample": -3}, "first_sample"),
        ({"block": 0}, "block"),
    ],
)
def test_sensing_line_rejects_bad_input_naming_it(override: dict[str, Any], name: str) -> None:
    channel, field = make()
    kw = {**LINE, "n_samples": 10, **override}
    with pytest.raises(ConfigError, match=name):
        rss_line(channel, field, np.random.default_rng(0), **kw)


def test_sensing_line_of_zero_samples_and_zero_speed() -> None:
    channel, field = make()
    empty = rss_line(channel, field, np.random.default_rng(0), **LINE, n_samples=0)
    assert empty.rss_dbm.shape == (0,)
    hover = rss_line(
        channel, field, np.random.default_rng(0), **{**LINE, "speed_mps": 0.0}, n_samples=50
    )
    assert np.ptp(hover.rss_dbm) == 0.0  # spatial field, not moving: one fade


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"sample_rate_hz": 0.0}, "sample_rate_hz"),
        ({"sample_rate_hz": -100.0}, "sample_rate_hz"),
        ({"sample_rate_hz": math.nan}, "sample_rate_hz"),
        ({"p_tx_dbm": math.nan}, "p_tx_dbm"),
        ({"average": "median"}, "average"),
        ({"fading": Fading(carrier_hz=5.8e9)}, "carrier"),
    ],
)
def test_sensing_channel_rejects_bad_parameters_naming_them(
    kwargs: dict[str, object], name: str
) -> None:
    with pytest.raises(ConfigError, match=name):
        Channel(**kwargs)  # type: ignore[arg-type]


def test_sensing_average_window_rejects_empty_and_unknown_modes() -> None:
    with pytest.raises(ConfigError, match="empty"):
        average_window([])
    with pytest.raises(ConfigError, match="average"):
        average_window([1.0], "rms")
    assert average_window([-60.0, -80.0], "linear") == pytest.approx(
        10 * math.log10((1e-6 + 1e-8) / 2)
    )


def test_samples_per_window_rounds_halves_up() -> None:
    from rfseek.radio import Channel

    assert Channel(sample_rate_hz=10.0).samples_per_window(0.25) == 3  # 2.5 → 3, not 2
    assert Channel(sample_rate_hz=10.0).samples_per_window(0.01) == 1  # at least one
    assert Channel().samples_per_window(1.5) == 150


@pytest.mark.parametrize("domain", ["spatial", "temporal"])
def test_sense_window_rotor_cache_is_bit_identical_to_fresh_rotors(domain: str) -> None:
    """Windows through one episode's rotor cache (every heading, moving and hovering, in a
    random order, each heading several times) give the samples and averages of windows that
    compute their rotors afresh, bit for bit; the cache fills one slot per step used."""
    from rfseek.world.geometry import HEADING_UX, HEADING_UY, N_HEADINGS

    channel = Channel()
    field = Fading(domain=domain).draw(np.random.default_rng(3))
    sensor = sensor_of(channel, field)
    cached = rotor_scratch(field.table.shape[1], N_HEADINGS)
    fresh = np.empty((4, field.table.shape[1]))
    order = np.random.default_rng(4).integers(0, N_HEADINGS, 40)
    n, speed, window = 100, 1.0, 1.0
    for e, heading in enumerate(order):
        ux, uy = HEADING_UX[heading], HEADING_UY[heading]
        flown = 0.37 if e % 5 == 0 else speed * window  # some windows end hovering
        x0, y0, t0 = 10.0 + 0.3 * e, 20.0 - 0.2 * e, float(e)
        out_c, out_f = np.empty(n), np.empty(n)
        args = (17.0, 9.0, x0, y0, t0, ux, uy, flown, speed, window, n)
        rng_c, rng_f = np.random.default_rng(e), np.random.default_rng(e)
        got = sense_window(sensor, field.table, rng_c, None, cached, *args, out_c, int(heading))
        want = sense_window(sensor, field.table, rng_f, None, fresh, *args, out_f, NO_ROTOR_SLOT)
        assert got == want
        np.testing.assert_array_equal(out_c.view(np.int64), out_f.view(np.int64))
    slots = cached[4::2, 0]
    filled = ~np.isnan(slots)
    if domain == "temporal":
        assert filled.tolist() == [False] * N_HEADINGS + [True]
    else:
        assert filled[:N_HEADINGS].tolist() == [h in set(order) for h in range(N_HEADINGS)]
        assert filled[N_HEADINGS]  # the hover rotors
