"""The compiled navigator loops fly the very episodes of their Python navigators."""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
from scipy import special

from rfseek.agents import GradientAgent, TexploreAgent, make_agent
from rfseek.agents._compiled import heading_free
from rfseek.agents._compiled_bayes import (
    LOOP_EXP,
    LOOP_HYPOT,
    LOOP_LOG,
    LOOP_LOG10,
    LOOP_NDTR,
    gemv_cols,
    hypothesis_log_p,
    log_posterior,
    map_hypothesis,
    pairwise_sum,
    saturation_holds,
    ufunc1,
    ufunc2,
    ufunc_loops,
    weighted_rows,
)
from rfseek.engine import EpisodeSpec, run_batch
from rfseek.engine.batch import episode_rng
from rfseek.engine.kernel import EpisodeOutcome
from rfseek.engine.navloop import compiled_runner
from rfseek.engine.pyloop import run_python_episode
from rfseek.radio import Channel
from rfseek.world import builtin_map
from rfseek.world.distance import heading_moves

from .conftest import corridor_plan

# Cells: the paper's office (redraw rule), the toy map under the stop rule and the radius
# rule, and a narrow corridor (blocked headings all the time).
CELLS: dict[str, dict[str, Any]] = {
    "office": {"plan": builtin_map("office-120x75"), "t_max_s": 400.0},
    "toy-stop-radius": {
        "plan": builtin_map("toy"),
        "obstacle_rule": "stop",
        "success": "radius",
        "success_radius_m": 0.5,
        "window_s": 0.5,
        "t_max_s": 300.0,
    },
    "corridor": {"plan": corridor_plan(), "speed_mps": 2.0, "t_max_s": 200.0},
}
NAVIGATORS = ("gradient", "texplore", "texplore-table1", "bayes", "bayes-ptx")


def _same(a: EpisodeOutcome, b: EpisodeOutcome) -> bool:
    """Every field equal, bit for bit (NaN equal to NaN)."""
    return all(
        (math.isnan(x) and math.isnan(y)) if isinstance(x, float) and math.isnan(x) else x == y
        for x, y in zip(a, b, strict=True)
    )


@pytest.mark.parametrize("cell", sorted(CELLS))
@pytest.mark.parametrize("name", NAVIGATORS)
def test_navloop_episode_matches_python_loop_bit_for_bit(name: str, cell: str) -> None:
    spec = EpisodeSpec(agent=make_agent(name), **CELLS[cell])
    params = spec.kernel_params()
    runner = compiled_runner(spec)
    assert runner is not None
    for i in range(4):
        rng = episode_rng(3, i)
        table, site = spec.draw_channel(rng)
        python, _ = run_python_episode(spec, spec.agent, params, table, site, rng)
        after_python = rng.random()  # both loops must also leave the generator alike
        rng = episode_rng(3, i)
        table, site = spec.draw_channel(rng)
        compiled = EpisodeOutcome._make(runner(params, table, site, rng))
        assert _same(python, compiled), (i, python, compiled)
        assert rng.random() == after_python
        assert python.epochs > 1


@pytest.mark.parametrize("name", NAVIGATORS)
def test_navloop_batch_on_threads_matches_python_batch(name: str) -> None:
    spec = EpisodeSpec(agent=make_agent(name), **CELLS["toy-stop-radius"])
    params = spec.kernel_params()
    threads = run_batch(spec, 6, seed=11, first_episode=2, workers=2)
    serial = run_batch(spec, 6, seed=11, first_episode=2, workers=1)
    python = []
    for i in range(2, 8):
        rng = episode_rng(11, i)
        table, site = spec.draw_channel(rng)
        python.append(run_python_episode(spec, spec.agent, params, table, site, rng)[0])
    for result in (threads, serial):
        np.testing.assert_array_equal(result.time_s, [o.time_s for o in python])
        np.testing.assert_array_equal(result.epochs, [o.epochs for o in python])
        np.testing.assert_array_equal(result.metres_flown, [o.metres_flown for o in python])
        np.testing.assert_array_equal(result.redraws, [o.redraws for o in python])
        np.testing.assert_array_equal(result.final_distance_m, [o.final_distance_m for o in python])
        assert result.state1_time_s is not None
        np.testing.assert_array_equal(result.state1_time_s, [o.state1_time_s for o in python])
        np.testing.assert_array_equal(result.success, [o.success for o in python])


@dataclass(frozen=True)
class _MyGradient(GradientAgent):
    """A subclass may make another navigator: it must stay on the Python loop."""


