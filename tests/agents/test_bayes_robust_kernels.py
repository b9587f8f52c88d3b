"""bayes-robust's likelihood: the compiled kernels, the heavy tail and the censored epochs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate, special, stats

from rfseek.agents import RobustBayesAgent
from rfseek.agents._robust_kernels import (
    candidate_information,
    fold_censored,
    fold_reading,
    log_likelihood,
    ndtr,
)
from rfseek.agents.base import EpochResult
from rfseek.agents.bayes_robust import RobustBayesNavigator
from rfseek.engine import EpisodeSpec
from rfseek.errors import ConfigError
from rfseek.radio import Channel
from rfseek.radio.pathloss import PathLoss
from rfseek.world import builtin_map
from rfseek.world.geometry import HEADING_UX, HEADING_UY

ROOMS = builtin_map("office-rooms-120x75")
INH_S95 = Channel(pathloss=PathLoss(model="3gpp-38.901-inh"), sensitivity_dbm=-95.0)
LO, HI = -57.0, -24.0


def _one(value: float) -> np.ndarray:
    return np.full((1, 1), value)


def _fold(stats_: dict[str, np.ndarray], y_db: float, rho: float, var: float, dof: float,
          weight: float = 1.0) -> None:  # fmt: skip
    zero = np.zeros((1, 1))
    fold_reading(
        stats_["s0"], stats_["s1"], stats_["s2"], stats_["extra"], stats_["prev"], zero,
        np.zeros(1, np.int64), np.full(1, -1, np.int64), np.zeros(1), np.zeros(1), y_db, rho,
        weight / var, var, weight, dof, LO, HI,
    )  # fmt: skip


def _fresh() -> dict[str, np.ndarray]:
    return {name: np.zeros((1, 1)) for name in ("s0", "s1", "s2", "extra", "prev")}


def test_robust_kernel_ndtr_matches_scipy() -> None:
    for x in np.linspace(-40.0, 40.0, 801):
        assert ndtr(float(x)) == pytest.approx(float(special.ndtr(x)), rel=1e-12, abs=1e-300)


def test_robust_kernel_log_likelihood_integrates_p0_exactly() -> None:
    """One triple: log L = log ∫ over the uniform P0 prior of the Gaussian readings (up to the
    constant the filter drops), by quadrature; two triples: their log-sum-exp."""
    st = _fresh()
    readings = [-40.0, -43.0, -38.5]
    var = 9.0
    for y in readings:
        _fold(st, y, 0.0, var, 0.0)
    out = np.empty(1)
    log_likelihood(st["s0"], st["s1"], st["s2"], st["extra"], LO, HI, True, np.empty((1, 1)), out)
    quad, _ = integrate.quad(
        lambda p0: math.exp(-0.5 * sum((y - p0) ** 2 for y in readings) / var), LO, HI
    )
    # The filter drops the constant log √(2π/S0) of the Gaussian integral.
    want = math.log(quad) - 0.5 * math.log(2.0 * math.pi / st["s0"][0, 0])
    assert out[0] == pytest.approx(want, abs=1e-5)
    # Two triples (K = 1, J = 2), the second shifted by 6 dB: log-sum-exp of both.
    two = {name: np.repeat(arr, 2, axis=1) for name, arr in st.items()}
    two["s1"][0, 1] += 6.0 * two["s0"][0, 1]  # as if every residual were 6 dB higher
    two["s2"][0, 1] = st["s2"][0, 0] + 12.0 * st["s1"][0, 0] + 36.0 * st["s0"][0, 0]
    one = np.empty(1)
    shifted = {name: arr[:, 1:].copy() for name, arr in two.items()}
    log_likelihood(shifted["s0"], shifted["s1"], shifted["s2"], shifted["extra"], LO, HI,
                   True, np.empty((1, 1)), one)  # fmt: skip
    both = np.empty(1)
    log_likelihood(two["s0"], two["s1"], two["s2"], two["extra"], LO, HI, True,
                   np.empty((1, 2)), both)  # fmt: skip
    assert both[0] == pytest.approx(float(np.logaddexp(out[0], one[0])), abs=1e-5)


def test_robust_student_t_fold_is_tangent_to_the_t_log_density() -> None:
    """At the P0 estimate the folded quadratic plus ``extra`` is the Student-t log-density
    of the innovation (up to its constant), and an outlier costs log(1 + z²/ν)·(ν+1)/2, not
    z²/2: one reading cannot pin the posterior."""
    dof, var = 4.0, 4.0
    st = _fresh()
    _fold(st, -40.0, 0.0, var, dof)  # the first reading: fits exactly (z = 0)
    assert st["extra"][0, 0] == pytest.approx(0.0)
    p0 = st["s1"][0, 0] / st["s0"][0, 0]
    assert p0 == pytest.approx(-40.0)
    before = {name: arr.copy() for name, arr in st.items()}
    y = -40.0 + 10.0 * math.sqrt(var)  # an outlier: z = 10
    _fold(st, y, 0.0, var, dof)
    d_quad = -0.5 * ((st["s2"] - before["s2"]) - 2.0 * p0 * (st["s1"] - before["s1"])
                     + p0 * p0 * (st["s0"] - before["s0"]))[0, 0]  # fmt: skip
    got = d_quad + (st["extra"] - before["extra"])[0, 0]
    z2 = 100.0
    want = -0.5 * (dof + 1.0) * math.log1p(z2 / dof)
    assert got == pytest.approx(want, rel=1e-12)
    # The same as scipy's t log-density, less its value at 0.
    t = stats.t(df=dof)
    assert got == pytest.approx(t.logpdf(10.0) - t.logpdf(0.0), rel=1e-12)
    gauss = _fresh()
    _fold(gauss, -40.0, 0.0, var, 0.0)
    g_before = gauss["s2"].copy(), gauss["s1"].copy(), gauss["s0"].copy()
    _fold(gauss, y, 0.0, var, 0.0)
    g_quad = -0.5 * ((gauss["s2"] - g_before[0]) - 2.0 * p0 * (gauss["s1"] - g_before[1])
                     + p0 * p0 * (gauss["s0"] - g_before[2]))[0, 0]  # fmt: skip
    assert g_quad == pytest.approx(-0.5 * z2)
    assert got > -9.0 > g_quad  # 8.1 nats against 50


def test_robust_heavy_tail_keeps_the_posterior_after_one_outlier() -> None:
    """Hypothesis A fits 8 readings exactly, B misses their trend; then one reading 30 dB
    above A's prediction that B fits: the Gaussian filter moves the mass to B, the
    Student-t one keeps it on A."""
    var = 4.0
    share = {}
    for dof in (0.0, 3.0):
        st = {name: np.zeros((2, 1)) for name in ("s0", "s1", "s2", "extra", "prev")}
        rows = (np.zeros(1, np.int64), np.full(1, -1, np.int64), np.zeros(1), np.zeros(2))

        def fold(y_db: float, loss: list[float], st: dict = st, dof: float = dof,
                 rows: tuple = rows) -> None:  # fmt: skip
            fold_reading(st["s0"], st["s1"], st["s2"], st["extra"], st["prev"],
                         np.array([loss]), *rows, y_db, 0.0, 1.0 / var, var, 1.0, dof, LO,
                         HI)  # fmt: skip

        for t in range(8):  # A: loss 2t dB, P0 = −40 dBm; B: no loss (a flat trend)
            fold(-40.0 - 2.0 * t, [2.0 * t, 0.0])
        fold(-10.0, [0.0, -37.0])  # 30 dB over A; B's residual −47 dBm: its P0
        out = np.empty(2)
        log_likelihood(st["s0"], st["s1"], st["s2"], st["extra"], LO, HI, dof == 0.0,
                       np.empty((2, 1)), out)  # fmt: skip
        share[dof] = 1.0 / (1.0 + math.exp(out[1] - out[0]))  # A's share of A + B
    assert share[3.0] > 0.95
    assert share[0.0] < 0.05


def _empty_epoch(nav: RobustBayesNavigator, heading: int, step_m: float) -> EpochResult:
    x = nav.x_m + step_m * HEADING_UX[heading]
    y = nav.y_m + step_m * HEADING_UY[heading]
    n = int(nav.view.n_samples)
    return EpochResult(time_s=0.0, x_m=x, y_m=y, heading_chosen=heading, heading_flown=heading,
                       flown_m=step_m, redraws=0, rss_avg_dbm=-95.0, state=10, reward_db=0.0,
                       samples_dbm=np.full(n, np.nan), first=False)  # fmt: skip


def test_robust_censored_empty_epoch_moves_the_posterior_away_from_near_hypotheses() -> None:
    """Nothing heard at −95 dBm: the sources near the UAV would have been heard; their share
    falls, and it falls more after a second empty epoch. Without the censored likelihood
    (``censored = False``) an empty epoch says nothing."""
    agent = RobustBayesAgent()
    view = EpisodeSpec(plan=ROOMS, agent=agent, channel=INH_S95, speed_mps=2.0).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    d = np.hypot(nav.grid.xy_m[:, 0] - nav.x_m, nav.grid.xy_m[:, 1] - nav.y_m)
    near = d < 10.0
    far = d > 60.0
    prior = nav.posterior()
    nav.observe(_empty_epoch(nav, 0, view.step_m), np.random.default_rng(0))
    one = nav.posterior()
    assert one[near].sum() < 0.5 * prior[near].sum()
    assert one[far].sum() > prior[far].sum()
    nav.observe(_empty_epoch(nav, 0, view.step_m), np.random.default_rng(0))
    two = nav.posterior()
    assert two[near].sum() < one[near].sum()
    assert nav.s0.max() == 0.0  # no reading folded: the chain of received readings is empty
    off = dataclasses.replace(agent, censored=False)
    quiet = off.navigator(view, np.random.default_rng(0))
    quiet.observe(_empty_epoch(quiet, 0, view.step_m), np.random.default_rng(0))
    np.testing.assert_allclose(quiet.posterior(), prior)


def test_robust_censored_term_matches_direct_integration() -> None:
    """log E_g[(1 − exp(−10^((c − g)/10)))^n] by Gauss–Hermite against scipy's quadrature."""
    for floor_db, p0_reading, n_lost in ((-95.0, -40.0, 3.0), (-95.0, -45.0, 1.0)):
        st = _fresh()
        _fold(st, p0_reading, 0.0, 9.0, 0.0)  # one reading: P0 ~ N(-40, 9), its prev
        extra = st["extra"].copy()
        loss = np.full((1, 1), 50.0)  # c = floor + 50 dB: the floor seen from the source
        rho, var_g = 0.5, 6.0
        fold_censored(st["s0"], st["s1"], extra, st["prev"], loss, np.zeros(1, np.int64),
                      np.full(1, -1, np.int64), np.zeros(1), np.zeros(1), floor_db, rho, var_g,
                      n_lost, 1.0, LO, HI, False)  # fmt: skip
        tabled = st["extra"].copy()
        fold_censored(st["s0"], st["s1"], tabled, st["prev"], loss, np.zeros(1, np.int64),
                      np.full(1, -1, np.int64), np.zeros(1), np.zeros(1), floor_db, rho, var_g,
                      n_lost, 1.0, LO, HI, True)  # fmt: skip
        assert tabled[0, 0] == pytest.approx(extra[0, 0], abs=1e-4)
        p0 = st["s1"][0, 0] / st["s0"][0, 0]
        mean = rho * st["prev"][0, 0] + (1.0 - rho) * p0
        sd = math.sqrt(var_g + (1.0 - rho) ** 2 / st["s0"][0, 0])
        c = floor_db + 50.0

        def integrand(g: float, c: float = c, mean: float = mean, sd: float = sd,
                      n: float = n_lost) -> float:  # fmt: skip
            lost = -math.expm1(-(10.0 ** ((c - g) / 10.0)))
            return float(stats.norm.pdf(g, mean, sd)) * lost**n

        want, _ = integrate.quad(integrand, mean - 12 * sd, mean + 12 * sd, limit=200)
        assert extra[0, 0] == pytest.approx(math.log(want), abs=0.02)


