"""The team engine (engine/team.py): K UAVs, M sources, still, walking or scripted."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

from rfseek.agents import AGENTS
from rfseek.agents.team_base import TeamEpochResult, TeamNavigator, TeamView
from rfseek.engine import EpisodeSpec, run_one
from rfseek.engine.kernel import Epoch, step
from rfseek.engine.team import (
    TeamSpec,
    _cell_site,
    run_mission,
    run_team_batch,
    sense_source,
    sum_readings,
)
from rfseek.errors import ConfigError, MapError, RfseekError
from rfseek.params import check_team
from rfseek.radio import Channel, Fading, PathLoss
from rfseek.radio.building import Building
from rfseek.world import FloorPlan, builtin_map, shortest_flight
from rfseek.world.distance import geodesic_field
from rfseek.world.geometry import point_free, segment_blocked
from rfseek.world.team import (
    SourceTrack,
    floor_starts,
    free_region_cells,
    load_source_path,
    load_starts,
    spread_starts,
    walk_track,
)

from .conftest import box_plan

TOY = builtin_map("toy")


def _spec(agent: str = "q-varying", **kw: object) -> EpisodeSpec:
    kw.setdefault("t_max_s", 300.0)
    return EpisodeSpec(plan=TOY, agent=AGENTS[agent], **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize("agent", ["q-varying", "single-state", "random-walk", "gradient"])
def test_team_one_uav_one_source_is_the_single_episode(agent: str) -> None:
    spec = _spec(agent)
    for seed in range(3):
        single, _ = run_one(spec, seed, 0)
        mission, _ = run_mission(TeamSpec(episode=spec), seed, 0)
        assert mission.time_s == single.time_s
        assert mission.success == single.success
        assert mission.epochs == single.epochs
        assert mission.metres_flown[0] == single.metres_flown
        assert mission.redraws[0] == single.redraws


@pytest.mark.parametrize(
    "channel",
    [
        Channel(fading=Fading(generator="iid")),
        Channel(pathloss=PathLoss(model="cost231-multiwall"), building=Building(shadowing_db=4.0)),
    ],
    ids=["iid", "multiwall-shadowing"],
)
def test_team_one_uav_is_the_single_episode_in_other_channels(channel: Channel) -> None:
    spec = _spec("q-varying", channel=channel, success="radius")
    for seed in range(2):
        single, _ = run_one(spec, seed, 3)
        mission, _ = run_mission(TeamSpec(episode=spec), seed, 3)
        assert (mission.time_s, mission.epochs) == (single.time_s, single.epochs)
        assert mission.metres_flown[0] == single.metres_flown


def test_team_sense_source_reads_what_step_reads() -> None:
    spec = _spec()
    p = spec.kernel_params()
    table, site = spec.draw_channel(np.random.default_rng(5))
    n = spec.n_samples
    a, b = np.empty(n), np.empty(n)
    x0, y0 = p.start_x_m, p.start_y_m
    work = np.empty((4, table.shape[1]))
    e = Epoch._make(step(p, table, site, np.random.default_rng(1), work, x0, y0, 0.0, 0.0, 0, a))
    mean, d2 = sense_source(
        p, table, site, np.random.default_rng(1), work, x0, y0, 0.0, e.heading_flown, e.flown_m, b
    )
    assert mean == e.rss_avg_dbm
    np.testing.assert_array_equal(a, b)
    x1, y1 = p.start_x_m + e.flown_m, p.start_y_m  # heading 0 is east
    assert d2 <= (x1 - p.source_x_m) ** 2 + (y1 - p.source_y_m) ** 2 + 1e-9


def test_team_mission_ends_when_every_source_is_found() -> None:
    team = TeamSpec(episode=_spec("gradient", t_max_s=600.0), n_uavs=3, n_sources=3)
    for i in range(3):
        out, _ = run_mission(team, 1, i)
        found = out.found_time_s[~np.isnan(out.found_time_s)]
        assert np.all(found <= out.time_s)
        if out.success:
            assert out.time_s == np.max(out.found_time_s)
            assert np.all(out.found_by >= 0) and np.all(out.found_by < 3)
        else:
            assert out.time_s == pytest.approx(600.0)
        assert out.metres_flown.shape == (3,)
        assert np.all(out.metres_flown <= out.epochs * team.episode.step_m + 1e-9)


def test_team_oracle_is_a_lower_bound_of_every_mission() -> None:
    team = TeamSpec(episode=_spec("bayes", success="radius"), n_uavs=2, n_sources=2)
    result = run_team_batch(team, 6, 0, workers=1)
    ok = result.success
    assert ok.any()
    assert np.all(result.time_s[ok] >= result.oracle_time_s[ok] - 1e-9)


def test_team_oracle_of_still_sources_is_the_latest_nearest_flight() -> None:
    plan = box_plan(start=(5.0, 5.0), source=(35.0, 5.0))
    spec = EpisodeSpec(plan=plan, speed_mps=2.0, success="radius", success_radius_m=1.0)
    team = TeamSpec(episode=spec, n_uavs=2, starts_m=((5.0, 5.0), (30.0, 30.0)), n_sources=2,
                    sources_m=((35.0, 5.0), (30.0, 35.0)))  # fmt: skip
    world = team.draw_world(np.random.default_rng(0))
    # source 1: 30 m from UAV 1, 25.5 m from UAV 2 → 24.5 m; source 2: 5 m from UAV 2 → 4 m.
    expected = (math.hypot(5.0, 25.0) - 1.0) / 2.0
    assert team.oracle_time_s(world) == pytest.approx(expected, rel=1e-3)


def test_team_oracle_of_a_walking_source_is_its_earliest_interception() -> None:
    plan = box_plan(start=(5.0, 20.0), source=(10.0, 20.0))
    spec = EpisodeSpec(plan=plan, speed_mps=2.0, success="radius", success_radius_m=1.0)
    path = SourceTrack(np.array([0.0, 20.0]), np.array([10.0, 30.0]), np.array([20.0, 20.0]))
    team = TeamSpec(episode=spec, motion="path", path=path)
    world = team.draw_world(np.random.default_rng(0))
    # The source walks east at 1 m/s from 5 m ahead: 5 + t − 1 = 2t → t = 4 s.
    assert team.oracle_time_s(world) == pytest.approx(4.0, abs=0.02)
    assert team.oracle_time_s(world) <= 4.0


def test_team_batch_is_the_same_on_any_worker_count() -> None:
    team = TeamSpec(episode=_spec("bayes", t_max_s=200.0), n_uavs=2, n_sources=2, motion="walk")
    one = run_team_batch(team, 4, 7, workers=1)
    two = run_team_batch(team, 4, 7, workers=2)
    for name in ("time_s", "success", "found_time_s", "found_by", "metres_flown", "oracle_time_s"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name))


def test_team_every_navigator_meets_the_same_sources_in_a_mission() -> None:
    a = TeamSpec(episode=_spec("random-walk"), n_uavs=2, n_sources=3, motion="walk")
    b = TeamSpec(episode=_spec("gradient"), n_uavs=2, n_sources=3, motion="walk")
    wa, _ = run_mission(a, 3, 2)
    wb, _ = run_mission(b, 3, 2)
    for ta, tb in zip(wa.world.tracks, wb.world.tracks, strict=True):
        np.testing.assert_array_equal(ta.x_m, tb.x_m)
        np.testing.assert_array_equal(ta.t_s, tb.t_s)


def test_team_walking_sources_never_cross_a_wall_and_walk_at_a_walking_speed() -> None:
    for seed in range(5):
        rng = np.random.default_rng(seed)
        track = walk_track(TOY, TOY.source_m, (0.5, 1.4), 400.0, rng)
        assert track.t_s[-1] >= 400.0
        speeds = np.hypot(np.diff(track.x_m), np.diff(track.y_m)) / np.diff(track.t_s)
        assert np.all(speeds >= 0.5 - 1e-9) and np.all(speeds <= 1.4 + 1e-9)
        for k in range(1, len(track.t_s)):
            assert not segment_blocked(TOY.walls, TOY.cell_m, track.x_m[k - 1], track.y_m[k - 1],
                                       track.x_m[k], track.y_m[k])  # fmt: skip
        for t in np.linspace(0.0, 400.0, 97):
            assert point_free(TOY.walls, TOY.cell_m, *track.at(float(t)))


def test_team_trace_follows_walking_sources() -> None:
    team = TeamSpec(episode=_spec("gradient"), n_uavs=2, n_sources=2, motion="walk")
    out, trace = run_mission(team, 0, 0, trace=True)
    assert trace is not None
    assert trace.uav_m.shape == (out.epochs + 1, 2, 2)
    assert trace.source_m.shape == (out.epochs + 1, 2, 2)
    assert trace.rss_avg_dbm.shape == (out.epochs, 2, 2)
    moved = np.hypot(*(trace.source_m[-1] - trace.source_m[0]).T)
    assert np.all(moved > 0.0)
    for k, (x, y) in enumerate(trace.source_m[-1]):
        assert (x, y) == pytest.approx(out.world.tracks[k].at(out.time_s))


def test_team_summed_readings_add_the_powers() -> None:
    samples = np.array([[-60.0, -70.0, np.nan], [-60.0, np.nan, np.nan]])
    mean, summed = sum_readings(samples, linear_average=False, floor_dbm=-100.0)
    assert summed[0] == pytest.approx(-60.0 + 10 * math.log10(2.0))
    assert summed[1] == pytest.approx(-70.0)
    assert np.isnan(summed[2])
    assert mean == pytest.approx((summed[0] + summed[1]) / 2)
    lin_mean, _ = sum_readings(samples, linear_average=True, floor_dbm=-100.0)
    assert lin_mean == pytest.approx(10 * math.log10((2e-6 + 1e-7) / 2))
    none, _ = sum_readings(np.full((2, 3), np.nan), linear_average=False, floor_dbm=-95.0)
    assert none == -95.0


def test_team_summed_mission_reads_one_value_per_uav() -> None:
    team = TeamSpec(episode=_spec("gradient"), n_uavs=2, n_sources=2, readings="sum")
    _, trace = run_mission(team, 0, 0, trace=True)
    assert trace is not None
    assert trace.rss_avg_dbm.shape[1:] == (2, 1)


def test_team_sources_have_their_own_powers() -> None:
    spec = _spec("random-walk")
    loud = TeamSpec(episode=spec, n_sources=2, sources_m=(TOY.source_m, TOY.source_m),
                    p_tx_dbm=(0.0, 20.0))  # fmt: skip
    _, trace = run_mission(loud, 0, 0, trace=True)
    assert trace is not None
    # Same place, own fading, 20 dB more power: louder on average by about 20 dB.
    gap = np.mean(trace.rss_avg_dbm[:, 0, 1] - trace.rss_avg_dbm[:, 0, 0])
    assert 15.0 < gap < 25.0


def test_team_spread_starts_are_distinct_cells_nearest_the_entry() -> None:
    starts = spread_starts(TOY, 4)
    assert starts[0] == TOY.start_m
    cells = {(math.floor(y / TOY.cell_m), math.floor(x / TOY.cell_m)) for x, y in starts}
    assert len(cells) == 4
    assert all(math.dist(s, TOY.start_m) <= 1.0 for s in starts)
    assert spread_starts(TOY, 4) == starts


def _mean_nearest_start_m(plan: FloorPlan, starts: tuple[tuple[float, float], ...]) -> float:
    """Mean over the start region's free cells of the geodesic distance to the nearest start."""
    cells = free_region_cells(plan)
    nx, cell_m = plan.walls.shape[1], plan.cell_m
    flat = cells[:, 0] * nx + cells[:, 1]
    fields = [
        geodesic_field(plan, math.floor(y / cell_m) * nx + math.floor(x / cell_m))[flat]
        for x, y in starts
    ]
    return float(np.min(fields, axis=0).mean())