@pytest.mark.parametrize(
    "agent",
    [make_agent("bayes-nomap"), make_agent("bayes-robust"), make_agent("q-varying"), _MyGradient()],
)
def test_compiled_runner_is_none_for_navigators_without_a_compiled_loop(agent: Any) -> None:
    assert compiled_runner(EpisodeSpec(plan=builtin_map("toy"), agent=agent)) is None


def test_compiled_runner_leaves_bayes_with_a_linear_average_on_the_python_loop() -> None:
    plan = builtin_map("toy")
    linear = EpisodeSpec(plan=plan, agent=make_agent("bayes"), channel=Channel(average="linear"))
    assert compiled_runner(linear) is None
    assert compiled_runner(EpisodeSpec(plan=plan, agent=make_agent("bayes"))) is not None


def _exact_fma(a: float, b: float, c: float) -> float:
    """a·b + c rounded once: exact rational arithmetic, then float()'s correct rounding."""
    return float(Fraction(a) * Fraction(b) + Fraction(c))


def _fixed_order_row(row: list[float], w: list[float]) -> float:
    """The documented order of ``weighted_rows``, in plain Python: four FMA lanes over the
    first m − m mod 4 columns reduced (l0 + l2) + (l1 + l3), then the tail."""
    m = len(row)
    m4 = m - m % 4
    y = 0.0
    if m4:
        lanes = [0.0] * 4
        for j in range(0, m4, 4):
            for lane in range(4):
                lanes[lane] = _exact_fma(row[j + lane], w[j + lane], lanes[lane])
        y = (lanes[0] + lanes[2]) + (lanes[1] + lanes[3])
    tail = m - m4
    if tail == 1:
        y = _exact_fma(row[m4], w[m4], y)
    elif tail >= 2:
        e = _exact_fma(row[m4], w[m4], row[m4 + 1] * w[m4 + 1])
        if tail == 3:
            e = _exact_fma(row[m4 + 2], w[m4 + 2], e)
        y = y + e
    return y


def test_weighted_rows_is_the_fixed_fma_order_on_any_cpu() -> None:
    # The order is written out in Python with exact FMAs, so no BLAS kernel and no CPU
    # feature enters; the compiled loop's column-major variant gives the same bits.
    rng = np.random.default_rng(20261222)
    for m in range(1, 10):
        mat = rng.uniform(40.0, 130.0, (257, m))
        w = rng.uniform(0.0, 1.0, m)
        w /= w.sum()
        got = weighted_rows(mat, w)
        want = [_fixed_order_row(list(row), list(w)) for row in mat]
        np.testing.assert_array_equal(got, want)
        cols = np.empty(257)
        gemv_cols(np.ascontiguousarray(mat.T).reshape(-1), 257, m, w, cols)
        np.testing.assert_array_equal(cols, got)


def test_weighted_rows_refuses_mismatched_shapes() -> None:
    with pytest.raises(ValueError, match="do not match"):
        weighted_rows(np.ones((3, 4)), np.ones(3))


def test_bayes_episodes_do_not_read_the_blas_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    # Today's reference: where ``@`` differs from the fixed order (another BLAS kernel), the
    # navigators must not notice. Stand in for such a kernel by breaking ``@`` for the filter.
    spec = EpisodeSpec(agent=make_agent("bayes-ptx"), **CELLS["toy-stop-radius"])
    params = spec.kernel_params()
    rng = episode_rng(3, 0)
    table, site = spec.draw_channel(rng)
    before, _ = run_python_episode(spec, spec.agent, params, table, site, rng)

    class _NoMatmul(np.ndarray):
        def __matmul__(self, other: object) -> object:
            raise AssertionError("the filter used @")

    real_log10 = np.log10
    monkeypatch.setattr("rfseek.agents.bayes.np.log10", lambda x: real_log10(x).view(_NoMatmul))
    rng = episode_rng(3, 0)
    table, site = spec.draw_channel(rng)
    after, _ = run_python_episode(spec, spec.agent, params, table, site, rng)
    assert _same(before, after)


def test_pairwise_sum_matches_numpy_sum() -> None:
    rng = np.random.default_rng(1)
    for n in [*range(1, 300), 3100, 9000, 65537]:
        x = np.exp(rng.uniform(-30.0, 0.0, n))
        assert pairwise_sum(x, 0, n) == x.sum()


