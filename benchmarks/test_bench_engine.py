"""End-to-end engine benchmarks on the paper preset (v = 1 m/s, T_S = 1 s, N = 32, 100 Hz).

Run: ``make bench`` (or ``python -m pytest benchmarks/test_bench_engine.py --benchmark-only
-p no:xdist``). Numbers land in ``extra_info``; they are measurements, not assertions,
except the memory and first-call bounds of issue 4, checked here rather than in unit tests.
Issue 15's targets are recorded beside each figure with the figure before the work (README,
Performance): ``test_bench_engine_issue15_targets``, ``test_bench_engine_roofline`` and
``test_bench_engine_paper_reproduction_short``.
"""

from __future__ import annotations

import math
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest

from rfseek.agents import make_agent
from rfseek.engine import EpisodeSpec, default_workers, run_batch
from rfseek.engine.bench import measure
from rfseek.world import builtin_map

ISSUE_PYTHON_REFERENCE_PER_S = 1e5  # the issue's plain-Python figure [samples/s]
# Issue 15 (item 1) and the figures before it, idle 2-core reference VM, 2026-12-15.
TARGET_ONE_CORE_PER_S = 6e7
TARGET_TWO_CORE_SPEEDUP = 1.9
TARGET_PAPER_WALL_S = 90.0
BEFORE_ONE_CORE_PER_S = 3.25e7  # rfseek bench --episodes 400: 3.2–3.3e7
BEFORE_TWO_CORES_PER_S = 6.0e7  # 5.9–6.1e7 (1.91×)
BEFORE_PAPER_WALL_S = 224.0  # rfseek reproduce --preset paper: 3 min 44 s
BEFORE_CYCLES_PER_SAMPLE = 112.0  # 32 ns per sample in the engine at the calibrated 3.5 GHz
SPEC = EpisodeSpec(plan=builtin_map("office-120x75"), agent=make_agent("q-varying"))


@pytest.fixture(scope="module", autouse=True)
def _compiled() -> None:
    run_batch(SPEC, 2, seed=0, workers=1)


@pytest.mark.parametrize("workers", sorted({1, default_workers()}))
def test_bench_engine_paper_preset(benchmark, workers: int) -> None:  # type: ignore[no-untyped-def]
    episodes = 96 * workers  # enough that the last, longest episode does not dominate
    result = benchmark.pedantic(
        run_batch, args=(SPEC, episodes, 1), kwargs={"workers": workers}, rounds=3
    )
    samples = int(result.epochs.sum()) * SPEC.n_samples
    wall = benchmark.stats.stats.mean
    benchmark.extra_info.update(
        workers=workers,
        rss_samples=samples,
        rss_samples_per_s=samples / wall,
        epochs_per_s=int(result.epochs.sum()) / wall,
        episodes_per_s=episodes / wall,
    )


def _python_reference_samples_per_s(n_samples: int = 20_000) -> float:
    """A plain Python loop doing the same work per sample: 32 sinusoids, path loss, dB."""
    rng = np.random.default_rng(0)
    table = SPEC.channel.fading.draw(rng).table.tolist()
    amp, kx, ky, ph = table
    x, y, sx, sy, step = 2.0, 2.0, 117.75, 72.75, 0.01
    acc = 0.0
    t0 = time.perf_counter()
    for _ in range(n_samples):
        x += step
        re = im = 0.0
        for m in range(32):
            th = kx[m] * x + ky[m] * y + ph[m]
            re += amp[m] * math.cos(th)
            im += amp[m] * math.sin(th)
        d2 = max((x - sx) ** 2 + (y - sy) ** 2, 1.0)
        acc += -(15.3 + 18.8 * math.log10(d2)) + 10.0 * math.log10(re * re + im * im)
    return n_samples / (time.perf_counter() - t0)


def test_bench_engine_against_plain_python(benchmark) -> None:  # type: ignore[no-untyped-def]
    python_rate = _python_reference_samples_per_s()
    result = benchmark.pedantic(run_batch, args=(SPEC, 24, 2), kwargs={"workers": 1}, rounds=3)
    rate = int(result.epochs.sum()) * SPEC.n_samples / benchmark.stats.stats.mean
    benchmark.extra_info.update(
        python_samples_per_s=python_rate, engine_samples_per_s=rate, ratio=rate / python_rate
    )
    # Issue 4: "a plain Python loop written by hand does about 1e5 per second: the engine must
    # be at least 200x that". This loop is tighter than that (about 2e5/s here), so the
    # measured ratio is recorded above and reported as it is; the bound checks the issue's.
    assert rate > 200 * ISSUE_PYTHON_REFERENCE_PER_S