@pytest.mark.parametrize("plan_name", ["toy", "office-120x75"])
def test_team_floor_starts_cover_the_floor_better_than_the_entry_starts(plan_name: str) -> None:
    plan = builtin_map(plan_name)
    starts = floor_starts(plan, 4)
    assert starts[0] == plan.start_m  # the entry point stays
    assert floor_starts(plan, 4) == starts  # deterministic
    assert floor_starts(plan, 1) == spread_starts(plan, 1) == (plan.start_m,)
    cells = {(math.floor(y / plan.cell_m), math.floor(x / plan.cell_m)) for x, y in starts}
    assert len(cells) == 4
    region = {(int(a), int(b)) for a, b in free_region_cells(plan)}
    assert cells <= region
    for p in starts:
        assert point_free(plan.walls, plan.cell_m, *p)
    spread = _mean_nearest_start_m(plan, starts)
    entry = _mean_nearest_start_m(plan, spread_starts(plan, 4))
    assert spread < 0.6 * entry


def test_team_floor_starts_keep_the_given_starts() -> None:
    given = ((10.25, 6.25),)
    starts = floor_starts(TOY, 3, given)
    assert starts[0] == given[0] and len(set(starts)) == 3


def test_team_starts_from_a_file_and_the_oracle_uses_them(tmp_path: Path) -> None:
    f = tmp_path / "starts.csv"
    f.write_text("x_m,y_m\n1.75,1.75\n16.25,10.25\n", encoding="utf-8")
    spec = _spec(success="radius")
    team = TeamSpec.from_config(spec, check_team(uavs=2, starts=str(f)))
    assert team.starts == ((1.75, 1.75), (16.25, 10.25))
    world = team.draw_world(np.random.default_rng(0))
    near = replace(TOY, start_m=(16.25, 10.25))
    want = shortest_flight(near, goal_radius_m=spec.success_radius_m).length_m / spec.speed_mps
    assert team.oracle_time_s(world) == pytest.approx(want)
    spread = TeamSpec.from_config(spec, check_team(uavs=4, starts="spread"))
    assert spread.starts == floor_starts(TOY, 4)
    assert TeamSpec.from_config(spec, check_team(uavs=4)).starts == spread_starts(TOY, 4)