def test_numpy_loops_called_from_numba_match_the_ufuncs() -> None:
    rng = np.random.default_rng(2)
    loops = ufunc_loops()
    for n in (1, 7, 8, 9, 31, 3100, 24_800):
        x = rng.uniform(1e-3, 1e4, n)
        y = rng.uniform(-50.0, 50.0, n)
        for which, ufunc in ((LOOP_LOG10, np.log10), (LOOP_LOG, np.log)):
            out = np.empty(n)
            ufunc1(loops, which, x, out, n)
            np.testing.assert_array_equal(out, ufunc(x))
        for which, ufunc in ((LOOP_EXP, np.exp), (LOOP_NDTR, special.ndtr)):
            out = np.empty(n)
            ufunc1(loops, which, -np.abs(y), out, n)
            np.testing.assert_array_equal(out, ufunc(-np.abs(y)))
        out = np.empty(n)
        ufunc2(loops, LOOP_HYPOT, x, y, out, n)
        np.testing.assert_array_equal(out, np.hypot(x, y))


def test_saturation_holds_here() -> None:
    # Where this fails, log_posterior evaluates exp and ndtr on every hypothesis.
    assert saturation_holds()


@pytest.mark.parametrize("estimate_p_tx", [False, True])
def test_log_posterior_saturated_equals_every_element_evaluated(estimate_p_tx: bool) -> None:
    rng = np.random.default_rng(6)
    loops = ufunc_loops()
    n_h = 3100
    log_prior = np.log(np.full(n_h, 1.0 / n_h))
    work = np.empty(4 * n_h)
    for s0, spread in ((0.0, 1.0), (0.02, 5.0), (3.0, 40.0), (40.0, 400.0)):
        # s1/s0 spread over and beyond the P_tx range: saturated and unsaturated hypotheses
        s1 = s0 * rng.normal(0.0, spread, n_h)
        s2 = s1 * s1 / max(s0, 1e-9) + rng.uniform(0.0, 50.0 * spread, n_h)
        full, cut = np.empty(n_h), np.empty(n_h)
        args = (loops, s0, s1, s2, log_prior, estimate_p_tx, 3.0, -20.0, 20.0, work)
        log_posterior(*args, full, False)
        log_posterior(*args, cut, True)
        np.testing.assert_array_equal(cut, full)
        if s0 > 1.0:  # both sides of the cuts were taken
            underflow = full - full.max() < -746.0
            assert underflow.any() and not underflow.all()
            z_high = (20.0 - s1 / s0) * np.sqrt(s0)
            assert (z_high >= 9.0).any() and (z_high < 9.0).any()


@pytest.mark.parametrize("estimate_p_tx", [False, True])
def test_hypothesis_log_p_is_bayes_navigators_arithmetic_bit_for_bit(estimate_p_tx: bool) -> None:
    """The per-hypothesis terms every compiled caller shares are ``BayesNavigator
    .log_posterior``'s NumPy expressions before the normaliser, on any subset, saturated
    or not."""
    rng = np.random.default_rng(9)
    loops = ufunc_loops()
    n_h = 3100
    log_prior = np.log(rng.dirichlet(np.ones(n_h)))
    lo, hi, p_tx = -20.0, 20.0, 3.0
    for s0, spread in ((0.0, 1.0), (0.02, 5.0), (3.0, 40.0), (40.0, 400.0)):
        s1 = s0 * rng.normal(0.0, spread, n_h)
        s2 = s1 * s1 / max(s0, 1e-9) + rng.uniform(0.0, 50.0 * spread, n_h)
        if s0 == 0.0:
            log_l = np.zeros_like(s1)
        elif estimate_p_tx:  # BayesNavigator.log_posterior, line for line
            m = s1 / s0
            s = 1.0 / math.sqrt(s0)
            mass = special.ndtr((hi - m) / s) - special.ndtr((lo - m) / s)
            log_l = -0.5 * (s2 - s1 * m) + np.log(np.maximum(mass, 1e-300))
        else:
            log_l = -0.5 * (s2 - 2.0 * p_tx * s1 + p_tx * p_tx * s0)
        expected = log_l + log_prior
        for index in (np.arange(n_h), np.sort(rng.choice(n_h, 257, replace=False))):
            k = index.shape[0]
            for saturate in (False, True):
                got = np.full(n_h, np.nan)
                hypothesis_log_p(
                    loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx, lo, hi, index, k,
                    saturate, np.empty(2 * k), got,
                )  # fmt: skip
                np.testing.assert_array_equal(got[:k], expected[index])


