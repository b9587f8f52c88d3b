"""Readings that wait (``agents/_lazy_bayes.py``): the bounds hold, and the MAP and the
sufficient statistics are the full evaluation's, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rfseek.agents import make_agent
from rfseek.agents._compiled_bayes import (
    hypothesis_log_p,
    map_hypothesis,
    mean_pathloss_db,
    ufunc_loops,
)
from rfseek.agents._lazy_bayes import (
    LOG2_ERR,
    LOG2_POLY,
    lazy_applies,
    lazy_holds,
    lazy_map,
    lazy_reading_bounds,
    lazy_state,
    lazy_sync,
)
from rfseek.engine import EpisodeSpec
from rfseek.engine.batch import episode_rng
from rfseek.engine.navloop import _bayes_runner
from rfseek.world import builtin_map
from rfseek.world.geometry import HEADING_UX, HEADING_UY

LINES = np.array([15.3, 18.8, 15.3, 18.8, 1.0, 0.0])  # the office's free-space line
ALONG_M = np.array([0.01, 0.15, 0.29, 0.43, 0.58, 0.72, 0.86, 1.0])  # its 8 sample points
LO_DBM, HI_DBM, P_TX_DBM = -20.0, 20.0, 0.0


def test_log2_polynomial_stays_within_its_error_bound() -> None:
    """|p(t) − log2(1 + t)| < LOG2_ERR on [0, 1]: on 2^20 + 1 points, and between them by
    the slope bound of p − log2(1 + ·) (Σ k·|c_k| + 1/ln 2)."""
    t = np.linspace(0.0, 1.0, 2**20 + 1)
    poly = np.zeros_like(t)
    for c in LOG2_POLY[::-1]:
        poly = t * (c + poly)
    worst = float(np.abs(poly - np.log2(1.0 + t)).max())
    slope = sum((k + 1) * abs(c) for k, c in enumerate(LOG2_POLY)) + 1.0 / math.log(2.0)
    assert worst + slope * (t[1] - t[0]) / 2 < LOG2_ERR
    assert worst > LOG2_ERR / 4  # the bound is not vacuous


def test_lazy_applies_to_one_line_with_a_floor_only() -> None:
    assert lazy_holds()
    assert lazy_applies(LINES)
    assert not lazy_applies(np.array([15.3, 18.8, 20.0, 30.0, 1.0, 1.0]))  # two lines
    assert not lazy_applies(np.array([15.3, -1.0, 15.3, -1.0, 1.0, 0.0]))  # falling loss
    assert not lazy_applies(np.array([15.3, 18.8, 15.3, 18.8, 0.0, 0.0]))  # no floor


def _hypotheses(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A grid of hypotheses over 40 m × 30 m, with 6 twins (the same point twice): (x, y,
    (6, 2) indices of each twin pair)."""
    xs, ys = np.meshgrid(np.arange(0.5, 40.0, 1.3), np.arange(0.5, 30.0, 1.3))
    hx, hy = xs.ravel()[:n].copy(), ys.ravel()[:n].copy()
    twins = rng.choice(n, 12, replace=False).reshape(6, 2)
    hx[twins[:, 1]], hy[twins[:, 1]] = hx[twins[:, 0]], hy[twins[:, 0]]
    return hx, hy, twins