@pytest.mark.parametrize(
    ("text", "uavs", "error", "match"),
    [
        ("x_m,y_m\n1.75,1.75\n", 2, ConfigError, "1 starts for --uavs 2: give exactly one"),
        ("x_m,y_m\n1.75,1.75\n2.25,2.25\n3.25,1.75\n", 2, ConfigError, "3 starts for"),
        ("x_m,y_m\n5.0,6.0\n", 1, MapError, "line 2: the start .* wall"),
        ("x_m,y_m\n-1,2\n", 1, MapError, "line 2: the start .* not strictly inside"),
        ("x,y\n1,1\n", 1, ConfigError, "header 'x_m,y_m'"),
        ("x_m,y_m\n1,a\n", 1, ConfigError, "line 2: expected two finite numbers"),
    ],
)
def test_team_starts_file_refuses_bad_input_in_one_line(
    tmp_path: Path, text: str, uavs: int, error: type[RfseekError], match: str
) -> None:
    f = tmp_path / "starts.csv"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(error, match=match) as info:
        load_starts(f, TOY, uavs)
    assert "\n" not in str(info.value)
    with pytest.raises(ConfigError, match="cannot read it"):
        load_starts(tmp_path / "missing.csv", TOY, 1)


def test_team_drawn_sources_lie_in_free_space_away_from_the_starts() -> None:
    team = TeamSpec(episode=_spec(success="radius"), n_uavs=2, n_sources=4)
    for seed in range(4):
        world = team.draw_world(np.random.default_rng(seed))
        assert world.sources_m[0] == TOY.source_m
        for p in world.sources_m:
            assert point_free(TOY.walls, TOY.cell_m, *p)
            assert min(math.dist(p, s) for s in world.starts_m) > team.episode.success_radius_m


