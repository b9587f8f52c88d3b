"""bayes-team: the shared filters, the motion model, targets and assignment, the planner."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import pytest

from rfseek.agents import BayesAgent, NavigatorView
from rfseek.agents.base import EpochResult, Navigator
from rfseek.agents.bayes import BayesNavigator, fade_stats_db, heading_moves, hypothesis_grid
from rfseek.agents.bayes_team import (
    TEAM_AGENTS,
    BayesTeamAgent,
    BayesTeamNavigator,
    assign_targets,
    block_adjacency,
    block_spacing_m,
    diffuse,
    pick_peaks,
    plan_routes,
)
from rfseek.agents.team_base import TeamAgent, TeamEpochResult, TeamView
from rfseek.agents.view import WallGrid
from rfseek.engine import EpisodeSpec, run_one
from rfseek.engine.team import TeamSpec, run_mission, run_team_batch
from rfseek.errors import ConfigError
from rfseek.radio import Channel
from rfseek.world import builtin_map

TOY = builtin_map("toy")  # 20 m × 12 m, 0.5 m cells
OFFICE = builtin_map("office-120x75")


def _nav_view(plan: object = TOY, start_m: tuple[float, float] | None = None) -> NavigatorView:
    view = EpisodeSpec(plan=plan, agent=BayesAgent()).navigator_view  # type: ignore[arg-type]
    if start_m is None:
        return view
    return NavigatorView(
        grid=view.grid, start_m=start_m, channel=view.channel, speed_mps=view.speed_mps,
        window_s=view.window_s, n_samples=view.n_samples, obstacle_rule=view.obstacle_rule,
        stop_margin_m=view.stop_margin_m, t_max_s=view.t_max_s,
    )  # fmt: skip


def _team_view(
    starts: list[tuple[float, float]],
    n_sources: int = 1,
    *,
    plan: object = TOY,
    per_source: bool = True,
    motion: str = "still",
) -> TeamView:
    return TeamView(
        uavs=tuple(_nav_view(plan, s) for s in starts),
        n_sources=n_sources,
        per_source=per_source,
        source_motion=motion,
        walk_speed_mps=(0.5, 1.4) if motion == "walk" else None,
    )


def _model_reading_dbm(
    view: NavigatorView,
    x0: float,
    y0: float,
    heading: int,
    flown_m: float,
    source_m: tuple[float, float],
    rng: np.random.Generator,
) -> float:
    """A window average drawn from the model: P_tx − PL̄ + b + Normal(0, σ) (σ of n_eff)."""
    ch = view.channel
    along = np.linspace(flown_m / 8.0, flown_m, 8)
    ux, uy = np.cos(heading * np.pi / 4.0), np.sin(heading * np.pi / 4.0)
    d = np.hypot(x0 + along * ux - source_m[0], y0 + along * uy - source_m[1])
    n_eff = min(float(view.n_samples), 1.0 + flown_m / (0.5 * ch.fading.wavelength_m))
    bias, sd = fade_stats_db(ch, n_eff)
    noise = rng.normal(0.0, float(np.hypot(sd, 1.0)))
    return float(ch.p_tx_dbm - ch.pathloss.loss_db(d).mean() + bias + noise)


def _fly(
    view: TeamView,
    sources: list[tuple[float, float]],
    epochs: int,
    seed: int,
    nav: BayesTeamNavigator | None = None,
    found: npt.NDArray[np.bool_] | None = None,
) -> BayesTeamNavigator:
    """Random feasible legs for every UAV, readings of every source under the model."""
    rng = np.random.default_rng(seed)
    nav = nav or BayesTeamAgent().team_navigator(view, rng)
    k = view.n_uavs
    xy = np.array([u.start_m for u in view.uavs])
    walls = np.asarray(view.uavs[0].walls)
    for epoch in range(epochs):
        heading = np.empty(k, dtype=np.int64)
        rss = np.empty((k, len(sources)))
        end = xy.copy()
        for i, uav in enumerate(view.uavs):
            ok, ex, ey = heading_moves(
                walls, uav.cell_m, xy[i, 0], xy[i, 1], uav.step_m,
                stop_rule=False, stop_margin_m=0.0,
            )  # fmt: skip
            heading[i] = int(rng.choice(np.flatnonzero(ok)))
            end[i] = ex[heading[i]], ey[heading[i]]
            for m, src in enumerate(sources):
                rss[i, m] = _model_reading_dbm(
                    uav, xy[i, 0], xy[i, 1], int(heading[i]), uav.step_m, src, rng
                )
        nav.observe(
            TeamEpochResult(
                time_s=float(epoch + 1),
                x_m=end[:, 0].copy(),
                y_m=end[:, 1].copy(),
                heading_chosen=heading,
                heading_flown=heading,
                flown_m=np.full(k, view.uavs[0].step_m),
                rss_avg_dbm=rss,
                samples_dbm=rss[:, :, None].copy(),
                found=np.zeros(len(sources), dtype=np.bool_) if found is None else found,
                first=epoch == 0,
            ),
            rng,
        )
        xy = end
    return nav


def _mass_near(
    nav: BayesTeamNavigator, source: int, at_m: tuple[float, float], r_m: float
) -> float:
    post = nav.filters[source].posterior()
    d = np.hypot(nav.grid.xy_m[:, 0] - at_m[0], nav.grid.xy_m[:, 1] - at_m[1])
    return float(post[d <= r_m].sum())


# -- the record ---------------------------------------------------------------------------


def test_bayes_team_agent_is_a_team_agent_with_bayes_defaults() -> None:
    agent = TEAM_AGENTS["bayes-team"]
    assert isinstance(agent, TeamAgent)
    assert agent.label == "bayes-team"
    assert (agent.grid_m, agent.model_sigma_db) == (
        BayesAgent().grid_m,
        BayesAgent().model_sigma_db,
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"grid_m": 0.0}, "grid_m"),
        ({"hold_epochs": 0}, "hold_epochs"),
        ({"hold_epochs": 1.5}, "hold_epochs"),
        ({"min_peak_mass": 1.0}, "min_peak_mass"),
        ({"suppression_radius_m": -1.0}, "suppression_radius_m"),
        ({"path_speed_mps": 0.0}, "path_speed_mps"),
        ({"assignment": "nearest"}, "assignment"),
        ({"reach_m": -1.0}, "reach_m"),
        ({"first_epoch": "ahead"}, "first_epoch"),
    ],
)
def test_bayes_team_agent_refuses_bad_parameters(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        BayesTeamAgent(**kwargs)  # type: ignore[arg-type]


def test_bayes_team_refuses_summed_readings_of_several_sources() -> None:
    view = _team_view([TOY.start_m], 2, per_source=False)
    with pytest.raises(ConfigError, match="summed readings of 2 sources"):
        BayesTeamAgent().team_navigator(view, np.random.default_rng(0))
    one = _team_view([TOY.start_m], 1, per_source=False)  # one source: the sum is exact
    assert isinstance(
        BayesTeamAgent().team_navigator(one, np.random.default_rng(0)), BayesTeamNavigator
    )


def test_bayes_team_refuses_uavs_with_different_channel_models() -> None:
    view = _nav_view()
    other = EpisodeSpec(plan=TOY, agent=BayesAgent(), channel=Channel(p_tx_dbm=5.0)).navigator_view
    team = TeamView(uavs=(view, other), n_sources=1, per_source=True, source_motion="still",
                    walk_speed_mps=None)  # fmt: skip
    with pytest.raises(ConfigError, match="same floor plan and channel model"):
        BayesTeamAgent().team_navigator(team, np.random.default_rng(0))


# -- the shared filter --------------------------------------------------------------------


def test_posterior_concentrates_on_the_source() -> None:
    source = (15.0, 8.0)
    masses = [
        _mass_near(
            _fly(_team_view([TOY.start_m, (10.25, 2.25)]), [source], 15, seed), 0, source, 3.0
        )
        for seed in range(10)
    ]
    assert np.mean(np.asarray(masses) > 0.5) >= 0.8, masses


def test_two_uavs_concentrate_the_posterior_faster_than_one() -> None:
    source = (15.0, 8.0)
    one, two = [], []
    for seed in range(12):
        one.append(_mass_near(_fly(_team_view([TOY.start_m]), [source], 5, seed), 0, source, 3.0))
        two.append(
            _mass_near(
                _fly(_team_view([TOY.start_m, (10.25, 2.25)]), [source], 5, seed), 0, source, 3.0
            )
        )
    assert np.median(two) > np.median(one) + 0.1, (one, two)


def test_each_source_posterior_follows_its_own_readings() -> None:
    sources = [(3.0, 9.0), (17.0, 3.0)]
    nav = _fly(_team_view([TOY.start_m, (10.25, 6.25)], 2), sources, 15, seed=3)
    for m, src in enumerate(sources):
        xy = nav.grid.xy_m[int(np.argmax(nav.filters[m].posterior()))]
        assert np.hypot(*(xy - np.asarray(src))) < 3.0
    beliefs = nav.belief()
    assert len(beliefs) == 2
    assert beliefs[0].shape == (nav.grid.xy_m.shape[0], 3)
    assert beliefs[1][:, 2].sum() == pytest.approx(1.0)


# -- one UAV, one still source: bayes to the last bit --------------------------------------


@dataclass(eq=False)
class _SoloTeam:
    """A one-UAV ``bayes-team`` as a single-UAV Python agent (to fly it in today's engine);
    it keeps the team navigators it makes."""

    inner: BayesTeamAgent
    made: list[BayesTeamNavigator] = field(default_factory=list)

    @property
    def label(self) -> str:
        return "solo-team"

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> Navigator:
        team = TeamView(uavs=(view,), n_sources=1, per_source=True, source_motion="still",
                        walk_speed_mps=None)  # fmt: skip
        self.made.append(self.inner.team_navigator(team, rng))
        return _SoloNavigator(self.made[-1])


@dataclass(eq=False)
class _CaptureBayes:
    """``bayes``, keeping the navigators it makes."""

    inner: BayesAgent
    made: list[BayesNavigator] = field(default_factory=list)

    @property
    def label(self) -> str:
        return "bayes"

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> Navigator:
        self.made.append(self.inner.navigator(view, rng))
        return self.made[-1]


class _SoloNavigator(Navigator):
    def __init__(self, team: BayesTeamNavigator) -> None:
        self.team = team

    def choose(self, rng: np.random.Generator) -> int:
        return int(self.team.choose(rng)[0])

    def observe(self, result: EpochResult, rng: np.random.Generator) -> None:
        one = np.array
        self.team.observe(
            TeamEpochResult(
                time_s=result.time_s,
                x_m=one([result.x_m]),
                y_m=one([result.y_m]),
                heading_chosen=one([result.heading_chosen]),
                heading_flown=one([result.heading_flown]),
                flown_m=one([result.flown_m]),
                rss_avg_dbm=one([[result.rss_avg_dbm]]),
                samples_dbm=result.samples_dbm[None, None, :],
                found=one([False]),
                first=result.first,
            ),
            rng,
        )


@pytest.mark.parametrize("plan", [TOY, OFFICE], ids=["toy", "office"])
def test_one_uav_flies_exactly_as_bayes(plan: object) -> None:
    common = {"plan": plan, "speed_mps": 1.0, "window_s": 1.0, "t_max_s": 60.0}
    for seed in range(3):
        bayes, team = _CaptureBayes(BayesAgent()), _SoloTeam(BayesTeamAgent())
        _, ref = run_one(EpisodeSpec(agent=bayes, **common), seed)  # type: ignore[arg-type]
        _, got = run_one(EpisodeSpec(agent=team, **common), seed)  # type: ignore[arg-type]
        for name in ("heading_chosen", "x_m", "y_m", "rss_avg_dbm"):
            np.testing.assert_array_equal(got.column(name), ref.column(name))
        # The same posterior to the last bit, not only the same flight.
        np.testing.assert_array_equal(
            team.made[0].filters[0].posterior(), bayes.made[0].posterior()
        )


# -- targets and assignment ---------------------------------------------------------------


def _peaked(nav: BayesTeamNavigator, source: int, points: list[tuple[float, float]]) -> None:
    """Give a source's filter a posterior of equal narrow peaks at ``points`` (a test hook)."""
    xy = nav.grid.xy_m
    log_w = np.full(xy.shape[0], -50.0)
    for x, y in points:
        log_w = np.maximum(log_w, -0.5 * ((xy[:, 0] - x) ** 2 + (xy[:, 1] - y) ** 2))
    f = nav.filters[source]
    f.moving = True
    f.log_w = log_w


def test_pick_peaks_returns_separated_modes_map_first() -> None:
    grid = hypothesis_grid(TOY, 1.0)
    xy = grid.xy_m
    log_p = np.maximum(-0.5 * np.hypot(xy[:, 0] - 3, xy[:, 1] - 3) ** 2,
                       -0.5 * np.hypot(xy[:, 0] - 16, xy[:, 1] - 9) ** 2 - 0.1)  # fmt: skip
    log_p -= np.log(np.exp(log_p).sum())
    peaks = pick_peaks(log_p, xy, 4, 5.0, 1e-3)
    assert peaks[0][0] == int(np.argmax(log_p))
    assert len(peaks) == 2  # the rest of the mass is below 1e-3
    (a, ma), (b, mb) = peaks
    assert np.hypot(*(xy[a] - xy[b])) > 5.0
    assert ma > mb > 0.3


def test_assign_targets_pairs_by_travel_cost_and_shares_leftovers() -> None:
    cost = np.array([[1.0, 9.0], [8.0, 2.0], [3.0, 4.0]])
    assert assign_targets(cost[:2]).tolist() == [0, 1]
    assert assign_targets(cost[::-1][1:]).tolist() == [1, 0]
    # Three UAVs, two targets: the third joins its cheapest; an unreachable cost is avoided.
    assert assign_targets(cost).tolist() == [0, 1, 0]
    assert assign_targets(np.array([[np.inf, 5.0], [1.0, 2.0]])).tolist() == [1, 0]


def test_plan_routes_minimises_the_latest_arrival_not_the_sum() -> None:
    # UAV 0 is 10 m from source 0, 20 m from source 1; UAV 1 is 12 m from 0, 40 m from 1.
    cost = np.array([[10.0, 20.0], [12.0, 40.0]])
    far = np.full((2, 2), 100.0)
    # Sum: 0→0, 1→1 costs 50, 0→1, 1→0 costs 32, the makespan 20 against 40.
    assert plan_routes(cost, far) == [[1], [0]]
    assert assign_targets(cost).tolist() == [1, 0]  # here the sum agrees
    # Where they differ: the sum's 1 + 30 = 31 < 15 + 20 = 35, the makespan's 20 < 30.
    cost = np.array([[1.0, 20.0], [15.0, 30.0]])
    assert assign_targets(cost).tolist() == [0, 1]
    assert plan_routes(cost, far) == [[1], [0]]


def test_plan_routes_sends_one_uav_to_two_sources_in_turn_when_that_is_sooner() -> None:
    # Sources 0 and 1 are 2 m apart and 5 m from UAV 0; UAV 1 is 50 m from both.
    cost = np.array([[5.0, 5.0], [50.0, 50.0]])
    between = np.array([[0.0, 2.0], [2.0, 0.0]])
    routes = plan_routes(cost, between)
    assert sorted(routes[0]) == [0, 1] and routes[1] == []
    # An unreachable source goes last; the greedy rule beyond the search limit agrees here.
    big = np.full((70, 2), 50.0)
    big[0] = 5.0
    assert sorted(plan_routes(big, between)[0]) == [0, 1]
    far = np.array([[0.0, 100.0], [100.0, 0.0]])
    assert plan_routes(np.array([[np.inf, 3.0], [4.0, np.inf]]), far) == [[1], [0]]


@pytest.mark.slow
def test_makespan_routes_beat_the_sum_on_the_office() -> None:
    """Four spread UAVs, three still victims (tuning seed 1, not the study's 0): the routes'
    median time is below the old sum rule's, and no mission is slower by more than 10 s."""
    spec = EpisodeSpec(plan=OFFICE, agent=BayesAgent(), t_max_s=600.0)
    times = {}
    for rule in ("makespan", "sum"):
        team = TeamSpec(
            episode=spec, n_uavs=4, n_sources=3, start_rule="spread",
            agent=BayesTeamAgent(assignment=rule),
        )  # fmt: skip
        times[rule] = run_team_batch(team, 12, seed=1, workers=1).time_s
    assert np.median(times["makespan"]) < np.median(times["sum"])
    assert np.all(times["makespan"] <= times["sum"] + 10.0)


def test_two_uavs_two_separated_modes_one_each() -> None:
    view = _team_view([(2.25, 2.25), (17.75, 9.75)])
    nav = BayesTeamAgent().team_navigator(view, np.random.default_rng(0))
    _peaked(nav, 0, [(16.0, 9.0), (3.0, 3.0)])
    assigned = nav.assignment()
    assert assigned is not None
    xy = nav.grid.xy_m
    assert np.hypot(*(xy[assigned[0][1]] - (3.0, 3.0))) < 1.0  # the near mode for each
    assert np.hypot(*(xy[assigned[1][1]] - (16.0, 9.0))) < 1.0


def test_four_uavs_one_source_fly_to_distinct_targets() -> None:
    starts = [OFFICE.start_m, (10.25, 2.25), (18.25, 2.25), (2.25, 10.25)]
    view = _team_view(starts, plan=OFFICE)
    nav = _fly(view, [OFFICE.source_m], 2, seed=1)  # an early posterior with several modes
    assigned = nav.assignment()
    assert assigned is not None
    hyps = [h for _, h in assigned]
    assert len(set(hyps)) == 4
    xy = nav.grid.xy_m[hyps]
    gaps = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    assert gaps[~np.eye(4, dtype=bool)].min() > BayesTeamAgent().suppression_radius_m
    assert int(np.argmax(nav.filters[0].log_posterior())) in hyps  # the MAP is one of them


def test_found_sources_drop_out_and_uavs_reassign() -> None:
    sources = [(3.0, 9.0), (17.0, 3.0)]
    view = _team_view([TOY.start_m, (10.25, 6.25)], 2)
    nav = _fly(view, sources, 10, seed=2)
    before = nav.assignment()
    assert before is not None and {m for m, _ in before} == {0, 1}
    found = np.array([True, False])
    nav = _fly(view, sources, 1, seed=5, nav=nav, found=found)
    after = nav.assignment()
    assert after is not None and {m for m, _ in after} == {1}
    frozen = nav.filters[0].posterior().copy()
    _fly(view, sources, 2, seed=6, nav=nav, found=found)
    np.testing.assert_array_equal(nav.filters[0].posterior(), frozen)  # no more updates
    nav = _fly(view, sources, 1, seed=7, nav=nav, found=np.array([True, True]))
    assert nav.assignment() is None
    assert nav.choose(np.random.default_rng(0)).shape == (2,)


def test_assignment_is_held_unless_its_target_moves() -> None:
    view = _team_view([(2.25, 2.25), (17.75, 9.75)])
    nav = BayesTeamAgent(hold_epochs=3).team_navigator(view, np.random.default_rng(0))
    _peaked(nav, 0, [(16.0, 9.0), (3.0, 3.0)])
    first = nav.assignment()
    assert first is not None
    # The UAVs swap places: a fresh assignment would swap targets; the held one does not.
    nav.x_m, nav.y_m = nav.x_m[::-1].copy(), nav.y_m[::-1].copy()
    assert nav.assignment() == first
    # A mode jumps farther than retarget_m: re-assign at once.
    _peaked(nav, 0, [(16.0, 9.0), (9.0, 9.0)])
    moved = nav.assignment()
    assert moved is not None and moved != first
    # Held for hold_epochs at most, then re-solved by cost.
    nav2 = BayesTeamAgent(hold_epochs=1).team_navigator(view, np.random.default_rng(0))
    _peaked(nav2, 0, [(16.0, 9.0), (3.0, 3.0)])
    a = nav2.assignment()
    nav2.x_m, nav2.y_m = nav2.x_m[::-1].copy(), nav2.y_m[::-1].copy()
    b = nav2.assignment()
    assert a is not None and b is not None and a == b[::-1]


# -- moving sources: the diffusion step ---------------------------------------------------


def test_diffusion_conserves_mass_and_spreads_at_the_walk_rate() -> None:
    plan = WallGrid(np.zeros((80, 80), dtype=np.bool_), 0.5)  # 40 m × 40 m, no walls
    grid = hypothesis_grid(plan, 1.0)
    adj = block_adjacency(plan, 1.0)
    p = np.zeros(grid.xy_m.shape[0])
    centre = int(np.argmin(np.hypot(*(grid.xy_m - 20.0).T)))
    p[centre] = 1.0
    out = diffuse(p, adj, block_spacing_m(plan, 1.0), 3.0)
    assert out.sum() == pytest.approx(1.0, abs=1e-12)
    assert out.min() >= 0.0
    dx = grid.xy_m[:, 0] - grid.xy_m[centre, 0]
    assert float(np.sqrt((out * dx * dx).sum())) == pytest.approx(3.0, rel=1e-6)


def test_diffusion_never_puts_mass_in_walls_or_across_them() -> None:
    walls = np.zeros((40, 40), dtype=np.bool_)  # 20 m × 20 m
    walls[:, 20] = True  # a wall down the middle, one door at the north end
    walls[36:, 20] = False
    walls[0, :] = walls[-1, :] = walls[:, 0] = walls[:, -1] = True
    plan = WallGrid(walls, 0.5)
    grid = hypothesis_grid(plan, 1.0)
    assert not walls.ravel()[grid.cell_index].any()  # every hypothesis lies in free space
    p = np.zeros(grid.xy_m.shape[0])
    p[int(np.argmin(np.hypot(grid.xy_m[:, 0] - 9.25, grid.xy_m[:, 1] - 3.0)))] = 1.0
    out = diffuse(p, block_adjacency(plan, 1.0), block_spacing_m(plan, 1.0), 2.0)
    assert out.sum() == pytest.approx(1.0, abs=1e-12)
    east = grid.xy_m[:, 0] > 10.0
    assert out[east].sum() < 1e-12  # 2 m of spread does not cross the wall (door 15 m away)


def test_walking_sources_diffuse_still_ones_do_not() -> None:
    source = (15.0, 8.0)
    still = _fly(_team_view([TOY.start_m], 1), [source], 8, seed=3)
    walk = _fly(_team_view([TOY.start_m], 1, motion="walk"), [source], 8, seed=3)
    for nav in (still, walk):
        assert nav.filters[0].posterior().sum() == pytest.approx(1.0)
    assert not still.filters[0].moving and walk.filters[0].moving
    assert walk.source_speed_mps == 1.4
    # The motion model keeps the walker's posterior wider than the still source's.
    assert _mass_near(walk, 0, source, 3.0) < _mass_near(still, 0, source, 3.0)
    assert _mass_near(walk, 0, source, 3.0) > 0.1


# -- the first epoch ----------------------------------------------------------------------


def _share_gains(nav: BayesTeamNavigator, k: int) -> npt.NDArray[np.float64]:
    """(8,) what each heading of UAV k from its start gains [m] on the free-space distance to
    the hypothesis nearest the prior centroid of its share of the floor (worked by hand;
    −inf where infeasible)."""
    from rfseek.world.distance import field_at, geodesic_field

    cells = nav.grid.cell_index
    uavs = nav.view.uavs
    starts = [nav._cell_at(float(u.start_m[0]), float(u.start_m[1])) for u in uavs]
    dist = np.stack([geodesic_field(nav.plan, c)[cells] for c in starts])
    mine = np.flatnonzero(np.argmin(dist, axis=0) == k)
    w = np.exp(nav.grid.log_prior[mine])
    centre = (w / w.sum()) @ nav.grid.xy_m[mine]
    goal = int(cells[mine[np.argmin(np.hypot(*(nav.grid.xy_m[mine] - centre).T))]])
    field = geodesic_field(nav.plan, goal)
    walls = np.asarray(nav.plan.walls)
    x, y = uavs[k].start_m
    ok, ex, ey = heading_moves(
        walls, uavs[k].cell_m, x, y, uavs[k].step_m, stop_rule=False, stop_margin_m=0.0
    )
    here = field_at(field, walls.shape, nav.plan.cell_m, np.array([x]), np.array([y]))[0]
    gains = np.full(8, -np.inf)
    gains[ok] = here - field_at(field, walls.shape, nav.plan.cell_m, ex[ok], ey[ok])
    return gains


@pytest.mark.parametrize("rule", ["entry", "spread"])
def test_first_epoch_prior_flies_each_uav_toward_its_share_of_the_floor(rule: str) -> None:
    spec = EpisodeSpec(plan=OFFICE, agent=BayesAgent())
    team = TeamSpec(episode=spec, n_uavs=4, n_sources=3, start_rule=rule)
    nav = BayesTeamAgent().team_navigator(team.view, np.random.default_rng(0))
    assert isinstance(nav, BayesTeamNavigator)
    headings = nav.first_headings(np.random.default_rng(0))
    assert headings is not None and headings.shape == (4,) and headings.dtype == np.int64
    aimed = 0
    for k in range(4):
        gains = _share_gains(nav, k)
        if gains.max() < 0.5 * spec.step_m:
            continue  # the share's centre at the start (Lloyd starts are centred): any heading
        # The best feasible heading toward the share's centre.
        assert gains[headings[k]] >= gains.max() - 1e-9
        aimed += 1
    assert aimed >= (3 if rule == "entry" else 1)  # the entry corner's shares lie ahead


def test_first_epoch_is_the_engines_random_draw_for_random_and_for_one_uav() -> None:
    view = _team_view([TOY.start_m, (10.25, 6.25)], 2)
    rng = np.random.default_rng(0)
    random = BayesTeamAgent(first_epoch="random").team_navigator(view, rng)
    assert random.first_headings(rng) is None
    one = _team_view([TOY.start_m], 2)  # one UAV: bayes's random first epoch, as alone
    assert BayesTeamAgent().team_navigator(one, rng).first_headings(rng) is None
    prior = BayesTeamAgent().team_navigator(view, rng).first_headings(rng)
    assert prior is not None and prior.shape == (2,)


def test_first_epoch_prior_is_what_the_engine_flies_and_repeats_per_seed() -> None:
    spec = EpisodeSpec(plan=OFFICE, agent=BayesAgent(), t_max_s=3.0)
    team = TeamSpec(episode=spec, n_uavs=4, n_sources=2, start_rule="entry", agent=BayesTeamAgent())
    nav = BayesTeamAgent().team_navigator(team.view, np.random.default_rng(0))
    assert isinstance(nav, BayesTeamNavigator)
    for seed in (2, 3):
        _, trace = run_mission(team, seed, 0, trace=True)
        _, again = run_mission(team, seed, 0, trace=True)
        assert trace is not None and again is not None
        np.testing.assert_array_equal(trace.uav_m, again.uav_m)
        step = trace.uav_m[1] - trace.uav_m[0]  # (K, 2) [m]: the first epoch flown
        checked = 0
        for k in range(4):
            gains = _share_gains(nav, k)
            heading = int(np.argmax(gains))
            unique = gains[heading] - np.sort(gains)[-2] > 1e-9
            if gains[heading] >= 0.5 * spec.step_m and unique:
                unit = np.array([np.cos(heading * np.pi / 4.0), np.sin(heading * np.pi / 4.0)])
                np.testing.assert_allclose(step[k], unit * spec.step_m, atol=1e-9)
                checked += 1
        assert checked >= 1


# -- determinism --------------------------------------------------------------------------


@pytest.mark.parametrize("motion", ["still", "walk"])
def test_bayes_team_repeats_exactly_per_seed(motion: str) -> None:
    sources = [(3.0, 9.0), (17.0, 3.0)]
    view = _team_view([TOY.start_m, (10.25, 6.25), (18.25, 10.25)], 2, motion=motion)
    runs = []
    for _ in range(2):
        nav = _fly(view, sources, 6, seed=9)
        runs.append((nav.choose(np.random.default_rng(4)), nav.belief()))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    for a, b in zip(runs[0][1], runs[1][1], strict=True):
        np.testing.assert_array_equal(a, b)


def test_bayes_team_plans_on_the_office() -> None:
    view = _team_view([OFFICE.start_m, (6.25, 2.25)], 1, plan=OFFICE)
    nav = _fly(view, [OFFICE.source_m], 3, seed=0)
    headings = nav.choose(np.random.default_rng(0))
    assert headings.shape == (2,) and headings.dtype == np.int64
    assert ((headings >= 0) & (headings < 8)).all()


# -- through the team engine (engine/team.py) ---------------------------------------------


def test_bayes_team_one_uav_is_bayes_in_the_team_engine() -> None:
    spec = EpisodeSpec(plan=TOY, agent=BayesAgent(), t_max_s=200.0)
    ref = run_team_batch(TeamSpec(episode=spec), 4, seed=3, workers=1)  # bayes alone
    got = run_team_batch(TeamSpec(episode=spec, agent=BayesTeamAgent()), 4, seed=3, workers=1)
    np.testing.assert_array_equal(got.time_s, ref.time_s)
    np.testing.assert_array_equal(got.metres_flown, ref.metres_flown)


@pytest.mark.slow
@pytest.mark.parametrize("motion", ["still", "walk"])
def test_bayes_team_finds_every_source_and_repeats_on_any_worker_count(motion: str) -> None:
    spec = EpisodeSpec(plan=TOY, agent=BayesAgent(), t_max_s=300.0)
    team = TeamSpec(episode=spec, n_uavs=3, n_sources=2, motion=motion, agent=BayesTeamAgent())
    one = run_team_batch(team, 4, seed=5, workers=1)
    two = run_team_batch(team, 4, seed=5, workers=2)
    assert one.success.all()
    for name in ("time_s", "found_time_s", "found_by", "metres_flown"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name))


def test_bayes_team_filters_take_each_sources_own_power() -> None:
    spec = EpisodeSpec(plan=TOY, agent=BayesTeamAgent(), t_max_s=60.0)
    team = TeamSpec(episode=spec, n_uavs=2, n_sources=3, p_tx_dbm=(-10.0, 20.0))
    assert team.view.p_tx_dbm == (-10.0, 20.0, float(spec.channel.p_tx_dbm))
    nav = BayesTeamAgent().team_navigator(team.view, np.random.default_rng(0))
    assert isinstance(nav, BayesTeamNavigator)
    assert [f.p_tx_dbm for f in nav.filters] == [-10.0, 20.0, float(spec.channel.p_tx_dbm)]
    default = TeamSpec(episode=spec, n_uavs=2, n_sources=2).view
    assert default.p_tx_dbm == (float(spec.channel.p_tx_dbm),) * 2
    with pytest.raises(ValueError, match="one power per source"):
        TeamView(
            uavs=default.uavs, n_sources=2, per_source=True, source_motion="still",
            walk_speed_mps=None, p_tx_dbm=(0.0,),
        )  # fmt: skip
