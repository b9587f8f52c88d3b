"""The Python episode loop flies the same world as the compiled one."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from rfseek.agents import NavigatorView, make_agent
from rfseek.agents.base import EpochResult, Navigator
from rfseek.engine import EpisodeSpec, run_batch, run_one
from rfseek.world import builtin_map


class _Walk(Navigator):
    def __init__(self) -> None:
        self.seen: list[EpochResult] = []

    def choose(self, rng: np.random.Generator) -> int:
        return int(rng.integers(0, 8))

    def observe(self, result: EpochResult, rng: np.random.Generator) -> None:
        self.seen.append(result)


@dataclass(frozen=True)
class PyRandomWalk:
    """The random walk, written as a Python navigator: the same draws as the kernel's."""

    @property
    def label(self) -> str:
        return "py-random-walk"

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> Navigator:
        return _Walk()


@pytest.mark.parametrize("rule", ["redraw", "stop"])
def test_python_loop_matches_compiled_random_walk(rule: str) -> None:
    plan = builtin_map("toy")
    common = {"plan": plan, "speed_mps": 1.0, "window_s": 0.5, "t_max_s": 200.0,
              "obstacle_rule": rule}  # fmt: skip
    compiled = run_batch(EpisodeSpec(agent=make_agent("random-walk"), **common), 6, seed=4)  # type: ignore[arg-type]
    python = run_batch(EpisodeSpec(agent=PyRandomWalk(), **common), 6, seed=4, workers=2)  # type: ignore[arg-type]
    for f in ("time_s", "success", "epochs", "redraws"):
        np.testing.assert_array_equal(getattr(compiled, f), getattr(python, f))
    np.testing.assert_allclose(compiled.metres_flown, python.metres_flown, atol=1e-9)
    np.testing.assert_allclose(compiled.final_distance_m, python.final_distance_m, atol=1e-9)
    assert python.q_tables.shape == (6, 0, 8)


def test_python_loop_trace_matches_compiled_trace() -> None:
    plan = builtin_map("toy")
    a_out, a = run_one(EpisodeSpec(plan=plan, agent=make_agent("random-walk"), t_max_s=60.0), 3)
    b_out, b = run_one(EpisodeSpec(plan=plan, agent=PyRandomWalk(), t_max_s=60.0), 3)
    assert a_out.epochs == b_out.epochs
    np.testing.assert_equal(tuple(a_out), tuple(b_out))  # NaN s = 1 times compare equal
    cols = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]  # all but α, which the Python loop leaves NaN
    np.testing.assert_allclose(a.log[:, cols], b.log[:, cols], atol=1e-9)
    np.testing.assert_allclose(a.samples_dbm, b.samples_dbm, atol=1e-9)


def test_python_navigators_on_processes_give_the_same_batch(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Force the process pool (normally only for batches worth a few seconds).
    from rfseek.engine import batch

    monkeypatch.setattr(batch, "PROCESS_BREAK_EVEN_S", 0.0)
    spec = EpisodeSpec(plan=builtin_map("toy"), agent=PyRandomWalk(), t_max_s=100.0)
    seen: list[int] = []
    on_processes = run_batch(spec, 9, seed=8, first_episode=3, workers=2, progress=seen.append)
    serial = run_batch(spec, 9, seed=8, first_episode=3, workers=1)
    assert sum(seen) == 9
    np.testing.assert_array_equal(on_processes.episode, np.arange(3, 12))
    for f in ("time_s", "success", "epochs", "redraws", "metres_flown", "final_distance_m"):
        np.testing.assert_array_equal(getattr(on_processes, f), getattr(serial, f))


def test_python_loop_records_the_same_state1_times_under_the_radius_rule() -> None:
    common = {"plan": builtin_map("toy"), "speed_mps": 1.0, "window_s": 0.5, "t_max_s": 600.0,
              "success": "radius", "success_radius_m": 0.5}  # fmt: skip
    compiled = run_batch(EpisodeSpec(agent=make_agent("random-walk"), **common), 6, seed=4)  # type: ignore[arg-type]
    python = run_batch(EpisodeSpec(agent=PyRandomWalk(), **common), 6, seed=4, workers=1)  # type: ignore[arg-type]
    assert compiled.state1_time_s is not None and python.state1_time_s is not None
    np.testing.assert_array_equal(compiled.state1_time_s, python.state1_time_s)
    assert np.isfinite(compiled.state1_time_s).any()
    assert compiled.columns[-1] == "state1_time_s"
    rows = compiled.rows()
    np.testing.assert_array_equal([r["state1_time_s"] for r in rows], compiled.state1_time_s)
    state_rule = run_batch(
        EpisodeSpec(agent=make_agent("random-walk"), **{**common, "success": "state"}), 2, seed=4
    )  # type: ignore[arg-type]
    assert state_rule.state1_time_s is None and "state1_time_s" not in state_rule.rows()[0]
