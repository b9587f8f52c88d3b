"""What the UAV's radio measures: RSS samples along a flown path, and their window average.

RSS [dBm] = P_tx − PL(d) + 10·log10|h|² (docs/model.md §2), sampled at f_rss. One decision epoch
(docs/model.md §3) takes n = max(1, round(T_S·f_rss)) samples at t0 + i·T_S/n, i = 1..n, along the
flown segment, and reports their mean in dB (default) or the dB of their mean linear power.

The channel record is in ``rfseek.radio.channel`` and the compiled kernels in
``rfseek.radio.sensing_kernels``; this module holds the Python wrappers and re-exports both.
``sense_leg`` is the compiled kernel shared by the engine, the Gymnasium env and the trace
command; ``rss_direct`` evaluates the same quantity by direct summation, as the reference.
``rss_line`` (kernel ``sense_line``) samples a long straight constant-speed line at
t_j = t0 + j/f_rss, re-anchoring the phasors every ``ANCHOR_BLOCK`` samples so that a trace cut
into chunks equals the trace taken at once, bit for bit.

Accuracy: the phasors are rotated, not re-evaluated, between anchors; each rotation adds a
~1e-16 relative rounding, so after 10^7 steps |h|² has drifted by ~1e-9 (tests/radio). The
kernels therefore never rotate far: ``sense_window`` anchors every epoch, ``sense_line`` every
1024 samples, and both then agree with ``rss_direct`` to < 1e-9 dB. At large effective
coordinates (a temporal field late in a long episode, x = v·t of many km) a double fixes the
phase only to ~|k·x|·1e-16 rad, so there any two evaluations, direct ones included, differ by
more than 1e-9 dB inside deep fades.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rfseek.errors import ConfigError, check_choice, check_finite, check_nonnegative, check_positive

from .channel import AVERAGING, Channel
from .fading import FadingField
from .sensing_kernels import (
    ANCHOR_BLOCK,
    DB_PER_NEPER_POWER,
    FACTOR_MAX,
    FACTOR_MIN,
    NO_ROTOR_SLOT,
    POWER_FLOOR,
    PRODUCT_MAX,
    PRODUCT_MIN,
    Sensor,
    iid_power,
    rotor_scratch,
    sense_leg,
    sense_line,
    sense_window,
)
from .site import Site, no_site

__all__ = [
    "ANCHOR_BLOCK",
    "AVERAGING",
    "DB_PER_NEPER_POWER",
    "FACTOR_MAX",
    "FACTOR_MIN",
    "NO_ROTOR_SLOT",
    "POWER_FLOOR",
    "PRODUCT_MAX",
    "PRODUCT_MIN",
    "Channel",
    "LineTrace",
    "Sensor",
    "WindowReading",
    "average_window",
    "iid_power",
    "rotor_scratch",
    "rss_direct",
    "rss_line",
    "sense_leg",
    "sense_line",
    "sense_window",
    "sensor_of",
    "window_rss",
]


def sensor_of(channel: Channel, fading_field: FadingField) -> Sensor:
    """The kernels' sensing record of ``channel`` with one drawn fading field."""
    return Sensor(
        channel.pathloss.lines, float(channel.p_tx_dbm), fading_field.generator_code,
        fading_field.iid_sigma, fading_field.temporal, channel.average == "linear",
    )  # fmt: skip


@dataclass(frozen=True)
class WindowReading:
    """One epoch's measurement: the window average and the samples behind it.

    Attributes:
        mean_dbm: the window-averaged RSS P̄ [dBm].
        samples_dbm: (n,) the RSS samples [dBm].
        times_s: (n,) sample times [s].
        x_m, y_m: (n,) sample positions [m].
    """

    mean_dbm: float
    samples_dbm: npt.NDArray[np.float64]
    times_s: npt.NDArray[np.float64]
    x_m: npt.NDArray[np.float64]
    y_m: npt.NDArray[np.float64]