@pytest.mark.parametrize("estimate_p_tx", [False, True])
def test_reading_bounds_contain_each_hypothesis_residual_and_drop(estimate_p_tx: bool) -> None:
    """For random legs (full, short, none; points on a hypothesis, near it, far), every
    hypothesis' computed residual lies in the reading's interval, and the drop bound is
    below the drop of its exact sufficient statistics."""
    rng = np.random.default_rng(21)
    loops = ufunc_loops()
    hx, hy, _ = _hypotheses(rng, 600)
    n_h = hx.shape[0]
    work = np.empty(2 * n_h * ALONG_M.shape[0])
    pl = np.empty(n_h)
    s0, s1, s2 = 0.0, np.zeros(n_h), np.zeros(n_h)
    state = lazy_state(n_h, np.zeros(n_h))
    scratch = np.empty((5, n_h))
    inside = 0
    for step in range(300):
        a = int(rng.integers(0, 8))
        flown = float(rng.choice([0.0, 0.005, 0.3, 1.0, rng.uniform(0.0, 1.0)]))
        if step % 7 == 0:  # the leg starts on a hypothesis, or just beside one
            i = int(rng.integers(n_h))
            x0, y0 = hx[i] + rng.choice([0.0, 1e-9, 0.4]), hy[i]
        else:
            x0, y0 = rng.uniform(0.0, 40.0), rng.uniform(0.0, 30.0)
        weight, bias = float(rng.uniform(0.01, 0.2)), float(rng.normal(1.0, 0.5))
        mean = float(rng.normal(-40.0, 15.0))
        mean_pathloss_db(loops, hx, hy, ALONG_M, LINES, x0, y0, HEADING_UX[a], HEADING_UY[a],
                         flown, work, pl)  # fmt: skip
        before = s0
        s0 += weight
        drop = state[1].copy()
        r_max = lazy_reading_bounds(
            hx, hy, ALONG_M, LINES, x0, y0, a, flown, weight, bias, mean, estimate_p_tx,
            P_TX_DBM, before, s0, 2500.0, state, scratch,
        )  # fmt: skip
        resid = mean - (bias - pl)
        r_lo, r_hi = scratch[3], scratch[4]
        assert np.all(r_lo <= resid) and np.all(resid <= r_hi), step
        assert np.all(np.abs(resid) <= r_max)
        inside += int(np.sum(r_hi - r_lo < 0.05))
        if estimate_p_tx:
            q_before = s2 - s1 * (s1 / before) if before > 0 else np.zeros(n_h)
            m_before = s1 / before if before > 0 else None
        s1 += weight * resid
        s2 += weight * resid * resid
        if estimate_p_tx:
            true_drop = 0.5 * ((s2 - s1 * (s1 / s0)) - q_before)
            m_now = s1 / s0
            assert np.all(state[2] <= m_now) and np.all(m_now <= state[3])
            if m_before is not None:
                assert np.all(state[1] - drop <= true_drop + 1e-9 * (1 + np.abs(s2)))
        else:
            true_drop = 0.5 * weight * (resid - P_TX_DBM) ** 2
            assert np.all(state[1] - drop <= true_drop * (1 + 1e-12) + 1e-300)
    assert inside > 0.5 * 300 * n_h  # the intervals are narrow for most (a useful bound)


def _episode_like(
    rng: np.random.Generator, n_h: int, estimate_p_tx: bool, readings: int, src: int
) -> list[tuple[float, float, int, float, float, float, float]]:
    """Readings of a UAV flying 1 m legs towards a source at hypothesis ``src`` (x0, y0,
    heading, flown, weight, bias, mean)."""
    hx, hy, _ = _hypotheses(np.random.default_rng(5), n_h)
    loops = ufunc_loops()
    p_tx = float(rng.uniform(-15.0, 15.0)) if estimate_p_tx else P_TX_DBM
    x, y = 2.0, 2.0
    out = []
    pl = np.empty(1)
    for _ in range(readings):
        a = int(np.argmin([(hx[src] - x - HEADING_UX[h]) ** 2 + (hy[src] - y - HEADING_UY[h]) ** 2
                           for h in range(8)]))  # fmt: skip
        if rng.random() < 0.3:
            a = int(rng.integers(0, 8))
        flown = 1.0 if rng.random() < 0.9 else float(rng.uniform(0.0, 1.0))
        mean_pathloss_db(loops, hx[src : src + 1], hy[src : src + 1], ALONG_M, LINES, x, y,
                         HEADING_UX[a], HEADING_UY[a], flown, np.empty(16), pl)  # fmt: skip
        weight, bias = 1.0 / (4.0 + 1.0), 0.7
        mean = p_tx + bias - pl[0] + float(rng.normal(0.0, 2.0))
        out.append((x, y, a, flown, weight, bias, mean))
        x = min(max(x + flown * HEADING_UX[a], 0.0), 40.0)
        y = min(max(y + flown * HEADING_UY[a], 0.0), 30.0)
    return out


