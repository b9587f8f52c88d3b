"""RfSeek-v0 vector benchmarks on the paper preset (office map, v = 1 m/s, T_S = 1 s, 100 Hz).

Run: ``python -m pytest benchmarks/test_bench_env.py --benchmark-only -p no:xdist``.
The native vector env (one compiled loop over the sub-environments) against Gymnasium's
``SyncVectorEnv`` over the single env, both at ``num_envs = 256`` with NEXT_STEP autoreset;
``extra_info`` holds env-steps per second (sub-environment steps: vector steps × 256) and,
in the last test, the ratio native / sync, both on one thread. A third case runs the native
env with ``workers`` = all cores.
"""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import rfseek  # noqa: F401  (registers RfSeek-v0)
from rfseek.engine import default_workers

N_ENVS = 256
VECTOR_STEPS = 50  # per round
MODES = ("vector_entry_point", "sync")


def _make(mode: str, **kwargs: Any) -> Any:
    env = gym.make_vec("RfSeek-v0", num_envs=N_ENVS, vectorization_mode=mode, **kwargs)
    env.reset(seed=0)
    env.step(np.zeros(N_ENVS, dtype=np.int64))  # compile / warm up
    return env


def _actions(rounds: int = 1) -> np.ndarray:
    return np.random.default_rng(0).integers(0, 8, size=(rounds * VECTOR_STEPS, N_ENVS))


def _run(env: Any, actions: np.ndarray) -> None:
    for a in actions:
        env.step(a)


@pytest.mark.parametrize("mode", MODES)
def test_bench_env_vector_steps_n256(benchmark, mode: str) -> None:  # type: ignore[no-untyped-def]
    env = _make(mode)
    actions = _actions()
    benchmark.pedantic(_run, args=(env, actions), rounds=5, iterations=1)
    wall = benchmark.stats.stats.mean
    benchmark.extra_info.update(
        mode=mode,
        num_envs=N_ENVS,
        vector_steps=VECTOR_STEPS,
        env_steps_per_s=N_ENVS * VECTOR_STEPS / wall,
    )
    env.close()


def test_bench_env_native_threads_n256(benchmark) -> None:  # type: ignore[no-untyped-def]
    workers = default_workers()
    env = _make("vector_entry_point", workers=workers)
    benchmark.pedantic(_run, args=(env, _actions()), rounds=5, iterations=1)
    benchmark.extra_info.update(
        mode="vector_entry_point",
        workers=workers,
        num_envs=N_ENVS,
        env_steps_per_s=N_ENVS * VECTOR_STEPS / benchmark.stats.stats.mean,
    )
    env.close()


def _steps_per_s(env: Any, actions: np.ndarray) -> float:
    t0 = time.perf_counter()
    _run(env, actions)
    return N_ENVS * len(actions) / (time.perf_counter() - t0)


def test_bench_env_native_over_sync_ratio(benchmark) -> None:  # type: ignore[no-untyped-def]
    native, sync = _make("vector_entry_point"), _make("sync")
    actions = _actions(rounds=3)

    def ratio() -> float:
        return _steps_per_s(native, actions) / _steps_per_s(sync, actions)

    value = benchmark.pedantic(ratio, rounds=1, iterations=1)
    benchmark.extra_info.update(num_envs=N_ENVS, native_over_sync=value)
    assert value > 3.0, f"the native vector env should be much faster than sync, got {value:.1f}x"
    native.close()
    sync.close()
