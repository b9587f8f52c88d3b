"""The roofline of the RSS-sample kernel: this core's clock from a calibrated FMA loop, and the
kernel's arithmetic per sample counted from its code (radio/fading.py, sensing_kernels.py).

``perf stat`` has no hardware counters in the reference VM, so cycles are inferred: a chain of
dependent FMAs runs at one per FMA latency (4 cycles on Intel's Golden Cove / Sapphire Rapids
cores, 4 on Skylake-SP too), so its rate gives the clock; sixteen independent 512-bit chains
then measure the FMA throughput (2 per cycle with two FMA units), a check of that clock.
"""

from __future__ import annotations

import math
import time

import llvmlite.ir as llvm_ir
import numba as nb
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from rfseek.radio.fading import Fading, anchor_phasors, step_rotors
from rfseek.radio.sensing import NO_ROTOR_SLOT, Channel, sense_window, sensor_of

FMA_LATENCY_CYCLES = 4

# Per RSS sample of the paper's kernel (N = 32 waves, no LOS), counted from the code:
# each wave's rotation re' = fma(re, c, −im·s), im' = fma(re, s, im·c): 2 mul + 2 fma; the sums
# Σre, Σim: 2 × 31 adds; |h|² = fma(Σim, Σim, Σre²): 1 mul + 1 fma.
WAVES = 32
FLOPS_PER_SAMPLE = WAVES * (2 + 2 * 2) + 2 * (WAVES - 1) + (1 + 2)  # 257 (an FMA is 2 flops)
# The same in 512-bit instructions (8 doubles): 16 mul/fma + 6 vector adds for the rotation
# and the 8-lane partial sums; two FP ports (0 and 5) take 512-bit FP work on this core.
ZMM_OPS_PER_SAMPLE = 16 + 6
FP_PORTS_512 = 2
THROUGHPUT_BOUND_CYCLES = ZMM_OPS_PER_SAMPLE / FP_PORTS_512  # 11 cycles
# The loop-carried chain: im' needs im·c (a multiply) then the fma: 4 + 4 cycles per sample.
LATENCY_BOUND_CYCLES = 2 * FMA_LATENCY_CYCLES  # 8 cycles


def _fma_chains(chains: int, lanes: int):  # type: ignore[no-untyped-def]
    @intrinsic
    def run(typingctx, n):  # type: ignore[no-untyped-def]
        sig = types.float64(n)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            f64 = llvm_ir.DoubleType()
            ty = llvm_ir.VectorType(f64, lanes) if lanes > 1 else f64
            name = f"llvm.fma.v{lanes}f64" if lanes > 1 else "llvm.fma.f64"
            fma = cgutils.get_or_insert_function(
                builder.module, llvm_ir.FunctionType(ty, [ty, ty, ty]), name
            )

            def splat(v: float):  # type: ignore[no-untyped-def]
                return llvm_ir.Constant(ty, [v] * lanes if lanes > 1 else v)

            slots = [
                cgutils.alloca_once_value(builder, splat(1.0 + 1e-3 * j)) for j in range(chains)
            ]
            a, b = splat(0.999999), splat(1e-7)
            with cgutils.for_range(builder, args[0]):
                for slot in slots:
                    builder.store(builder.call(fma, [builder.load(slot), a, b]), slot)
            total = llvm_ir.Constant(f64, 0.0)
            for slot in slots:
                v = builder.load(slot)
                if lanes > 1:
                    v = builder.extract_element(v, llvm_ir.Constant(llvm_ir.IntType(32), 0))
                total = builder.fadd(total, v)
            return total

        return sig, codegen

    return run


_latency_chain = _fma_chains(1, 1)
_throughput_chains = _fma_chains(16, 8)


@nb.njit(cache=False)
def _latency(n: int) -> float:
    return _latency_chain(n)


@nb.njit(cache=False)
def _throughput(n: int) -> float:
    return _throughput_chains(n)


def calibrate(n: int = 20_000_000, rounds: int = 5) -> tuple[float, float]:
    """(clock [Hz], 512-bit FMAs per cycle): the best of ``rounds`` thread-CPU-time runs."""
    _latency(10)
    _throughput(10)
    best_lat = best_thr = math.inf
    for _ in range(rounds):
        t0 = time.thread_time()
        _latency(n)
        best_lat = min(best_lat, time.thread_time() - t0)
        t0 = time.thread_time()
        _throughput(n // 4)
        best_thr = min(best_thr, time.thread_time() - t0)
    hz = n * FMA_LATENCY_CYCLES / best_lat
    return hz, (n // 4) * 16 / best_thr / hz


@nb.njit(cache=False)
def _windows(sensor, table, rng, epochs: int, n: int) -> float:  # type: ignore[no-untyped-def]
    scratch = np.empty((4, table.shape[1]))
    out = np.empty(0)
    acc = 0.0
    for e in range(epochs):
        ux, uy = math.cos(0.7 * e), math.sin(0.7 * e)
        acc += sense_window(
            sensor, table, rng, None, scratch, 117.75, 72.75, 30.0, 30.0, 0.0, ux, uy, 1.0, 1.0,
            1.0, n, out, NO_ROTOR_SLOT,
        )  # fmt: skip
    return acc


@nb.njit(cache=False)
def _anchors(table, epochs: int) -> float:  # type: ignore[no-untyped-def]
    s = np.empty((4, table.shape[1]))
    acc = 0.0
    for e in range(epochs):
        anchor_phasors(table, 30.0 + 1e-3 * e, 30.0, s[0], s[1])
        step_rotors(table, 0.01 * math.cos(0.7 * e), 0.01 * math.sin(0.7 * e), s[2], s[3])
        acc += s[0, 0] + s[2, 0]
    return acc


def sensor_ns_per_sample(epochs: int = 20_000, rounds: int = 5) -> tuple[float, float]:
    """(one paper window [ns per sample], its anchoring alone [ns per sample]): sense_window
    on the paper's channel, 100 samples a window, thread CPU time, best of ``rounds``."""
    channel = Channel()
    field = Fading().draw(np.random.default_rng(0))
    sensor = sensor_of(channel, field)
    rng = np.random.default_rng(1)
    _windows(sensor, field.table, rng, 2, 100)
    _anchors(field.table, 2)
    best_w = best_a = math.inf
    for _ in range(rounds):
        t0 = time.thread_time()
        _windows(sensor, field.table, rng, epochs, 100)
        best_w = min(best_w, time.thread_time() - t0)
        t0 = time.thread_time()
        _anchors(field.table, epochs)
        best_a = min(best_a, time.thread_time() - t0)
    return best_w / epochs / 100 * 1e9, best_a / epochs / 100 * 1e9