@pytest.mark.parametrize("estimate_p_tx", [False, True])
def test_map_hypothesis_is_the_argmax_of_the_log_posterior(estimate_p_tx: bool) -> None:
    rng = np.random.default_rng(7)
    loops = ufunc_loops()
    n_h = 3100
    log_prior = np.log(rng.dirichlet(np.ones(n_h)))
    work = np.empty(6 * n_h)
    pruned = 0
    states = ((0.0, 1.0, 1.0), (0.02, 5.0, 1.0), (3.0, 40.0, 50.0), (40.0, 400.0, 5000.0),
              (400.0, 10.0, 1e5), (5.0, 3.0, 1e-3))  # (S0, spread of S1/S0, misfit)  # fmt: skip
    for s0, spread, fit in states:
        for rep in range(6):
            s1 = s0 * rng.normal(0.0, spread, n_h)
            s2 = s1 * s1 / max(s0, 1e-9) + rng.exponential(fit, n_h)
            s2[rng.integers(0, n_h, 3)] = s1[:3] ** 2 / max(s0, 1e-9)  # near-ties at the top
            prior = log_prior.copy()
            if rep % 2:  # a twin of the best: no unique maximum, the normalised evaluation
                full = np.empty(n_h)
                log_posterior(loops, s0, s1, s2, prior, estimate_p_tx, 3.0, -20.0, 20.0, work,
                              full, True)  # fmt: skip
                top, twin = int(np.argmax(full)), int(rng.integers(0, n_h))
                s1[twin], s2[twin], prior[twin] = s1[top], s2[top], prior[top]
            full, fast = np.empty(n_h), np.full(n_h, np.nan)
            args = (loops, s0, s1, s2, prior, estimate_p_tx, 3.0, -20.0, 20.0, work)
            log_posterior(*args, full, True)
            best = map_hypothesis(*args, fast, True)
            assert best == int(np.argmax(full))
            if not estimate_p_tx or s0 == 0.0 or np.isnan(fast).all():
                continue  # the unique maximum by a margin: no normaliser computed
            kept = np.isfinite(fast)
            np.testing.assert_array_equal(fast[kept], full[kept])
            assert (full[~kept] < full.max() - 746.0).all()
            pruned += int((~kept).sum())
    assert pruned > 0 or not estimate_p_tx  # the cut was taken


@pytest.mark.parametrize("estimate_p_tx", [False, True])
def test_map_hypothesis_resolves_ties_and_near_ties_as_argmax(estimate_p_tx: bool) -> None:
    """Equal priors (the grid's equal blocks) and equal or almost equal statistics: the
    first of the tied maxima, as ``np.argmax`` of the normalised log posterior gives."""
    rng = np.random.default_rng(8)
    loops = ufunc_loops()
    n_h = 500
    log_prior = np.log(np.full(n_h, 1.0 / n_h))
    log_prior[::7] = np.log(0.5 / n_h)
    work = np.empty(6 * n_h)
    unique = tied = 0
    for s0 in (0.0, 0.3, 4.0, 60.0):
        for nudge in (0.0, 1e-14, 1e-11, 1e-6, 1e-2, 3.0):
            s1 = s0 * rng.normal(0.0, 4.0, n_h)
            s2 = s1 * s1 / max(s0, 1e-9) + rng.exponential(20.0, n_h)
            lead = int(rng.integers(0, n_h))
            s2[lead] = s1[lead] ** 2 / max(s0, 1e-9)  # a clear leader...
            twin = int(rng.integers(0, n_h))
            s1[twin], s2[twin] = s1[lead], s2[lead] * (1.0 + nudge) + nudge  # ...and a twin
            log_prior[twin] = log_prior[lead]
            full, out = np.empty(n_h), np.empty(n_h)
            args = (loops, s0, s1, s2, log_prior, estimate_p_tx, 3.0, -20.0, 20.0, work)
            log_posterior(*args, full, True)
            best = map_hypothesis(*args, out, True)
            assert best == int(np.argmax(full)), (s0, nudge)
            tops = int((full == full.max()).sum())
            unique += tops == 1
            tied += tops > 1
    assert unique > 0 and tied > 0


def test_compiled_runner_covers_every_parameter_of_texplore() -> None:
    agent = TexploreAgent(
        states="table1", n_trees=3, sample_prob=0.8, reward_bound_db=2.0, n_rollouts=20,
        max_depth=4, refit_every=3, memory=12, min_leaf=1,
    )  # fmt: skip
    spec = EpisodeSpec(agent=agent, **CELLS["corridor"])
    params = spec.kernel_params()
    runner = compiled_runner(spec)
    assert runner is not None
    for i in range(3):
        rng = episode_rng(5, i)
        table, site = spec.draw_channel(rng)
        python, _ = run_python_episode(spec, agent, params, table, site, rng)
        rng = episode_rng(5, i)
        table, site = spec.draw_channel(rng)
        assert _same(python, EpisodeOutcome._make(runner(params, table, site, rng)))
        assert python.epochs > agent.memory  # the memory overflowed


