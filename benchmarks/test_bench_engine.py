"""End-to-end engine benchmarks on the paper preset (v = 1 m/s, T_S = 1 s, N = 32, 100 Hz).

Run: ``make bench`` (or ``python -m pytest benchmarks/test_bench_engine.py --benchmark-only
-p no:xdist``). Numbers land in ``extra_info``; they are measurements, not assertions,
except the memory and first-call bounds of issue 4, checked here rather than in unit tests.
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
from rfseek.world import builtin_map

ISSUE_PYTHON_REFERENCE_PER_S = 1e5  # the issue's plain-Python figure [samples/s]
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