@pytest.mark.parametrize(
    ("kw", "error", "match"),
    [
        ({"n_uavs": 0}, ConfigError, "--uavs must be an integer in 1..64"),
        ({"n_sources": 0}, ConfigError, "--sources must be an integer in 1..32"),
        ({"n_uavs": 1, "starts_m": ((2.0, 2.0), (3.0, 3.0))}, ConfigError, "2 starts given"),
        ({"n_uavs": 2, "starts_m": ((5.0, 6.0),)}, MapError, "wall"),
        ({"motion": "walk", "walk_speed_mps": (0.0, 1.0)}, ConfigError, "positive walking"),
        ({"motion": "run"}, ConfigError, "--source-motion must be one of"),
        ({"readings": "max"}, ConfigError, "--readings must be one of"),
        ({"start_rule": "door"}, ConfigError, "--starts must be entry, spread or a CSV"),
        ({"motion": "path"}, ConfigError, "needs --source-path"),
        ({"n_sources": 1, "sources_m": ((1.0, 1.0), (2.0, 2.0))}, ConfigError, "2 sources"),
    ],
)
def test_team_spec_refuses_bad_input_in_one_line(
    kw: dict[str, object], error: type[RfseekError], match: str
) -> None:
    with pytest.raises(error, match=match) as info:
        TeamSpec(episode=_spec(), **kw)  # type: ignore[arg-type]
    assert "\n" not in str(info.value)


def test_team_spec_refuses_moving_sources_with_a_radio_map(tmp_path: Path) -> None:
    channel = Channel(building=Building(radio_map=str(tmp_path / "map.npz")))
    spec = EpisodeSpec(plan=TOY, channel=channel)
    with pytest.raises(ConfigError, match="radio map holds the field of one still source"):
        TeamSpec(episode=spec, n_sources=2)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "walk.csv"
    path.write_text(text)
    return path