def test_bench_engine_memory_of_ten_thousand_episodes(benchmark) -> None:  # type: ignore[no-untyped-def]
    import dataclasses

    short = dataclasses.replace(SPEC, t_max_s=30.0)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    benchmark.pedantic(run_batch, args=(short, 10_000, 3), rounds=1)
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    benchmark.extra_info.update(peak_rss_mib=peak_mib, before_mib=before / 1024)
    assert peak_mib < 1024


def test_bench_engine_first_call_compiles_under_15_s(benchmark) -> None:  # type: ignore[no-untyped-def]
    code = (
        "import time; t = time.perf_counter();"
        "from rfseek.agents import make_agent; from rfseek.engine import EpisodeSpec, run_batch;"
        "from rfseek.world import builtin_map;"
        "run_batch(EpisodeSpec(plan=builtin_map('toy'), agent=make_agent('q-varying'),"
        " t_max_s=5.0), 1, 0, workers=1); print(time.perf_counter() - t)"
    )

    def first_call() -> float:
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            out = subprocess.run(
                [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
            )
            return float(out.stdout.strip().splitlines()[-1])

    cold = benchmark.pedantic(first_call, rounds=1)
    benchmark.extra_info.update(first_call_s=cold)
    assert cold < 15.0


def test_bench_engine_issue15_targets(benchmark) -> None:  # type: ignore[no-untyped-def]
    """One core and all cores on the same batch size per worker, the ratio, and the targets."""
    per_worker = 200
    one = measure(SPEC, per_worker, 1)
    workers = default_workers()
    result = benchmark.pedantic(
        measure, args=(SPEC, per_worker * workers, workers), rounds=1, iterations=1
    )
    benchmark.extra_info.update(
        one_core_samples_per_s=one.samples_per_s,
        one_core_before=BEFORE_ONE_CORE_PER_S,
        one_core_target=TARGET_ONE_CORE_PER_S,
        one_core_met=one.samples_per_s >= TARGET_ONE_CORE_PER_S,
        workers=workers,
        all_cores_samples_per_s=result.samples_per_s,
        all_cores_before=BEFORE_TWO_CORES_PER_S,
        speedup=result.samples_per_s / one.samples_per_s,
        speedup_target=TARGET_TWO_CORE_SPEEDUP,
        speedup_met=result.samples_per_s / one.samples_per_s >= TARGET_TWO_CORE_SPEEDUP,
    )


def test_bench_engine_roofline(benchmark) -> None:  # type: ignore[no-untyped-def]
    """Cycles per RSS sample of the paper's sensor against its arithmetic bounds (README)."""
    sys.path.insert(0, os.path.dirname(__file__))
    import _roofline as roof

    hz, fma_per_cycle = roof.calibrate()
    window_ns, anchor_ns = benchmark.pedantic(roof.sensor_ns_per_sample, rounds=1, iterations=1)
    run_batch(SPEC, 2, seed=0, workers=1)
    t0 = time.thread_time()
    result = run_batch(SPEC, 40, seed=5, workers=1)
    engine_ns = (time.thread_time() - t0) / (int(result.epochs.sum()) * SPEC.n_samples) * 1e9
    benchmark.extra_info.update(
        clock_ghz=hz / 1e9,
        zmm_fma_per_cycle=fma_per_cycle,
        flops_per_sample=roof.FLOPS_PER_SAMPLE,
        throughput_bound_cycles=roof.THROUGHPUT_BOUND_CYCLES,
        latency_bound_cycles=roof.LATENCY_BOUND_CYCLES,
        sensor_cycles_per_sample=window_ns * hz / 1e9,
        anchoring_cycles_per_sample=anchor_ns * hz / 1e9,
        engine_cycles_per_sample=engine_ns * hz / 1e9,
        engine_cycles_before=BEFORE_CYCLES_PER_SAMPLE,
    )


def test_bench_engine_paper_reproduction_short(benchmark) -> None:  # type: ignore[no-untyped-def]
    """The paper preset at 50 episodes per cell on all cores (1/20 of the work), extrapolated."""

    def reproduce() -> float:
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-c", "from rfseek.cli import main; main()", "reproduce",
                 "--preset", "paper",
                 "--episodes", "50", "--out", os.path.join(out, "r")],
                check=True, capture_output=True,
            )  # fmt: skip
            return time.perf_counter() - t0

    wall = benchmark.pedantic(reproduce, rounds=1, iterations=1)
    benchmark.extra_info.update(
        wall_s=wall,
        paper_wall_s_extrapolated=wall * 20,
        paper_wall_before_s=BEFORE_PAPER_WALL_S,
        paper_wall_target_s=TARGET_PAPER_WALL_S,
    )
