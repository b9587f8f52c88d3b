"""The epoch kernel and the episode loop: geometry, obstacle rules, episode end."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numba as nb
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rfseek.agents import make_agent
from rfseek.draws import draw_index
from rfseek.engine import LOG_COLUMNS, EpisodeSpec, epoch, run_one
from rfseek.engine.kernel import HEADING_UX, HEADING_UY, resolve_heading
from rfseek.radio import Channel, Fading
from rfseek.world import builtin_map, point_free, segment_blocked

from .conftest import box_plan, corridor_plan


def _scratch(spec: EpisodeSpec, seed: int = 0) -> tuple[np.ndarray, np.random.Generator]:
    rng = np.random.default_rng(seed)
    table = spec.channel.fading.draw(rng).table
    return table, rng


def test_epoch_two_seconds_at_two_mps_east_ends_four_metres_east() -> None:
    spec = EpisodeSpec(plan=box_plan(), speed_mps=2.0, window_s=2.0)
    table, rng = _scratch(spec)
    scratch = np.empty((4, table.shape[1]))
    x, y, a, flown, redraws, mean, _ = epoch(
        spec.kernel_params(), table, None, rng, scratch, 10.0, 10.0, 0.0, 0, np.empty(0)
    )
    assert (a, redraws) == (0, 0)
    assert flown == pytest.approx(4.0)
    assert (x, y) == pytest.approx((14.0, 10.0), abs=1e-12)
    assert math.isfinite(mean)


def test_epoch_diagonal_heading_flies_step_length() -> None:
    spec = EpisodeSpec(plan=box_plan(), speed_mps=1.5, window_s=2.0)
    table, rng = _scratch(spec)
    scratch = np.empty((4, table.shape[1]))
    x, y, a, flown, _, _, _ = epoch(
        spec.kernel_params(), table, None, rng, scratch, 10.0, 10.0, 0.0, 3, np.empty(0)
    )
    assert a == 3 and flown == pytest.approx(3.0)
    assert math.hypot(x - 10.0, y - 10.0) == pytest.approx(3.0)
    assert x < 10.0 < y


def test_resolve_heading_redraws_away_from_wall() -> None:
    # In a 3 m corridor, a 4 m step north or south is blocked; only east/west are free.
    spec = EpisodeSpec(plan=corridor_plan(), speed_mps=2.0, window_s=2.0)
    p = spec.kernel_params()
    rng = np.random.default_rng(3)
    flown_headings = set()
    for _ in range(200):
        a, flown, redraws = resolve_heading(p, 10.0, 2.0, 2, rng)  # chose north
        assert redraws >= 1 and flown == pytest.approx(4.0)
        flown_headings.add(a)
    assert flown_headings == {0, 4}


def test_resolve_heading_all_blocked_flies_first_choice_to_the_wall() -> None:
    # 40 m × 3 m corridor, 50 m steps: every heading is blocked.
    spec = EpisodeSpec(plan=corridor_plan(), speed_mps=25.0, window_s=2.0)
    p = spec.kernel_params()
    a, flown, redraws = resolve_heading(p, 1.75, 2.0, 2, np.random.default_rng(0))
    assert a == 2 and redraws == 7
    # North wall cell row starts at y = 3.5 m: stop a margin short of it.
    assert flown == pytest.approx(3.5 - 2.0 - spec.stop_margin_m)
    assert not segment_blocked(p.walls, p.cell_m, 1.75, 2.0, 1.75, 2.0 + flown)


def test_resolve_heading_stop_rule_flies_chosen_heading() -> None:
    spec = EpisodeSpec(plan=corridor_plan(), speed_mps=2.0, window_s=2.0, obstacle_rule="stop")
    p = spec.kernel_params()
    a, flown, redraws = resolve_heading(p, 10.0, 2.0, 2, np.random.default_rng(0))
    assert (a, redraws) == (2, 0)
    assert flown == pytest.approx(1.5 - spec.stop_margin_m)
    a, flown, _ = resolve_heading(p, 10.0, 2.0, 0, np.random.default_rng(0))
    assert flown == pytest.approx(4.0)


def _check_trace_inside(spec: EpisodeSpec, seed: int) -> None:
    out, trace = run_one(spec, seed)
    p = spec.kernel_params()
    xs = np.concatenate([[spec.plan.start_m[0]], trace.column("x_m")])
    ys = np.concatenate([[spec.plan.start_m[1]], trace.column("y_m")])
    flown = trace.column("flown_m")
    for k in range(len(flown)):
        assert point_free(p.walls, p.cell_m, xs[k + 1], ys[k + 1])
        assert not segment_blocked(p.walls, p.cell_m, xs[k], ys[k], xs[k + 1], ys[k + 1])
        a = int(trace.column("heading_flown")[k])
        # The flown displacement is along the flown heading.
        assert xs[k + 1] - xs[k] == pytest.approx(flown[k] * HEADING_UX[a], abs=1e-9)
        assert ys[k + 1] - ys[k] == pytest.approx(flown[k] * HEADING_UY[a], abs=1e-9)
    assert out.epochs == len(flown)


@settings(max_examples=25, deadline=None)
@given(
    speed=st.sampled_from([0.5, 1.0, 2.0, 4.0]),
    window=st.sampled_from([0.25, 0.5, 1.0, 2.0, 4.0]),
    rule=st.sampled_from(["redraw", "stop"]),
    agent=st.sampled_from(["q-varying", "random-walk", "single-state"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_episode_never_enters_a_wall_on_toy_map(
    speed: float, window: float, rule: str, agent: str, seed: int
) -> None:
    spec = EpisodeSpec(
        plan=builtin_map("toy"),
        agent=make_agent(agent),
        speed_mps=speed,
        window_s=window,
        obstacle_rule=rule,
        t_max_s=120.0,
    )
    _check_trace_inside(spec, seed)


@settings(max_examples=15, deadline=None)
@given(
    holes=st.lists(
        st.tuples(st.integers(2, 37), st.integers(2, 37), st.integers(1, 6), st.integers(1, 6)),
        max_size=8,
    ),
    speed=st.sampled_from([1.0, 3.0]),
    window=st.sampled_from([0.5, 2.0]),
    seed=st.integers(0, 2**16),
)
def test_episode_never_enters_a_wall_on_random_maps(
    holes: list[tuple[int, int, int, int]], speed: float, window: float, seed: int
) -> None:
    walls = np.zeros((40, 40), dtype=bool)
    walls[0, :] = walls[-1, :] = walls[:, 0] = walls[:, -1] = True
    for ix, iy, w, h in holes:
        walls[iy : iy + h, ix : ix + w] = True
    # Keep a free L-shaped lane from the start to the source so the plan is valid.
    walls[2:5, 2:38] = False
    walls[2:38, 34:38] = False
    from rfseek.world import FloorPlan

    plan = FloorPlan(name="random", walls=walls, cell_m=0.5, start_m=(1.75, 1.75),
                     source_m=(18.0, 18.0))  # fmt: skip
    spec = EpisodeSpec(plan=plan, speed_mps=speed, window_s=window, t_max_s=60.0)
    _check_trace_inside(spec, seed)


def test_episode_success_by_state_rule_has_state_one_last() -> None:
    spec = EpisodeSpec(plan=box_plan(), speed_mps=2.0, window_s=1.0)
    for seed in range(5):  # seeds whose episodes reach the source before T_max
        out, trace = run_one(spec, seed)
        states = trace.column("state")
        assert out.success, f"seed {seed} truncated: pick seeds that succeed"
        assert states[-1] == 1 and np.all(states[:-1] > 1)
        assert trace.column("rss_avg_dbm")[-1] > -40.0


def test_episode_success_by_radius_rule() -> None:
    spec = EpisodeSpec(plan=box_plan(), speed_mps=2.0, window_s=1.0, success="radius",
                       success_radius_m=3.0)  # fmt: skip
    for seed in range(5):  # seeds whose episodes reach the source before T_max
        out, trace = run_one(spec, seed)
        assert out.success, f"seed {seed} truncated: pick seeds that succeed"
        x, y = trace.column("x_m"), trace.column("y_m")
        assert len(x) > 1, f"seed {seed} succeeded in its first epoch: pick another"
        d_prev = math.hypot(x[-2] - 35.0, y[-2] - 35.0)
        # The last epoch came within r_v of the source at one of its samples.
        assert min(d_prev, out.final_distance_m) <= 3.0 + spec.step_m


def test_episode_state1_time_is_the_first_epoch_at_state_one() -> None:
    # Recorded under both rules; under the state rule it is the success time itself.
    for success in ("state", "radius"):
        spec = EpisodeSpec(plan=box_plan(), speed_mps=2.0, window_s=1.0, success=success,
                           success_radius_m=1.0, t_max_s=300.0)  # fmt: skip
        reached = 0
        for seed in range(6):
            out, trace = run_one(spec, seed)
            states, t = trace.column("state"), trace.column("time_s")
            at_one = np.flatnonzero(states == 1)
            if at_one.size:
                reached += 1
                assert out.state1_time_s == t[at_one[0]]
            else:
                assert math.isnan(out.state1_time_s)
            if success == "state":
                assert (out.state1_time_s == out.time_s) == out.success
        assert reached >= 3, "pick seeds whose episodes reach s = 1"


def test_episode_truncates_at_t_max_and_keeps_learning() -> None:
    spec = EpisodeSpec(plan=builtin_map("toy"), speed_mps=0.5, window_s=0.5, t_max_s=5.0,
                       channel=Channel(p_tx_dbm=-100.0))  # fmt: skip
    out, trace = run_one(spec, 7)
    t, terminated, epochs = out.time_s, out.success, out.epochs
    assert not terminated
    assert t == pytest.approx(5.0) and epochs == 10
    assert np.count_nonzero(trace.q) > 0  # updates happened, including at truncation


def test_episode_log_columns_are_consistent() -> None:
    spec = EpisodeSpec(plan=box_plan(), speed_mps=1.0, window_s=0.5)
    out, trace = run_one(spec, 11)
    assert trace.log.shape[1] == len(LOG_COLUMNS)
    t = trace.column("time_s")
    np.testing.assert_allclose(np.diff(t), 0.5)
    assert t[-1] == pytest.approx(out.time_s)
    rss = trace.column("rss_avg_dbm")
    np.testing.assert_allclose(trace.column("reward_db")[1:], np.diff(rss), atol=1e-12)
    n = spec.n_samples
    means = trace.samples_dbm.reshape(-1, n).mean(axis=1)
    np.testing.assert_allclose(means, rss, atol=1e-9)


def test_temporal_and_iid_channels_run() -> None:
    for fading in (Fading(domain="temporal"), Fading(generator="iid"), Fading(k_factor=3.0)):
        spec = EpisodeSpec(plan=box_plan(), channel=Channel(fading=fading), t_max_s=200.0)
        out, _ = run_one(spec, 0)
        assert out.epochs >= 1 and math.isfinite(out.final_distance_m)


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(1.0, 39.0),
    y=st.floats(1.0, 39.0),
    a=st.integers(0, 7),
    flown_fraction=st.floats(0.0, 1.0),
    window=st.sampled_from([0.01, 0.25, 1.0, 3.0]),
)
def test_closest_sample_d2_matches_every_sample(
    x: float, y: float, a: int, flown_fraction: float, window: float
) -> None:
    from rfseek.engine.kernel import closest_sample_d2

    spec = EpisodeSpec(plan=box_plan(), speed_mps=2.0, window_s=window)
    p = spec.kernel_params()
    flown = flown_fraction * spec.step_m
    step = spec.step_m / p.n_samples
    along = np.minimum(np.arange(1, p.n_samples + 1) * step, flown)
    dx = x + along * HEADING_UX[a] - p.source_x_m
    dy = y + along * HEADING_UY[a] - p.source_y_m
    brute = float(np.min(dx * dx + dy * dy))
    got = closest_sample_d2(p, x, y, HEADING_UX[a], HEADING_UY[a], flown)
    assert got == pytest.approx(brute, rel=1e-12, abs=1e-9)


@nb.njit(cache=False)
def _draw_indices(rng: np.random.Generator, n: int, count: int) -> np.ndarray:
    out = np.empty(count, dtype=np.int64)
    for i in range(count):
        out[i] = draw_index(rng, n)
    return out


@pytest.mark.parametrize("n", [1, 2, 3, 7, 8, 1000, 2**31 + 5])
def test_draw_index_is_the_generators_integers_draw(n: int) -> None:
    compiled, reference = np.random.default_rng(11), np.random.default_rng(11)
    got = _draw_indices(compiled, n, 2000)
    want = np.array([reference.integers(0, n) for _ in range(2000)])
    assert np.array_equal(got, want)
    assert compiled.random() == reference.random()  # the stream is left in the same place
    assert draw_index(np.random.default_rng(3), n) == np.random.default_rng(3).integers(0, n)


_NRT_LEAK_CHECK = """
import numpy as np
from numba.core.runtime import rtsys
from rfseek.agents import make_agent
from rfseek.engine import EpisodeSpec, run_batch
from rfseek.engine.batch import episode_rng
from rfseek.engine.kernel import run_episode
from rfseek.world import builtin_map
import sys
spec = EpisodeSpec(plan=builtin_map("toy"), agent=make_agent("q-varying"), t_max_s=200.0)
run_batch(spec, 2, 0, workers=1)
params = spec.kernel_params()
table, site = spec.draw_channel(episode_rng(0, 0))
q, log, samples = np.zeros((10, 8)), np.empty((0, 11)), np.empty(0)
refs = [sys.getrefcount(a) for a in (table, q, params.walls, params.pathloss_lines)]
before = rtsys.get_allocation_stats()
for i in range(40):
    run_episode(params, table, site, episode_rng(0, i), q, log, samples)
after = rtsys.get_allocation_stats()
assert refs == [sys.getrefcount(a) for a in (table, q, params.walls, params.pathloss_lines)]
print(after.alloc - before.alloc, after.free - before.free, after.mi_alloc - before.mi_alloc,
      after.mi_free - before.mi_free)
"""


def test_run_episode_frees_every_allocation_and_keeps_reference_counts() -> None:
    # The epoch's kernels run without numba's reference counting (``_nrt=False``): a function
    # returning an array into them, or an allocation inside them, would leak or free early.
    env = dict(os.environ, NUMBA_NRT_STATS="1")
    out = subprocess.run(
        [sys.executable, "-c", _NRT_LEAK_CHECK], env=env, capture_output=True, text=True,
        check=True,
    )  # fmt: skip
    alloc, free, mi_alloc, mi_free = map(int, out.stdout.split())
    assert alloc == free and mi_alloc == mi_free
    assert mi_alloc >= 40  # one rotor scratch per episode, freed at its end
