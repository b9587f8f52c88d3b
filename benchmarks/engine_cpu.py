"""Thread CPU time per RSS sample of the engine on one thread, for A/B runs on a busy machine.

``python benchmarks/engine_cpu.py EPISODES ROUNDS [SEED]`` runs ``run_batch`` on the bench's
spec (paper preset: q-varying, office-120x75, v = 1 m/s, T_S = 1 s, N = 32) on one thread,
ROUNDS times, and prints the best and every round in ns of thread CPU time per RSS sample,
the per-episode cost of ``Fading.draw`` in µs, and a digest of the results (equal digests:
the same episodes). Pin it (``taskset -c 0``) and alternate the old and the new code
(``PYTHONPATH=<worktree>/src``) in the same minutes; quote ratios.
"""

from __future__ import annotations

import hashlib
import sys
import time

import numpy as np

from rfseek.engine.batch import run_batch
from rfseek.engine.bench import warm_up
from rfseek.experiments.config import RunConfig


def main(episodes: int, rounds: int, seed: int) -> None:
    """Print the measurement (see the module docstring)."""
    spec = RunConfig().build_spec()
    warm_up(spec)
    per_sample_ns = []
    for _ in range(rounds):
        t0 = time.thread_time()
        result = run_batch(spec, episodes, seed, workers=1)
        samples = int(result.epochs.sum()) * spec.n_samples
        per_sample_ns.append((time.thread_time() - t0) / samples * 1e9)
    fading, rng = spec.channel.fading, np.random.default_rng(seed)
    draw_us = []
    for _ in range(rounds):
        t0 = time.thread_time()
        for _ in range(1000):
            fading.draw(rng)
        draw_us.append((time.thread_time() - t0) * 1e3)
    digest = hashlib.sha1(
        result.time_s.tobytes() + result.epochs.tobytes() + result.q_tables.tobytes()
    ).hexdigest()[:12]
    rounds_ns = " ".join(f"{t:.2f}" for t in per_sample_ns)
    print(
        f"ns/sample best {min(per_sample_ns):.2f} (rounds {rounds_ns}); Fading.draw "
        f"{min(draw_us):.1f} µs; {samples} samples; results {digest}"
    )


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:]]
    main(args[0] if args else 60, args[1] if len(args) > 1 else 6, args[2] if len(args) > 2 else 7)