def test_team_source_path_file_loads_and_interpolates(tmp_path: Path) -> None:
    track = load_source_path(_write(tmp_path, "t_s,x_m,y_m\n0,17.75,10.25\n10,17.75,4.25\n"), TOY)
    assert track.at(5.0) == pytest.approx((17.75, 7.25))
    assert track.at(50.0) == pytest.approx((17.75, 4.25))
    assert track.max_speed_mps == pytest.approx(0.6)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("x,y\n0,1,1\n", "header 't_s,x_m,y_m'"),
        ("t_s,x_m,y_m\n0,abc,1\n", "line 2: expected three finite numbers"),
        ("t_s,x_m,y_m\n1,17.75,10.25\n", "start at 0"),
        ("t_s,x_m,y_m\n0,17.75,10.25\n5,5.0,6.0\n", "wall"),
        ("t_s,x_m,y_m\n0,17.75,10.25\n5,500,6.0\n", "not strictly inside"),
        ("t_s,x_m,y_m\n0,2,2\n5,17.75,10.25\n", "crosses or touches a wall"),
        ("t_s,x_m,y_m\n", "no rows"),
    ],
)
def test_team_source_path_file_refuses_bad_rows(tmp_path: Path, text: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match) as info:
        load_source_path(_write(tmp_path, text), TOY)
    assert "\n" not in str(info.value)


def test_team_walk_legs_reach_their_waypoints() -> None:
    plan = TOY
    flight = shortest_flight(
        type(plan)(name="leg", walls=plan.walls, cell_m=plan.cell_m, start_m=plan.start_m,
                   source_m=(17.75, 10.25)),
        goal_radius_m=0.0,
    )  # fmt: skip
    assert tuple(flight.waypoints_m[-1]) == pytest.approx((17.75, 10.25))


def test_team_walking_source_carries_its_wall_field_along() -> None:
    channel = Channel(pathloss=PathLoss(model="cost231-multiwall"))
    team = TeamSpec(episode=_spec("gradient", channel=channel), n_uavs=2, motion="walk")
    _, trace = run_mission(team, 2, 0, trace=True)
    assert trace is not None
    assert np.all(np.isfinite(trace.rss_avg_dbm))
    _, site = team.episode.draw_channel(np.random.default_rng(0))
    assert site is not None
    # The source south of the toy's wall block, then north of it: a cell north of the block
    # sees the source through the walls only from the south.
    south = _cell_site(team, site, (2, 14))  # (iy, ix): y = 1.25 m, x = 7.25 m
    north = _cell_site(team, site, (20, 14))  # y = 10.25 m
    iy, ix = 21, 14
    assert south.loss_db[iy, ix] > north.loss_db[iy, ix] + 1.0
    assert south.shadow_db is site.shadow_db


@dataclass(frozen=True)
class _Heading:
    """A team agent flying every UAV on one heading, the first epoch included (or not)."""

    heading: int
    first: bool = True

    @property
    def label(self) -> str:
        return "heading"

    def team_navigator(self, view: TeamView, rng: np.random.Generator) -> TeamNavigator:
        return _HeadingTeam(self, view.n_uavs)


class _HeadingTeam(TeamNavigator):
    def __init__(self, agent: _Heading, k: int) -> None:
        self.agent, self.k = agent, k

    def first_headings(self, rng: np.random.Generator) -> npt.NDArray[np.int64] | None:
        return np.full(self.k, self.agent.heading, dtype=np.int64) if self.agent.first else None

    def choose(self, rng: np.random.Generator) -> npt.NDArray[np.int64]:
        return np.full(self.k, self.agent.heading, dtype=np.int64)

    def observe(self, result: TeamEpochResult, rng: np.random.Generator) -> None:
        pass


def test_team_engine_flies_a_navigators_first_headings_else_draws_them() -> None:
    spec = EpisodeSpec(plan=box_plan(), agent=AGENTS["random-walk"], t_max_s=4.0)
    east = TeamSpec(episode=spec, n_uavs=3, n_sources=1, agent=_Heading(0))
    _, trace = run_mission(east, 1, 0, trace=True)
    assert trace is not None
    np.testing.assert_allclose(trace.uav_m[1] - trace.uav_m[0], [[spec.step_m, 0.0]] * 3)
    north = TeamSpec(episode=spec, n_uavs=3, n_sources=1, agent=_Heading(2, first=False))
    drawn = [run_mission(north, 1, i, trace=True)[1] for i in range(4)]
    firsts = {tuple(np.round(t.uav_m[1] - t.uav_m[0], 9).ravel()) for t in drawn if t}
    assert len(firsts) > 1  # None: the engine's random first epoch, mission by mission
    for t in drawn:
        assert t is not None
        np.testing.assert_allclose(t.uav_m[2] - t.uav_m[1], [[0.0, spec.step_m]] * 3)
    # Independent copies keep the engine's random first epoch (their results unchanged).
    copies = TeamSpec(episode=spec, n_uavs=2).team_agent.team_navigator(
        TeamSpec(episode=spec, n_uavs=2).view, np.random.default_rng(0)
    )
    assert copies.first_headings(np.random.default_rng(0)) is None