@pytest.mark.parametrize("estimate_p_tx", [False, True])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_lazy_map_is_map_hypothesis_and_the_statistics_the_same_bits(
    estimate_p_tx: bool, seed: int
) -> None:
    """Readings folded in at once (``map_hypothesis``) against waiting ones (``lazy_map``),
    MAP by MAP: the same index; each hypothesis brought up to date holds the very bits of
    the full evaluation, and so does every one once all are brought up to date at the end.
    The prior is random but equal on twins; with seed 1 the source is a twin (the MAP ties
    with its twin: the full evaluation)."""
    rng = np.random.default_rng(seed)
    loops = ufunc_loops()
    n_h = 500
    hx, hy, twins = _hypotheses(np.random.default_rng(5), n_h)
    log_prior = np.log(rng.dirichlet(np.ones(n_h) * 5.0))
    log_prior[twins[:, 1]] = log_prior[twins[:, 0]]
    src = int(twins[0, 0]) if seed == 1 else int(rng.integers(n_h))
    readings = _episode_like(rng, n_h, estimate_p_tx, 160, src)
    m = ALONG_M.shape[0]
    full = {"s1": np.zeros(n_h), "s2": np.zeros(n_h)}
    s1, s2 = np.zeros(n_h), np.zeros(n_h)
    s0 = 0.0
    state = lazy_state(n_h, log_prior)
    applied = np.zeros(n_h, dtype=np.int64)
    reads = np.empty((len(readings), 6))
    heading = np.empty(len(readings), dtype=np.int64)
    scratch = np.empty((5, n_h))
    replay = np.empty((2 * m + 3) * n_h)
    work, out = np.empty(6 * n_h), np.empty(n_h)
    work_full, out_full = np.empty(6 * n_h), np.empty(n_h)
    pl, leg_work = np.empty(n_h), np.empty(2 * n_h * m)
    r_max, waited, everyone_at_once = 0.0, 0, 0
    for k, (x0, y0, a, flown, weight, bias, mean) in enumerate(readings):
        mean_pathloss_db(loops, hx, hy, ALONG_M, LINES, x0, y0, HEADING_UX[a], HEADING_UY[a],
                         flown, leg_work, pl)  # fmt: skip
        for i in range(n_h):  # run_bayes_episode's own loop
            resid = mean - (bias - pl[i])
            full["s1"][i] += weight * resid
            full["s2"][i] += weight * resid * resid
        reads[k] = x0, y0, flown, weight, bias, mean
        heading[k] = a
        before = s0
        s0 += weight
        r_max = max(r_max, lazy_reading_bounds(
            hx, hy, ALONG_M, LINES, x0, y0, a, flown, weight, bias, mean, estimate_p_tx,
            P_TX_DBM, before, s0, 2500.0, state, scratch,
        ))  # fmt: skip
        expected = map_hypothesis(
            loops, s0, full["s1"], full["s2"], log_prior, estimate_p_tx, P_TX_DBM, LO_DBM,
            HI_DBM, work_full, out_full, True,
        )  # fmt: skip
        got = lazy_map(
            loops, s0, s1, s2, log_prior, estimate_p_tx, P_TX_DBM, LO_DBM, HI_DBM, work, out,
            state, applied, k + 1, r_max, reads, heading, hx, hy, ALONG_M, LINES, replay,
        )  # fmt: skip
        assert got == expected, k
        done = applied == k + 1
        np.testing.assert_array_equal(s1[done], full["s1"][done])
        np.testing.assert_array_equal(s2[done], full["s2"][done])
        waited += int(np.sum(~done))
        everyone_at_once += bool(done.all())
    share = 0.1 if seed == 1 else 0.5  # with the tie, from then on every MAP has them all
    assert waited > share * n_h * len(readings)  # many readings did wait
    assert seed != 1 or everyone_at_once > 10  # the tie took the full evaluation
    lazy_sync(loops, hx, hy, ALONG_M, LINES, reads, heading, len(readings), s1, s2, applied,
              np.arange(n_h), n_h, replay)  # fmt: skip
    np.testing.assert_array_equal(s1, full["s1"])
    np.testing.assert_array_equal(s2, full["s2"])


