"""The batch engine: determinism over workers and batch sizes, the JIT-free reference."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from rfseek.agents import make_agent
from rfseek.engine import EpisodeSpec, run_batch, run_one, summarize
from rfseek.errors import ConfigError
from rfseek.world import builtin_map

FIELDS = ("time_s", "success", "epochs", "metres_flown", "redraws", "final_distance_m")


def _spec(agent: str = "q-varying", **kw: object) -> EpisodeSpec:
    return EpisodeSpec(plan=builtin_map("toy"), agent=make_agent(agent), t_max_s=300.0, **kw)  # type: ignore[arg-type]


def test_batch_same_seed_same_results_on_one_and_two_workers() -> None:
    spec = _spec(speed_mps=1.0, window_s=0.5)
    a = run_batch(spec, 12, seed=42, workers=1)
    b = run_batch(spec, 12, seed=42, workers=2)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    np.testing.assert_array_equal(a.q_tables, b.q_tables)


def test_batch_episode_independent_of_batch_size_and_offset() -> None:
    spec = _spec(speed_mps=1.0, window_s=1.0)
    whole = run_batch(spec, 10, seed=5, workers=2)
    tail = run_batch(spec, 4, seed=5, first_episode=6, workers=1)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(whole, f)[6:], getattr(tail, f))
    single, _ = run_one(spec, 5, index=7)
    assert single[0] == whole.time_s[7] and single[2] == whole.epochs[7]


def test_batch_different_seeds_differ() -> None:
    spec = _spec()
    a = run_batch(spec, 6, seed=1)
    b = run_batch(spec, 6, seed=2)
    assert not np.array_equal(a.time_s, b.time_s)


def test_batch_refuses_bad_counts() -> None:
    with pytest.raises(ConfigError):
        run_batch(_spec(), -1, seed=0)
    with pytest.raises(ConfigError):
        run_batch(_spec(), 3, seed=0, workers=0)


_REFERENCE = """
import json, sys
from rfseek.agents import make_agent
from rfseek.engine import EpisodeSpec, run_batch
from rfseek.world import builtin_map
spec = EpisodeSpec(plan=builtin_map("toy"), agent=make_agent("q-varying"), speed_mps=2.0,
                   window_s=0.25, t_max_s=20.0)
r = run_batch(spec, 2, seed=9, workers=1)
print(json.dumps({"time": r.time_s.tolist(), "epochs": r.epochs.tolist(),
                  "metres": r.metres_flown.tolist(), "success": r.success.tolist(),
                  "q": r.q_tables.tolist()}))
"""


def _run_reference(disable_jit: bool) -> dict[str, list[float]]:
    env = dict(os.environ)
    env["NUMBA_DISABLE_JIT"] = "1" if disable_jit else "0"
    done = subprocess.run(
        [sys.executable, "-c", _REFERENCE], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def test_engine_pure_python_reference_gives_same_results() -> None:
    jit = _run_reference(disable_jit=False)
    ref = _run_reference(disable_jit=True)
    assert jit["epochs"] == ref["epochs"]
    assert jit["success"] == ref["success"]
    np.testing.assert_allclose(jit["time"], ref["time"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(jit["metres"], ref["metres"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(jit["q"], ref["q"], rtol=0, atol=1e-6)


@pytest.mark.slow
def test_q_varying_beats_random_walk_on_toy_map() -> None:
    # Learning sanity (SB3's identity-env idea): the learner must clearly beat the floor.
    medians = {}
    for agent in ("q-varying", "random-walk"):
        spec = _spec(agent, speed_mps=1.0, window_s=1.0, success="radius")
        medians[agent] = [summarize(run_batch(spec, 60, seed=s)).median_time_s for s in (1, 2)]
    for q_med, rw_med in zip(medians["q-varying"], medians["random-walk"], strict=True):
        assert q_med < 0.7 * rw_med, medians