def test_robust_partial_epoch_reads_its_received_samples_only() -> None:
    """Half the samples lost: the reading counts with the fade spread of the received half
    (a wider variance than a full epoch's), and the lost half adds a censored term."""
    agent = RobustBayesAgent()
    view = EpisodeSpec(plan=ROOMS, agent=agent, channel=INH_S95, speed_mps=2.0).navigator_view
    full = agent.navigator(view, np.random.default_rng(0))
    half = agent.navigator(view, np.random.default_rng(0))
    n = int(view.n_samples)
    r = _empty_epoch(full, 0, view.step_m)
    samples = np.full(n, -90.0)
    r_full = dataclasses.replace(r, rss_avg_dbm=-90.0, samples_dbm=samples)
    samples_half = samples.copy()
    samples_half[::2] = np.nan
    r_half = dataclasses.replace(r_full, samples_dbm=samples_half)
    full.observe(r_full, np.random.default_rng(0))
    half.observe(r_half, np.random.default_rng(0))
    assert half.s0[0, 0] < full.s0[0, 0]  # fewer independent fades: less weight
    assert not np.any(full.extra) and np.any(half.extra)


def test_robust_new_options_validate() -> None:
    with pytest.raises(ConfigError, match="residual_dof"):
        RobustBayesAgent(residual_dof=-1.0)
    with pytest.raises(ConfigError, match="residual_dof"):
        RobustBayesAgent(residual_dof=math.inf)


