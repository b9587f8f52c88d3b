"""Radio-channel throughput: fading samples and RSS samples per second, on one core.

Run: ``python -m pytest benchmarks/test_bench_radio.py --benchmark-only -p no:xdist``.
The numbers land in ``extra_info`` (per second, from the fastest round); they are measurements,
not assertions. Numba kernels run single-threaded, so every figure here is for one core.
Target of issue 2: ≥ 3·10^7 complex fading samples/s per core at N = 32.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt
import pytest

from rfseek.radio import Channel, Fading, PathLoss
from rfseek.radio.fading import anchor_phasors, rotate_and_power, step_rotors
from rfseek.radio.sensing import NO_ROTOR_SLOT, Sensor, rss_line, sense_window, sensor_of

N_REALISATIONS = 64
N_STEPS = 100_000
STEP_M = 0.01  # 1 m/s at 100 Hz


@nb.njit(cache=False, nogil=True)
def fading_batch(
    tables: npt.NDArray[np.float64],  # (E, 4, M) one realisation per episode
    n_steps: int,
    step_m: float,
    re: npt.NDArray[np.float64],
    im: npt.NDArray[np.float64],
    rot_re: npt.NDArray[np.float64],
    rot_im: npt.NDArray[np.float64],
) -> float:
    """Each episode: anchor, then n_steps rotations (the engine's incremental kernel)."""
    acc = 0.0
    for e in range(tables.shape[0]):
        table = tables[e]
        anchor_phasors(table, 1.0 + e, 2.0, re, im)
        step_rotors(table, step_m * 0.6, step_m * 0.8, rot_re, rot_im)
        for _ in range(n_steps):
            acc += rotate_and_power(re, im, rot_re, rot_im)
    return acc


@nb.njit(cache=False, nogil=True)
def windows_batch(
    sensor: Sensor,
    table: npt.NDArray[np.float64],
    rng: np.random.Generator,
    scratch: npt.NDArray[np.float64],
    n_windows: int,
    n: int,
) -> float:
    """Consecutive 1 s epochs at 1 m/s, changing heading by 45° each time, as an episode does
    (the paper's channel: no site)."""
    out = np.empty(0)
    x, y, acc = 2.0, 2.0, 0.0
    for w in range(n_windows):
        heading = (w % 8) * math.pi / 4.0
        ux, uy = math.cos(heading), math.sin(heading)
        acc += sense_window(
            sensor, table, rng, None, scratch, 117.75, 72.75, x, y, float(w), ux, uy, 1.0, 1.0,
            1.0, n, out, NO_ROTOR_SLOT,
        )  # fmt: skip
        x += ux
        y += uy
    return acc


def _buffers(m: int) -> tuple[npt.NDArray[np.float64], ...]:
    return tuple(np.empty(m) for _ in range(4))


def test_bench_fading_incremental_kernel(benchmark: Any) -> None:
    fading = Fading(n_sinusoids=32)
    seeds = np.random.SeedSequence(0).spawn(N_REALISATIONS)
    tables = np.stack([fading.draw(np.random.default_rng(s)).table for s in seeds])
    bufs = _buffers(tables.shape[2])
    fading_batch(tables[:1], 10, STEP_M, *bufs)  # compile outside the timing
    mean_power = benchmark.pedantic(
        fading_batch, args=(tables, N_STEPS, STEP_M, *bufs), rounds=10, warmup_rounds=1
    )
    samples = N_REALISATIONS * N_STEPS
    assert mean_power / samples == pytest.approx(1.0, abs=0.1)  # it computed real fading
    benchmark.extra_info.update(
        n_sinusoids=32,
        realisations=N_REALISATIONS,
        samples_per_realisation=N_STEPS,
        fading_samples_per_s=samples / benchmark.stats.stats.min,
        target_per_s=3e7,
    )


@pytest.mark.parametrize("average", ["db", "linear"])
@pytest.mark.parametrize("model", ["3gpp-36.814", "max-3gpp-fs"])
def test_bench_sense_window_end_to_end(benchmark: Any, average: str, model: str) -> None:
    channel = Channel(pathloss=PathLoss(model), sample_rate_hz=100.0, average=average)
    n = channel.samples_per_window(1.0)  # T_S = 1 s at f_rss = 100 Hz: 100 samples
    rng = np.random.default_rng(0)
    field = channel.fading.draw(rng)
    args: tuple[Any, ...] = (
        sensor_of(channel, field), field.table, rng, np.empty((4, field.table.shape[1])),
    )  # fmt: skip
    n_windows = 20_000
    windows_batch(*args, 10, n)
    benchmark.pedantic(windows_batch, args=(*args, n_windows, n), rounds=10, warmup_rounds=1)
    benchmark.extra_info.update(
        window_s=1.0,
        sample_rate_hz=100.0,
        average=average,
        pathloss=model,
        rss_samples_per_s=n_windows * n / benchmark.stats.stats.min,
        epochs_per_s=n_windows / benchmark.stats.stats.min,
    )


def test_bench_rss_line(benchmark: Any) -> None:
    channel = Channel(sample_rate_hz=100.0)
    rng = np.random.default_rng(0)
    field = channel.fading.draw(rng)
    n = 2_000_000
    kw: dict[str, Any] = {
        "start_m": (0.0, 0.0),
        "heading_rad": 0.3,
        "speed_mps": 1.0,
        "source_m": (50.0, 9.0),
    }
    rss_line(channel, field, rng, n_samples=10, **kw)
    benchmark.pedantic(
        rss_line, args=(channel, field, rng), kwargs={**kw, "n_samples": n}, rounds=10
    )
    benchmark.extra_info.update(rss_samples_per_s=n / benchmark.stats.stats.min)
