"""Where the realistic channel's cost per RSS sample goes (issue 13's ≤ 1.5× target): thread CPU
time of the pieces, to run on one core (``taskset -c 0``) with the old and the new code
alternated on a busy machine.

- ``engine_ns_per_sample``: the compiled engine, ``run_batch`` of the realistic benchmark's
  episodes (benchmarks/test_bench_realistic.py: the paper channel and the realistic one with
  its shadowing field given), thread CPU time per RSS sample, best of ``rounds``.
- ``window_costs``: ``sense_window`` alone, windows of 100 and 1000 samples on the realistic
  site and without a site, split into a cost per window and a cost per sample (the straight
  line through the two lengths).
- ``rotation_ns_per_sample``: the fused rotations alone, 32 waves (the paper's table) against
  32 + the LOS wave (the Rician table: both powers, or the LOS power alone).

Run: ``taskset -c 0 python benchmarks/_site_costs.py`` (prints one line per part).
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.radio import Fading
from rfseek.radio.fading import anchor_phasors, rotate32_powers8, rotate33_powers8, step_rotors
from rfseek.radio.sensing_kernels import Sensor, rotor_scratch, sense_window

sys.path.insert(0, str(Path(__file__).parent))

HEADINGS = 8
_C = math.sqrt(0.5)
UX = (1.0, _C, 0.0, -_C, -1.0, -_C, 0.0, _C)
UY = (0.0, _C, 1.0, _C, 0.0, -_C, -1.0, -_C)


def _bench_specs():  # type: ignore[no-untyped-def]
    """The realistic benchmark's paper and field-given specs (test_bench_realistic.SPECS)."""
    from test_bench_realistic import SPECS

    return SPECS["paper"], SPECS["realistic-field-given"]


def engine_ns_per_sample(rounds: int = 3, episodes: int = 24) -> tuple[float, float]:
    """(paper, realistic field given) [ns] per RSS sample of ``run_batch``, thread CPU time."""
    from rfseek.engine import run_batch

    best = []
    for spec in _bench_specs():
        run_batch(spec, 2, seed=0, workers=1)
        t_best = math.inf
        for _ in range(rounds):
            t0 = time.thread_time()
            out = run_batch(spec, episodes, 1, workers=1)
            dt = time.thread_time() - t0
            t_best = min(t_best, 1e9 * dt / (int(out.epochs.sum()) * spec.n_samples))
        best.append(t_best)
    return best[0], best[1]


@nb.njit(cache=False, nogil=True)
def _windows(sensor, table, site, rng, windows: int, n: int) -> float:  # type: ignore[no-untyped-def]
    """``windows`` windows of n samples at 1 m/s (0.01 s apart), the eight headings in turn,
    starting at points spread over a few metres of the office's rooms."""
    scratch = rotor_scratch(table.shape[1], HEADINGS)
    none = np.empty(0)
    acc = 0.0
    for w in range(windows):
        h = w % HEADINGS
        x0, y0 = 20.5 + 0.37 * (w % 13), 30.5 + 0.29 * (w % 7)
        acc += sense_window(
            sensor, table, rng, site, scratch, 60.0, 40.0, x0, y0, 0.0, UX[h], UY[h], n * 0.01,
            1.0, n * 0.01, n, none, h,
        )  # fmt: skip
    return acc


def window_costs(rounds: int = 5, samples: int = 200_000) -> dict[str, tuple[float, float]]:
    """{"site" | "none": (ns per window, ns per sample)} of ``sense_window``, best of rounds."""
    paper, realistic = _bench_specs()
    result = {}
    for name, spec in (("site", realistic), ("none", paper)):
        table, site = spec.draw_channel(np.random.default_rng(0))
        lines = spec.site.lines if site is not None else spec.channel.pathloss.lines
        sensor = Sensor(lines, 0.0, 1, 0.0, False, False)
        _windows(sensor, table, site, np.random.default_rng(0), 2, 100)
        per_window = {}
        for n in (100, 1000):
            t_best = math.inf
            for _ in range(rounds):
                t0 = time.thread_time()
                _windows(sensor, table, site, np.random.default_rng(0), samples // n, n)
                t_best = min(t_best, (time.thread_time() - t0) / (samples // n) * 1e9)
            per_window[n] = t_best
        slope = (per_window[1000] - per_window[100]) / 900
        result[name] = (per_window[100] - 100 * slope, slope)
    return result


@nb.njit(cache=False, nogil=True)
def _rotate(s: npt.NDArray[np.float64], blocks: int, waves: int, blocked: bool) -> float:
    acc = 0.0
    for _ in range(blocks):
        if waves == 32:
            p32 = rotate32_powers8(s[0], s[1], s[2], s[3])
            for k in range(8):
                acc += p32[k]
        else:
            p33 = rotate33_powers8(s[0], s[1], s[2], s[3], 6.0)
            for k in range(8):
                acc += p33[k] + p33[8 + k] if blocked else p33[k]
    return acc


def rotation_ns_per_sample(rounds: int = 5, blocks: int = 100_000) -> dict[str, float]:
    """ns per sample of the fused rotations: "32", "33 los+blocked", "33 los"."""
    result = {}
    for name, fading, waves, blocked in (
        ("32", Fading(), 32, False),
        ("33 los+blocked", Fading(k_factor=5.0), 33, True),
        ("33 los", Fading(k_factor=5.0), 33, False),
    ):
        table = fading.draw(np.random.default_rng(0)).table
        s = np.empty(table.shape)
        anchor_phasors(table, 1.0, 2.0, s[0], s[1])
        step_rotors(table, 0.006, 0.008, s[2], s[3])
        _rotate(s.copy(), 1, waves, blocked)
        t_best = math.inf
        for _ in range(rounds):
            c = s.copy()
            t0 = time.thread_time()
            _rotate(c, blocks, waves, blocked)
            t_best = min(t_best, (time.thread_time() - t0) / (8 * blocks) * 1e9)
        result[name] = t_best
    return result


def main() -> None:
    load = os.getloadavg()[0]
    paper, site = engine_ns_per_sample()
    print(f"engine: paper {paper:.2f} ns, realistic {site:.2f} ns per sample ({site / paper:.3f}x)")
    for name, (a, b) in window_costs().items():
        print(f"sense_window {name}: {a:.0f} ns per window + {b:.2f} ns per sample")
    rot = rotation_ns_per_sample()
    print("rotation per sample: " + ", ".join(f"{k} {v:.2f} ns" for k, v in rot.items()))
    print(f"load {load:.1f} -> {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
