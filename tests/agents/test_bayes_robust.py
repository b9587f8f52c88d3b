"""The robust Bayesian localizer and the map-free mode of the Bayesian navigators."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rfseek.agents import BayesAgent, RobustBayesAgent, WallGrid, make_agent
from rfseek.agents.base import EpochResult
from rfseek.agents.bayes import BayesNavigator, fade_stats_db
from rfseek.agents.bayes_robust import RobustBayesNavigator, entropy_nats, walls_to_points
from rfseek.engine import EpisodeSpec, run_batch
from rfseek.errors import ConfigError
from rfseek.radio import Channel
from rfseek.radio.pathloss import PathLoss
from rfseek.world import FloorPlan, builtin_map, count_crossings
from rfseek.world.distance import geodesic_field
from rfseek.world.geometry import HEADING_UX, HEADING_UY

from .test_bayes import assert_flies_free_space, assert_repeats_exactly

TOY = builtin_map("toy")
ROOMS = builtin_map("office-rooms-120x75")
INH = Channel(pathloss=PathLoss(model="3gpp-38.901-inh"))


def test_robust_agent_validates_and_registers() -> None:
    assert make_agent("bayes-robust") == RobustBayesAgent()
    assert make_agent("bayes-robust-nomap").label == "bayes-robust-nomap"
    assert make_agent("bayes-nomap").label == "bayes-nomap"
    assert make_agent("bayes-nomap") == BayesAgent(map_known=False)
    lo, hi = RobustBayesAgent().p0_range_dbm  # P_tx 0..23 dBm, PL(4 m) 47..57 dB
    assert (lo, hi) == (0.0 - 57.0, 23.0 - 47.0)
    with pytest.raises(ConfigError, match="exponents"):
        RobustBayesAgent(exponents=())
    with pytest.raises(ConfigError, match="wall_losses_db"):
        RobustBayesAgent(wall_losses_db=(-1.0,))
    with pytest.raises(ConfigError, match="intercept_range_db"):
        RobustBayesAgent(intercept_range_db=(50.0, 40.0))
    with pytest.raises(ConfigError, match="shadowing_corr_m"):
        RobustBayesAgent(shadowing_corr_m=0.0)
    with pytest.raises(ConfigError, match="reference_m"):
        RobustBayesAgent(reference_m=-1.0)
    with pytest.raises(ConfigError, match="planner"):
        RobustBayesAgent(planner="mean")
    for name in ("plan_samples", "resample_epochs"):
        with pytest.raises(ConfigError, match=name):
            RobustBayesAgent(**{name: 0})


def test_walls_to_points_matches_count_crossings() -> None:
    rng = np.random.default_rng(4)
    free = np.argwhere(~ROOMS.walls)
    pick = free[rng.choice(free.shape[0], 40, replace=False)]
    px = (pick[:, 1] + 0.5) * ROOMS.cell_m
    py = (pick[:, 0] + 0.5) * ROOMS.cell_m
    x, y = ROOMS.start_m
    got = walls_to_points(ROOMS.walls.astype(np.uint8), ROOMS.cell_m, x, y, px, py)
    # Any material counts as one (the view has none): the plan with every wall heavy.
    heavy = FloorPlan("heavy", ROOMS.walls, ROOMS.cell_m, ROOMS.start_m, ROOMS.source_m)
    pts = zip(px, py, strict=True)
    want = [count_crossings(heavy, a, b, source_m=(x, y)).sum() for a, b in pts]
    np.testing.assert_array_equal(got, want)
    assert got.max() > 0


@pytest.mark.parametrize("agent", [RobustBayesAgent(), RobustBayesAgent(map_known=False)])
def test_robust_finds_the_source_on_toy(agent: RobustBayesAgent) -> None:
    spec = EpisodeSpec(plan=TOY, agent=agent, speed_mps=1.0, window_s=1.0, t_max_s=400.0)
    r = run_batch(spec, 6, seed=2)
    assert r.success.mean() >= 5 / 6
    assert_flies_free_space(spec, 0)


@pytest.mark.slow
def test_robust_finds_the_source_in_office_rooms_realistic_channel() -> None:
    spec = EpisodeSpec(plan=ROOMS, agent=RobustBayesAgent(), channel=INH, speed_mps=2.0,
                       window_s=1.0, success="radius", t_max_s=600.0)  # fmt: skip
    r = run_batch(spec, 3, seed=0, workers=1)
    assert r.success.sum() >= 1, r.final_distance_m


def test_robust_reaches_the_source_on_the_realistic_world() -> None:
    """Regression guard on the realistic preset's world (office rooms, 3GPP InH, correlated
    shadowing, radius rule) at v = 4 m/s, T_S = 1 s, T_max = 90 s (2.15× the oracle; was
    100 s before the committed-goal planner, which takes 80 and 67 s): with the MAP planner and
    the wide priors of the first design it fails both episodes within 100 s."""
    spec = EpisodeSpec(plan=ROOMS, agent=RobustBayesAgent(), channel=INH, speed_mps=4.0,
                       window_s=1.0, success="radius", t_max_s=90.0)  # fmt: skip
    r = run_batch(spec, 2, seed=7, workers=1)
    assert r.success.all(), r.final_distance_m


def test_robust_expected_planner_descends_the_mean_distance_of_its_draws() -> None:
    """The ``expected`` planner's field is the mean geodesic distance to the posterior's
    draws (a point mass: exactly the MAP planner's field), re-drawn only every few epochs."""
    agent = RobustBayesAgent(planner="expected", resample_epochs=3)
    view = EpisodeSpec(plan=TOY, agent=agent).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    field = nav.goal_field(rng)
    free = ~np.isinf(field)
    assert free.sum() == (~TOY.walls).sum()
    assert nav.goal_field(rng) is field  # not re-drawn within resample_epochs
    nav.epochs += 3
    assert nav.goal_field(rng) is not field
    # All posterior mass on one hypothesis: every draw is it, the field is the MAP's.
    nav.s0[:], nav.s1[:], nav.s2[:] = 1.0, 0.0, 1e6
    nav.s2[5, :] = 0.0
    nav.epochs += 3
    want = dataclasses.replace(agent, planner="map").navigator(view, np.random.default_rng(0))
    want.s0, want.s1, want.s2 = nav.s0, nav.s1, nav.s2
    np.testing.assert_allclose(nav.goal_field(rng), want.goal_field(rng))
    assert int(np.argmin(nav.goal_field(rng))) == int(nav.grid.cell_index[5])


@pytest.mark.parametrize("agent", [RobustBayesAgent(), BayesAgent(map_known=False)])
def test_robust_and_nomap_repeat_exactly(agent: RobustBayesAgent | BayesAgent) -> None:
    assert_repeats_exactly(agent)


def _result(nav: BayesNavigator, chosen: int, flown: int, step_m: float, rss: float) -> EpochResult:
    x = nav.x_m + step_m * HEADING_UX[flown]
    y = nav.y_m + step_m * HEADING_UY[flown]
    return EpochResult(time_s=0.0, x_m=x, y_m=y, heading_chosen=chosen, heading_flown=flown,
                       flown_m=step_m, redraws=int(chosen != flown), rss_avg_dbm=rss, state=0,
                       reward_db=0.0, samples_dbm=np.zeros(1), first=False)  # fmt: skip


@pytest.mark.parametrize("agent", [BayesAgent(map_known=False), RobustBayesAgent(map_known=False)])
def test_nomap_never_reads_the_walls(agent: BayesAgent | RobustBayesAgent) -> None:
    """The same readings give the same choices with the real walls and with none at all."""
    view = EpisodeSpec(plan=ROOMS, agent=agent, channel=INH, speed_mps=2.0).navigator_view
    blank = dataclasses.replace(view, grid=WallGrid(np.zeros(ROOMS.shape, bool), ROOMS.cell_m))
    navs = [agent.navigator(v, np.random.default_rng(0)) for v in (view, blank)]
    rngs = [np.random.default_rng(9), np.random.default_rng(9)]
    heading = 0
    for k in range(25):
        rss = -100.0 + 0.3 * k
        chosen = []
        for nav, rng in zip(navs, rngs, strict=True):
            nav.observe(_result(nav, heading, heading, view.step_m, rss), rng)
            chosen.append(nav.choose(rng))
        assert chosen[0] == chosen[1]
        heading = chosen[0]
        np.testing.assert_array_equal(navs[0].walls, navs[1].walls)
    assert not navs[0].walls.any()  # nothing learned: nothing was blocked


def test_nomap_learns_a_wall_from_a_blocked_heading() -> None:
    agent = BayesAgent(map_known=False, learn_walls="first")
    view = EpisodeSpec(plan=TOY, agent=agent).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    x0, y0 = nav.x_m, nav.y_m
    nav.observe(_result(nav, 0, 2, view.step_m, -60.0), np.random.default_rng(0))
    learned = np.argwhere(nav.walls)
    assert learned.shape[0] == 1
    iy, ix = learned[0]
    # The first cell east of the start that the UAV had not flown through.
    cell = view.cell_m
    assert iy == int(y0 / cell)
    assert ix > int(x0 / cell)
    assert not nav.walls[int(nav.y_m / cell), int(nav.x_m / cell)]  # where it flew: free
    robust = RobustBayesAgent(map_known=False).navigator(view, np.random.default_rng(0))
    assert not robust.walls.any()


def test_nomap_run_learning_marks_the_blocked_leg_and_clears_what_it_flies_through() -> None:
    agent = BayesAgent(map_known=False)  # learn_walls = "run", the default
    assert agent.learn_walls == "run"
    view = EpisodeSpec(plan=TOY, agent=agent, speed_mps=2.0).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    x0, y0 = nav.x_m, nav.y_m
    cell = view.cell_m
    # Chose east (0), flew north (2): every cell of the east leg not flown through is marked.
    nav.observe(_result(nav, 0, 2, view.step_m, -60.0), np.random.default_rng(0))
    east = [(int(y0 / cell), int((x0 + t) / cell)) for t in np.linspace(0.0, view.step_m, 33)]
    want = {c for c in east if c != (int(y0 / cell), int(x0 / cell))}
    assert {tuple(c) for c in np.argwhere(nav.walls)} == want
    assert len(want) > 1  # more than the first cell, unlike learn_walls = "first"
    first = BayesAgent(map_known=False, learn_walls="first").navigator(
        view, np.random.default_rng(0)
    )
    first.observe(_result(first, 0, 2, view.step_m, -60.0), np.random.default_rng(0))
    assert np.argwhere(first.walls).shape[0] == 1
    # Back south, then east through the marked cells: they were free after all.
    nav.observe(_result(nav, 6, 6, view.step_m, -60.0), np.random.default_rng(0))
    nav.observe(_result(nav, 0, 0, view.step_m, -60.0), np.random.default_rng(0))
    assert not nav.walls.any()
    with pytest.raises(ConfigError, match="learn_walls"):
        BayesAgent(learn_walls="all")


def _point_masses(nav: RobustBayesNavigator, masses: dict[int, float]) -> None:
    """Put the posterior's mass on a few hypotheses (relative weights, before the prior)."""
    nav.s0[:] = 1.0
    nav.s1[:] = 0.0
    nav.s2[:] = 1e6
    for k, w in masses.items():
        nav.s2[k, :] = -2.0 * (np.log(w) - nav.grid.log_prior[k])


def test_robust_commit_planner_keeps_its_goal_until_another_scores_switch_ratio_more() -> None:
    # The disc holds the hypothesis alone.
    agent = RobustBayesAgent(goal_radius_m=0.25, planner="commit")
    view = EpisodeSpec(plan=TOY, agent=agent).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    here = geodesic_field(nav.plan, nav._cell_at(nav.x_m, nav.y_m))
    dist = here[nav.grid.cell_index]
    near, far = (int(k) for k in np.argsort(dist)[[10, -10]])
    d0 = agent.travel_offset_m
    ratio = (dist[far] + d0) / (dist[near] + d0)  # mass ratio at which both score the same
    _point_masses(nav, {near: 1.0, far: 0.9 * ratio})
    field = nav.goal_field(rng)
    np.testing.assert_array_equal(field, geodesic_field(nav.plan, int(nav.grid.cell_index[near])))
    # The far one now scores more, but less than switch_ratio times more: the goal stays.
    _point_masses(nav, {near: 1.0, far: 1.3 * ratio})
    assert nav._goal == near
    np.testing.assert_array_equal(nav.goal_field(rng), field)
    _point_masses(nav, {near: 1.0, far: 1.6 * ratio})
    far_field = nav.goal_field(rng)
    assert nav._goal == far
    far_cell = int(nav.grid.cell_index[far])
    np.testing.assert_array_equal(far_field, geodesic_field(nav.plan, far_cell))
    with pytest.raises(ConfigError, match="switch_ratio"):
        RobustBayesAgent(switch_ratio=0.5)
    with pytest.raises(ConfigError, match="travel_offset_m"):
        RobustBayesAgent(travel_offset_m=0.0)


def test_robust_commit_planner_goes_for_a_far_mode_with_more_mass() -> None:
    """With the default D0 (50 m) a mode four times as far as another (10 m against 40 m of
    flight) wins with 1.5 times its mass, as M / (D + D0) says: (40 + 50) / (10 + 50) = 1.5
    (D0 = 20 m, the previous default, asked for 2.3 times: the UAV went for small near
    modes, the tuning of docs/model.md §4.9)."""
    # The disc holds the hypothesis alone.
    agent = RobustBayesAgent(goal_radius_m=0.25, planner="commit")
    assert agent.travel_offset_m == 50.0
    view = EpisodeSpec(plan=ROOMS, agent=agent).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    here = geodesic_field(nav.plan, nav._cell_at(nav.x_m, nav.y_m))
    dist = here[nav.grid.cell_index]
    near = int(np.argmin(np.abs(dist - 10.0)))
    far = int(np.argmin(np.abs(dist - 4.0 * dist[near])))
    d0 = agent.travel_offset_m
    ratio = (dist[far] + d0) / (dist[near] + d0)
    assert 1.45 < ratio < 1.55
    _point_masses(nav, {near: 1.0, far: 1.1 * ratio})
    nav.goal_field(np.random.default_rng(1))
    assert nav._goal == far
    # The previous default keeps the near mode at that mass ratio.
    old = RobustBayesAgent(goal_radius_m=0.25, travel_offset_m=20.0, planner="commit")
    nav = old.navigator(view, np.random.default_rng(0))
    _point_masses(nav, {near: 1.0, far: 1.1 * ratio})
    nav.goal_field(np.random.default_rng(1))
    assert nav._goal == near


def test_robust_los_hypotheses_take_the_los_exponent() -> None:
    """A hypothesis with no wall to the leg's middle is scored on the LOS line (n_LOS), one
    behind a wall on the NLOS line plus its wall loss; a repeated reading at the same place
    counts half."""
    agent = RobustBayesAgent(exponents=(4.0,), los_exponents=(2.0,), wall_losses_db=(3.0,),
                             shadowing_db=0.0, path_points=1)  # fmt: skip
    view = EpisodeSpec(plan=ROOMS, agent=agent, channel=INH, speed_mps=2.0).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    x0, y0 = nav.x_m, nav.y_m
    r = _result(nav, 2, 2, view.step_m, -80.0)  # north
    (px,), (py,), _ = nav._path(x0, y0, r)  # path_points = 1: one point on the leg
    nav.observe(r, np.random.default_rng(0))
    walls = nav._walls_from(x0, y0 + 0.5 * view.step_m)
    d = np.maximum(np.hypot(nav.grid.xy_m[:, 0] - px, nav.grid.xy_m[:, 1] - py), 1.0)
    log_d = np.log10(d / agent.reference_m)
    n_eff = min(float(view.n_samples), 1.0 + view.step_m / nav.decorrelation_m)
    bias, fade_sd = fade_stats_db(view.channel, n_eff)
    w = 1.0 / (fade_sd**2 + agent.model_sigma_db**2)
    want = np.where(walls == 0, 20.0 * log_d, 40.0 * log_d + 3.0 * walls) - 80.0 - bias
    np.testing.assert_allclose(nav.s1[:, 0] / w, want, atol=1e-9)
    assert (walls == 0).any() and (walls > 0).any()
    s2 = nav.s2.copy()
    nav.x_m, nav.y_m = x0, y0  # the same leg again: the same place, weight 1/2
    nav.observe(_result(nav, 2, 2, view.step_m, -80.0), np.random.default_rng(0))
    np.testing.assert_allclose(nav.s2 - s2, 0.5 * s2, rtol=1e-9)


def test_robust_searched_hypotheses_are_refuted_under_the_radius_rule_only() -> None:
    """A leg flown without success refutes every hypothesis whose block lies within r_v of
    its samples (and no other); the committed goal, once searched, is abandoned. Under the
    paper's rule (s = 1 ends the episode) passing near a hypothesis refutes nothing."""
    agent = RobustBayesAgent()
    spec = EpisodeSpec(plan=TOY, agent=agent, success="radius", success_radius_m=3.0)
    view = spec.navigator_view
    assert view.success_radius_m == 3.0
    nav = agent.navigator(view, np.random.default_rng(0))
    x0, y0 = nav.x_m, nav.y_m
    goal = int(np.argmin(np.hypot(nav.grid.xy_m[:, 0] - x0, nav.grid.xy_m[:, 1] - y0)))
    nav._goal = goal
    r = _result(nav, 0, 0, view.step_m, -60.0)  # east
    nav.observe(r, np.random.default_rng(0))
    # Brute force: a fine lattice of every block's free points against every sample.
    spacing = view.step_m / view.n_samples
    samples = np.arange(1, view.n_samples + 1) * spacing
    sx, sy = x0 + samples, np.full_like(samples, y0)
    nx = TOY.walls.shape[1]
    iy, ix = np.nonzero(~TOY.walls)
    block = nav.grid.block_of_cell[iy * nx + ix]
    covered = np.ones(nav.grid.xy_m.shape[0], dtype=bool)
    for fx in (0.0, 0.5, 1.0):
        for fy in (0.0, 0.5, 1.0):
            px, py = (ix + fx) * TOY.cell_m, (iy + fy) * TOY.cell_m
            d2 = ((px[:, None] - sx) ** 2 + (py[:, None] - sy) ** 2).min(axis=1)
            far = np.bincount(block, weights=d2 > 3.0**2, minlength=covered.shape[0]) > 0
            covered &= ~far
    searched = nav._searched
    assert searched[goal] and not (searched & ~covered).any()  # sound: never too many
    p = nav.posterior()
    assert (p[searched] == 0.0).all() and p.sum() == pytest.approx(1.0)
    nav.goal_field(np.random.default_rng(1))
    assert nav._goal is not None and not searched[nav._goal]  # the searched goal was left
    state_view = EpisodeSpec(plan=TOY, agent=agent).navigator_view
    assert state_view.success_radius_m is None
    paper = agent.navigator(state_view, np.random.default_rng(0))
    paper.observe(_result(paper, 0, 0, state_view.step_m, -60.0), np.random.default_rng(0))
    assert not paper._searched.any()
    off = RobustBayesAgent(exclude_searched=False).navigator(view, np.random.default_rng(0))
    off.observe(_result(off, 0, 0, view.step_m, -60.0), np.random.default_rng(0))
    assert not off._searched.any()


def test_robust_info_planner_flies_to_the_most_informative_point_while_spread() -> None:
    """Two equal modes far apart: a reading near one tells them apart, one between them does
    not. With distance made irrelevant (D0 huge) the information phase flies to the reading
    point of most information, which lies near a mode; once one disc holds ``info_mass`` of
    the mass, the committed goal takes over (the mode itself)."""
    agent = RobustBayesAgent(
        goal_radius_m=0.25, travel_offset_m=1e9, info_mass=0.9, planner="info", info_worth=0.0
    )
    assert RobustBayesAgent().planner == "info"  # the default since session 9
    view = EpisodeSpec(plan=TOY, agent=agent).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    xy = nav.grid.xy_m
    west = int(np.argmin(np.hypot(xy[:, 0] - 2.0, xy[:, 1] - 9.0)))
    east = int(np.argmin(np.hypot(xy[:, 0] - 18.0, xy[:, 1] - 9.0)))
    _point_masses(nav, {west: 1.0, east: 1.0})
    info = nav.information(nav.posterior())
    points = nav._info_tables()[0]
    assert info.shape == points.shape
    assert (info >= 0.0).all() and info.max() <= math.log(2.0) + 1e-3  # at most one bit
    d_west = np.hypot(*(xy[points] - xy[west]).T)
    d_east = np.hypot(*(xy[points] - xy[east]).T)
    middle = int(np.argmin(np.abs(d_west - d_east) + 0.01 * d_west))
    assert info[middle] < 0.2 * info.max()  # both modes predict about the same level there
    best = int(np.argmax(info))
    assert min(d_west[best], d_east[best]) < 4.0
    field = nav.goal_field(np.random.default_rng(1))
    assert nav._info_goal == best
    want = geodesic_field(nav.plan, int(nav.grid.cell_index[points[best]]))
    np.testing.assert_array_equal(field, want)
    # Concentrated: the committed goal (the mode), not a reading point.
    _point_masses(nav, {west: 1.0})
    field = nav.goal_field(np.random.default_rng(1))
    assert nav._goal == west and nav._info_goal is None
    np.testing.assert_array_equal(field, geodesic_field(nav.plan, int(nav.grid.cell_index[west])))


def test_robust_info_planner_never_returns_to_a_point_read() -> None:
    """A leg flown within ``info_read_m`` of a reading point reads it (its shadowing is then
    known): it is never a goal again, and with every point read the committed goal flies."""
    agent = RobustBayesAgent(
        goal_radius_m=0.25, travel_offset_m=1e9, info_mass=0.9, planner="info", info_worth=0.0
    )
    view = EpisodeSpec(plan=TOY, agent=agent).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    points = nav._info_tables()[0]
    xy = nav.grid.xy_m
    assert nav._info_read is not None and not nav._info_read.any()
    nav.observe(_result(nav, 0, 0, view.step_m, -70.0), np.random.default_rng(0))
    leg_end = np.array([nav.x_m, nav.y_m])
    read = nav._info_read.copy()
    near = np.hypot(*(xy[points] - leg_end).T) <= agent.info_read_m
    assert read[near].all() and read.any() and not read.all()
    west = int(np.argmin(np.hypot(xy[:, 0] - 2.0, xy[:, 1] - 9.0)))
    east = int(np.argmin(np.hypot(xy[:, 0] - 18.0, xy[:, 1] - 9.0)))
    _point_masses(nav, {west: 1.0, east: 1.0})
    nav.goal_field(np.random.default_rng(1))
    assert nav._info_goal is not None and not read[nav._info_goal]
    nav._info_read[:] = True
    nav.goal_field(np.random.default_rng(1))
    assert nav._info_goal is None and nav._goal in (west, east)
    with pytest.raises(ConfigError, match="info_mass"):
        RobustBayesAgent(info_mass=1.5)
    with pytest.raises(ConfigError, match="info_spacing_m"):
        RobustBayesAgent(info_spacing_m=0.0)


def _look_rule(nav: RobustBayesNavigator) -> tuple[float, float, int]:
    """(the best reading point's mass gain per metre, the committed goal's score, that point)
    as ``_info_point`` weighs them (session 8's rule, docs/model.md §4.9)."""
    params = nav.params
    p = nav.posterior()
    found = nav._disc @ p
    here = geodesic_field(nav.plan, nav._cell_at(nav.x_m, nav.y_m))
    points = nav._info_tables()[0]
    info = nav.information(p)
    dist = here[nav.grid.cell_index[points]]
    best = int(np.argmax(info / (dist + params.travel_offset_m)))
    gain = found.max() * math.expm1(info[best]) / (dist[best] + params.travel_offset_m)
    commit = float(np.max(found / (here[nav.grid.cell_index] + params.travel_offset_m)))
    return float(gain), commit, best


def test_robust_info_planner_commits_when_looking_does_not_pay() -> None:
    """Two equal modes: one reading tells at most one bit (I ≤ log 2), which at most doubles
    the densest disc's mass, so with distance made irrelevant the look is never worth more
    than committing: the committed goal flies although no disc holds ``info_mass``. Without
    the rule (``info_worth`` 0, session 7's) the same posterior sends the UAV to look."""
    agent = RobustBayesAgent(goal_radius_m=0.25, travel_offset_m=1e9, info_mass=0.9, planner="info")
    assert agent.info_worth == 1.0
    view = EpisodeSpec(plan=TOY, agent=agent).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    xy = nav.grid.xy_m
    west = int(np.argmin(np.hypot(xy[:, 0] - 2.0, xy[:, 1] - 9.0)))
    east = int(np.argmin(np.hypot(xy[:, 0] - 18.0, xy[:, 1] - 9.0)))
    _point_masses(nav, {west: 1.0, east: 1.0})
    gain, commit, _ = _look_rule(nav)
    assert 0.0 < gain < commit
    nav.goal_field(np.random.default_rng(1))
    assert nav._info_goal is None and nav._goal in (west, east)
    old = dataclasses.replace(agent, info_worth=0.0).navigator(view, np.random.default_rng(0))
    _point_masses(old, {west: 1.0, east: 1.0})
    old.goal_field(np.random.default_rng(1))
    assert old._info_goal is not None and old._goal is None
    with pytest.raises(ConfigError, match="info_worth"):
        RobustBayesAgent(info_worth=-1.0)


def test_robust_info_planner_looks_while_a_reading_pays_for_its_detour() -> None:
    """Many equal modes spread over the floor: a reading splits them into several levels
    (I > log 2: without shadowing the levels differ by more than the reading's spread), worth
    more per metre than any one mode; the UAV flies to the reading point. Shrinking every mode
    but one towards nothing makes committing win again."""
    agent = RobustBayesAgent(
        goal_radius_m=0.25, travel_offset_m=1e9, info_mass=0.9, planner="info",
        shadowing_db=0.0, model_sigma_db=0.1,
    )  # fmt: skip
    view = EpisodeSpec(plan=TOY, agent=agent).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    xy = nav.grid.xy_m
    spots = ((2.0, 2.0), (2.0, 16.0), (10.0, 9.0), (18.0, 2.0), (18.0, 16.0))
    picks = [int(np.argmin(np.hypot(xy[:, 0] - x, xy[:, 1] - y))) for x, y in spots]
    _point_masses(nav, dict.fromkeys(picks, 1.0))
    gain, commit, best = _look_rule(nav)
    assert gain > commit and nav.information(nav.posterior()).max() > math.log(2.0)
    nav.goal_field(np.random.default_rng(1))
    assert nav._info_goal == best and nav._goal is None
    _point_masses(nav, {picks[0]: 1.0} | dict.fromkeys(picks[1:], 1e-4))
    gain, commit, _ = _look_rule(nav)
    assert gain < commit
    nav.goal_field(np.random.default_rng(1))
    assert nav._info_goal is None and nav._goal == picks[0]


def test_robust_info_planner_repeats_exactly() -> None:
    assert_repeats_exactly(RobustBayesAgent(planner="info", info_after_nats=0.0))


def test_robust_info_planner_waits_for_the_readings_to_move_the_posterior() -> None:
    """``info_after_nats`` Δ: on the flat prior (no reading yet) the committed goal flies; the
    information phase opens once the entropy has fallen Δ below the prior's, and stays open.
    Five equal modes (which send the UAV to look: the test above) with Δ just above their
    entropy drop commit, with Δ just below it look."""
    base = RobustBayesAgent(
        goal_radius_m=0.25, travel_offset_m=1e9, info_mass=0.9, planner="info",
        shadowing_db=0.0, model_sigma_db=0.1, info_after_nats=0.0,
    )  # fmt: skip
    assert RobustBayesAgent().info_after_nats == 0.5  # the default since session 9
    view = EpisodeSpec(plan=TOY, agent=base).navigator_view
    probe = base.navigator(view, np.random.default_rng(0))
    xy = probe.grid.xy_m
    spots = ((2.0, 2.0), (2.0, 16.0), (10.0, 9.0), (18.0, 2.0), (18.0, 16.0))
    picks = [int(np.argmin(np.hypot(xy[:, 0] - x, xy[:, 1] - y))) for x, y in spots]
    prior = np.exp(probe.grid.log_prior)
    drop = entropy_nats(prior / prior.sum()) - math.log(5.0)  # five equal modes
    assert drop > 1.0
    for delta, looks in ((drop + 0.05, False), (drop - 0.05, True)):
        agent = dataclasses.replace(base, info_after_nats=delta)
        nav = agent.navigator(view, np.random.default_rng(0))
        nav.goal_field(np.random.default_rng(1))  # flat: commit
        assert nav._info_goal is None and nav._goal is not None and not nav._info_open
        _point_masses(nav, dict.fromkeys(picks, 1.0))
        nav.goal_field(np.random.default_rng(1))
        assert (nav._info_goal is not None) is looks and nav._info_open is looks
    # Once open it stays open: back on a flatter posterior (two of the modes), it still looks.
    _point_masses(nav, dict.fromkeys(picks[:2], 1.0) | dict.fromkeys(picks[2:], 0.5))
    nav.goal_field(np.random.default_rng(1))
    assert nav._info_open and nav._info_goal is not None
    with pytest.raises(ConfigError, match="info_after_nats"):
        RobustBayesAgent(info_after_nats=-0.5)


def test_robust_commit_planner_repeats_exactly() -> None:
    assert_repeats_exactly(RobustBayesAgent(planner="commit"))