def window_rss(
    channel: Channel,
    fading_field: FadingField,
    rng: np.random.Generator,
    *,
    start_m: tuple[float, float],
    heading_rad: float,
    speed_mps: float,
    window_s: float,
    source_m: tuple[float, float],
    t0_s: float = 0.0,
    flown_m: float | None = None,
    site: Site | None = None,
) -> WindowReading:
    """Fly one epoch from ``start_m`` along ``heading_rad`` and return its window reading.

    ``flown_m`` (default speed·window) shortens the flight: the UAV then hovers at the stop
    point for the rest of the window. ``site`` adds the site-specific terms (none by
    default); the channel's receiver sensitivity, if any, applies with or without them (lost
    samples are NaN in ``samples_dbm``). This calls the engine's compiled kernel.
    """
    check_positive("speed_mps", speed_mps, "m/s")
    check_finite("heading_rad", heading_rad, "rad")
    check_finite("t0_s", t0_s, "s")
    for name, (px, py) in (("start_m", start_m), ("source_m", source_m)):
        check_finite(f"{name}[0]", px, "m")
        check_finite(f"{name}[1]", py, "m")
    n = channel.samples_per_window(window_s)
    length = speed_mps * window_s if flown_m is None else check_finite("flown_m", flown_m, "m")
    if length < 0.0:
        raise ConfigError(f"flown_m must be >= 0 [m], got {flown_m!r}")
    length = min(length, speed_mps * window_s)
    ux, uy = math.cos(heading_rad), math.sin(heading_rad)
    scratch = np.empty((4, fading_field.table.shape[1]))
    out = np.empty(n)
    floor = channel.sensitivity_dbm
    if site is not None and site.active:
        site = site._replace(sensitivity_dbm=-math.inf if floor is None else float(floor))
    else:
        site = None if floor is None else no_site(floor)
    mean = sense_window(
        sensor_of(channel, fading_field), fading_field.table, rng, site, scratch,
        float(source_m[0]), float(source_m[1]),
        float(start_m[0]), float(start_m[1]), t0_s, ux, uy, length, speed_mps, window_s, n, out,
        NO_ROTOR_SLOT,
    )  # fmt: skip
    elapsed = window_s * np.arange(1, n + 1) / n  # (n,) [s] since t0
    along = np.minimum(speed_mps * elapsed, length)
    return WindowReading(
        mean_dbm=float(mean),
        samples_dbm=out,
        times_s=t0_s + elapsed,
        x_m=start_m[0] + along * ux,
        y_m=start_m[1] + along * uy,
    )


def rss_direct(
    channel: Channel,
    fading_field: FadingField,
    *,
    x_m: npt.ArrayLike,
    y_m: npt.ArrayLike,
    times_s: npt.ArrayLike,
    speed_mps: float,
    source_m: tuple[float, float],
    rng: np.random.Generator | None = None,
) -> npt.NDArray[np.float64]:
    """RSS [dBm] at points (x, y) [m] and times [s], by direct summation (the reference).

    ``temporal`` fields are evaluated at the effective point (speed·t, 0).
    """
    x = np.asarray(x_m, dtype=np.float64)
    y = np.asarray(y_m, dtype=np.float64)
    t = np.asarray(times_s, dtype=np.float64)
    if fading_field.temporal:
        h = fading_field.gain(speed_mps * t, np.zeros_like(t), rng=rng)
    else:
        h = fading_field.gain(x, y, rng=rng)
    d = np.hypot(x - source_m[0], y - source_m[1])
    power = np.maximum(np.abs(h) ** 2, POWER_FLOOR)
    return np.asarray(
        channel.p_tx_dbm - channel.pathloss.loss_db(d) + 10.0 * np.log10(power),
        dtype=np.float64,
    )


def average_window(samples_dbm: npt.ArrayLike, average: str = "db") -> float:
    """Window average of RSS samples [dBm]: mean of dB, or dB of the mean linear power."""
    s = np.asarray(samples_dbm, dtype=np.float64)
    check_choice("average", average, AVERAGING)
    if s.size == 0:
        raise ConfigError("cannot average an empty window")
    if average == "db":
        return float(s.mean())
    return float(10.0 * np.log10(np.mean(10.0 ** (s / 10.0))))