@pytest.mark.parametrize("stop_rule", [False, True])
def test_heading_free_matches_heading_moves(stop_rule: bool) -> None:
    plan = builtin_map("office-120x75")
    walls = np.ascontiguousarray(plan.walls)
    rng = np.random.default_rng(0)
    height_m, width_m = walls.shape[0] * plan.cell_m, walls.shape[1] * plan.cell_m
    for _ in range(300):
        x, y = rng.uniform(0.0, width_m), rng.uniform(0.0, height_m)
        step_m = float(rng.uniform(0.2, 4.0))
        feasible, _, _ = heading_moves(
            walls, plan.cell_m, x, y, step_m, stop_rule=stop_rule, stop_margin_m=0.05
        )
        got = [heading_free(walls, plan.cell_m, x, y, step_m, stop_rule, 0.05, a) for a in range(8)]
        assert got == feasible.tolist()


def test_bayes_loop_computes_missing_fields_as_scipy_and_caches_them() -> None:
    from scipy.sparse import csgraph

    from rfseek.world import distance

    spec = EpisodeSpec(agent=make_agent("bayes-ptx"), **CELLS["toy-stop-radius"])
    runner = compiled_runner(spec)
    assert runner is not None
    plan = spec.navigator_view.grid
    cache = distance._GEODESIC_FIELDS
    saved = dict(cache._items)
    cache._items.clear()
    cache.nbytes = 0
    try:
        rng = episode_rng(5, 0)
        table, site = spec.draw_channel(rng)
        runner(spec.kernel_params(), table, site, rng)
        fields = {key[1]: value for key, value in cache._items.items() if key[0] == plan}
        assert len(fields) >= 2  # the first target's field and at least one more
        graph = distance.free_cell_graph(plan)
        for target, field in fields.items():
            assert not field.flags.writeable
            ref = csgraph.dijkstra(graph, directed=False, indices=target)
            assert np.array_equal(field.view(np.int64), ref.view(np.int64))
    finally:
        cache._items.clear()
        cache._items.update(saved)
        cache.nbytes = sum(v.nbytes for v in saved.values())


def test_leg_caches_outlive_a_batch_and_keep_within_their_bound() -> None:
    from rfseek.engine.navloop import LegCaches, leg_cache

    def filled(n_hypotheses: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        legs = leg_cache(n_hypotheses)
        legs[1][-1] = legs[0].shape[0]  # every slot used
        return legs

    one = sum(a.nbytes for a in leg_cache(100))
    pool = LegCaches(max_bytes=2 * one)
    a = pool.take(1, 100)
    b = pool.take(1, 100)  # none idle: a second, fresh cache
    assert a[0] is not b[0]
    a[1][-1] = a[0].shape[0]  # as if an episode had filled it
    pool.give(1, a)
    assert pool.nbytes == one  # a full cache counts its table, keys and values
    pool.give(1, b)
    assert pool.nbytes == one + b[1].nbytes  # an empty one only its table
    assert pool.take(1, 100)[0] is b[0]  # an idle cache of the key is handed out again
    b[1][-1] = b[0].shape[0]
    pool.give(1, b)
    pool.give(2, filled(100))  # over the bound: key 1's oldest idle cache goes
    assert pool.nbytes == 2 * one
    assert pool.take(1, 100)[0] is b[0]
    assert pool.take(1, 100)[0] is not a[0]  # a was dropped: fresh


def test_bayes_batch_after_another_reads_their_legs_and_matches_python_loop() -> None:
    """A second batch of a cell starts with the legs of the first (the pool), same results."""
    spec = EpisodeSpec(agent=make_agent("bayes"), **CELLS["toy-stop-radius"])
    params = spec.kernel_params()
    first = run_batch(spec, 3, seed=12, workers=1)
    again = run_batch(spec, 3, seed=12, workers=1)  # every leg now in a cache
    for i in range(3):
        rng = episode_rng(12, i)
        table, site = spec.draw_channel(rng)
        python = run_python_episode(spec, spec.agent, params, table, site, rng)[0]
        for result in (first, again):
            assert result.time_s[i] == python.time_s and result.epochs[i] == python.epochs
            assert result.final_distance_m[i] == python.final_distance_m