@pytest.mark.parametrize("estimate_p_tx", [False, True])
def test_lazy_map_upper_bounds_every_waiting_log_posterior(estimate_p_tx: bool) -> None:
    """After each MAP, every hypothesis' exact unnormalised log posterior (from the full
    statistics) lies at or below the bound ``lazy_map`` ranked it by (``work[:K]``)."""
    rng = np.random.default_rng(8)
    loops = ufunc_loops()
    n_h = 500
    hx, hy, _ = _hypotheses(np.random.default_rng(5), n_h)
    log_prior = np.full(n_h, -math.log(n_h))
    readings = _episode_like(rng, n_h, estimate_p_tx, 120, int(rng.integers(n_h)))
    m = ALONG_M.shape[0]
    f1, f2, s1, s2 = np.zeros(n_h), np.zeros(n_h), np.zeros(n_h), np.zeros(n_h)
    s0, r_max = 0.0, 0.0
    state = lazy_state(n_h, log_prior)
    applied = np.zeros(n_h, dtype=np.int64)
    reads, heading = np.empty((len(readings), 6)), np.empty(len(readings), dtype=np.int64)
    scratch, replay = np.empty((5, n_h)), np.empty((2 * m + 3) * n_h)
    work, out = np.empty(6 * n_h), np.empty(n_h)
    pl, leg_work = np.empty(n_h), np.empty(2 * n_h * m)
    for k, (x0, y0, a, flown, weight, bias, mean) in enumerate(readings):
        mean_pathloss_db(loops, hx, hy, ALONG_M, LINES, x0, y0, HEADING_UX[a], HEADING_UY[a],
                         flown, leg_work, pl)  # fmt: skip
        resid = mean - (bias - pl)
        f1 += weight * resid
        f2 += weight * resid * resid
        reads[k], heading[k] = (x0, y0, flown, weight, bias, mean), a
        before = s0
        s0 += weight
        r_max = max(r_max, lazy_reading_bounds(
            hx, hy, ALONG_M, LINES, x0, y0, a, flown, weight, bias, mean, estimate_p_tx,
            P_TX_DBM, before, s0, 2500.0, state, scratch,
        ))  # fmt: skip
        waiting = applied < k + 1
        # The bounds before this MAP (lazy_map writes them into work[:K] first).
        lazy_map(loops, s0, s1, s2, log_prior, estimate_p_tx, P_TX_DBM, LO_DBM, HI_DBM, work,
                 out, state, applied, k + 1, r_max, reads, heading, hx, hy, ALONG_M, LINES,
                 replay)  # fmt: skip
        exact = np.empty(n_h)
        hypothesis_log_p(loops, s0, f1, f2, log_prior, estimate_p_tx, P_TX_DBM, LO_DBM, HI_DBM,
                         np.arange(n_h), n_h, True, np.empty(2 * n_h), exact)  # fmt: skip
        still = waiting & (applied < k + 1)  # waited before and after this MAP
        upper = _bounds_of(state, applied, k + 1, log_prior, s0, r_max, estimate_p_tx)
        assert np.all(exact[still] <= upper[still]), k


def _bounds_of(
    state: np.ndarray, applied: np.ndarray, n_read: int, log_prior: np.ndarray, s0: float,
    r_max: float, estimate_p_tx: bool,
) -> np.ndarray:  # fmt: skip
    """``lazy_map``'s bound on each hypothesis, recomputed from its state."""
    from rfseek.agents._lazy_bayes import _upper_bounds

    upper = np.empty(log_prior.shape[0])
    scale = 1.0 + s0 * (r_max + abs(P_TX_DBM) + 1.0) ** 2
    _upper_bounds(state, applied, n_read, log_prior, scale, estimate_p_tx, LO_DBM, HI_DBM,
                  math.sqrt(s0), upper)  # fmt: skip
    return upper


@pytest.mark.parametrize("name", ["bayes", "bayes-ptx"])
def test_lazy_runner_flies_the_episodes_of_the_full_one(name: str) -> None:
    """Whole episodes on the paper's office: waiting readings or not, every outcome field
    and the generator after it alike."""
    spec = EpisodeSpec(plan=builtin_map("office-120x75"), agent=make_agent(name), t_max_s=300.0)
    params = spec.kernel_params()
    lazy, full = _bayes_runner(spec, spec.agent, True), _bayes_runner(spec, spec.agent, False)
    assert lazy is not None and full is not None
    for i in range(3):
        outs = []
        for runner in (full, lazy):
            rng = episode_rng(4, i)
            table, site = spec.draw_channel(rng)
            outs.append((runner(params, table, site, rng), rng.random()))
        assert outs[0] == outs[1], i