@dataclass(frozen=True)
class LineTrace:
    """RSS samples along a straight constant-speed line (see ``rss_line``).

    Attributes:
        sample_index: (n,) absolute sample indices j.
        times_s: (n,) t_j = t0 + j/f_rss [s].
        x_m, y_m: (n,) sample positions [m].
        distance_m: (n,) distance to the source [m] (before the path loss clamps it).
        pathloss_db: (n,) PL(d) [dB].
        fading_db: (n,) 10·log10|h|² [dB].
        rss_dbm: (n,) P_tx − PL + fading [dBm].
    """

    sample_index: npt.NDArray[np.int64]
    times_s: npt.NDArray[np.float64]
    x_m: npt.NDArray[np.float64]
    y_m: npt.NDArray[np.float64]
    distance_m: npt.NDArray[np.float64]
    pathloss_db: npt.NDArray[np.float64]
    fading_db: npt.NDArray[np.float64]
    rss_dbm: npt.NDArray[np.float64]


def rss_line(
    channel: Channel,
    fading_field: FadingField,
    rng: np.random.Generator,
    *,
    start_m: tuple[float, float],
    heading_rad: float,
    speed_mps: float,
    source_m: tuple[float, float],
    n_samples: int,
    first_sample: int = 0,
    t0_s: float = 0.0,
    block: int = ANCHOR_BLOCK,
) -> LineTrace:
    """RSS along a straight line flown at constant speed: samples j = first … first + n − 1.

    Sample j is taken at t_j = t0 + j/f_rss, at start + v·(j/f_rss)·(cos, sin)(heading); sample
    0 is at ``start_m`` at ``t0_s``. Long traces can be cut into chunks (``first_sample``,
    ``n_samples``): the concatenated chunks equal one call bit for bit, because the compiled
    kernel ``sense_line`` re-anchors the phasors by direct evaluation at every multiple of
    ``block`` and otherwise rotates them (the engine's incremental evaluation). For ``iid``,
    take chunks in order with the same ``rng``.
    """
    check_nonnegative("speed_mps", speed_mps, "m/s")
    check_finite("heading_rad", heading_rad, "rad")
    check_finite("t0_s", t0_s, "s")
    for name, (px, py) in (("start_m", start_m), ("source_m", source_m)):
        check_finite(f"{name}[0]", px, "m")
        check_finite(f"{name}[1]", py, "m")
    for name, value, low in (("n_samples", n_samples, 0), ("first_sample", first_sample, 0),
                             ("block", block, 1)):  # fmt: skip
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
            raise ConfigError(f"{name} must be an integer >= {low}, got {value!r}")
    n, first = int(n_samples), int(first_sample)
    ux, uy = math.cos(heading_rad), math.sin(heading_rad)
    x0, y0 = float(start_m[0]), float(start_m[1])
    sx, sy = float(source_m[0]), float(source_m[1])
    scratch = np.empty((4, fading_field.table.shape[1]))
    pathloss_db, fading_db = np.empty(n), np.empty(n)
    sense_line(
        sensor_of(channel, fading_field), fading_field.table, rng, scratch, sx, sy,
        x0, y0, ux, uy, float(speed_mps), float(t0_s), channel.sample_rate_hz, first,
        int(block), pathloss_db, fading_db,
    )  # fmt: skip
    index = np.arange(first, first + n, dtype=np.int64)
    tau = index / channel.sample_rate_hz
    along = speed_mps * tau
    x = x0 + along * ux
    y = y0 + along * uy
    return LineTrace(
        sample_index=index,
        times_s=t0_s + tau,
        x_m=x,
        y_m=y,
        distance_m=np.hypot(x - sx, y - sy),
        pathloss_db=pathloss_db,
        fading_db=fading_db,
        rss_dbm=channel.p_tx_dbm - pathloss_db + fading_db,
    )