def _mixture_information(weights: np.ndarray, mu: np.ndarray, sigma: float) -> float:
    """I = H(Σ w N(μ, σ²)) − ½ log(2πeσ²) by quadrature."""

    def density(y: float) -> float:
        return float(weights @ stats.norm.pdf(y, mu, sigma))

    def integrand(y: float) -> float:
        f = density(y)
        return -f * math.log(f) if f > 0.0 else 0.0

    lo, hi = mu.min() - 12.0 * sigma, mu.max() + 12.0 * sigma
    h, _ = integrate.quad(integrand, lo, hi, limit=400, points=list(mu))
    return h - 0.5 * math.log(2.0 * math.pi * math.e * sigma * sigma)


def test_candidate_information_is_the_mixture_information() -> None:
    """Three hypotheses, four reading points: the predicted levels (P0, exponent by LOS, wall
    loss) and the information against quadrature of the mixture's entropy; equal predictions
    give none, far-apart ones up to the weights' entropy."""
    weight = np.array([0.2, 0.3, 0.5])
    p0 = np.array([-30.0, -40.0, -35.0])
    n_nlos = np.array([3.0, 3.5, 2.8])
    n_los = np.array([2.0, 1.8, 2.0])
    wall_db = np.array([4.0, 2.0, 0.0])
    hyp = np.array([0, 2, 3])  # columns of the tables (a fourth hypothesis left out)
    log_dist = np.array(
        [[0.5, 9.0, 1.0, 0.2], [1.2, 9.0, 0.1, 1.0], [0.5, 9.0, 0.0, 0.25], [0.0, 9.0, 3.0, 6.0]],
        dtype=np.float32,
    )
    walls = np.array([[2, 0, 0, 5], [0, 7, 3, 1], [0, 0, 0, 0], [0, 0, 0, 0]], dtype=np.uint16)
    sigma = 8.0
    out = np.empty(4)
    candidate_information(weight, p0, n_nlos, n_los, wall_db, hyp, log_dist, walls, sigma, out)
    for q in range(4):
        n = np.where(walls[q, hyp] == 0, n_los, n_nlos)
        mu = p0 - 10.0 * n * log_dist[q, hyp].astype(np.float64) - wall_db * walls[q, hyp]
        assert out[q] == pytest.approx(_mixture_information(weight, mu, sigma), abs=2e-3)
    assert out[2] == pytest.approx(0.0, abs=1e-3)  # every hypothesis predicts −40 dBm
    entropy = float(-(weight @ np.log(weight)))
    assert out[3] == pytest.approx(entropy, abs=1e-3)  # −30, −94, −155 dBm: told apart
    assert 0.05 < out[0] < out[3] and 0.05 < out[1] < out[3]
