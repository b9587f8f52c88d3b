"""Team search: K UAVs, M sources, still, walking or scripted (docs/model.md §10, issue 16).

A ``TeamSpec`` is one cell of team missions: an ``EpisodeSpec`` for the shared world (map,
channel, speed, window, rules) plus the team (K starts), the sources (M, their powers, their
motion) and how the UAVs read them (one RSS per source, or the sum of the powers). A mission
flies the K UAVs in lockstep: every epoch each UAV flies its window through the one compiled
``kernel.step`` (obstacle rule, sensing, state) for the first source, and the same sensing
kernel (``sense_source``: ``sense_window`` and ``closest_sample_d2``, what ``kernel.epoch``
calls) for every further source along the segment just flown; the team navigator observes
all K UAVs' readings at once (``agents.team_base.TeamEpochResult``). A source is found when
some UAV reaches it by the success rule applied to that source's own reading (s = 1 of its
window average, or a sample within r_v), whatever the UAVs read; the mission ends when every
source is found (success) or at T_max (truncated, censored).

Seeding: mission ``i`` draws its channel (each source's fading, then its site's shadowing, in
source order) and every navigator and obstacle draw from ``batch.episode_rng(seed, i,
stream)``, as a single-UAV episode does, so K = M = 1 flies exactly the single-UAV episode;
the sources' positions and walks come from a child generator of the same mission
(``world_rng``), so every navigator meets the same sources in mission ``i``.
"""

from __future__ import annotations

import functools
import math
import multiprocessing
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.agents.team_base import SOURCE_MOTIONS, TeamAgent, TeamEpochResult, TeamView
from rfseek.errors import ConfigError, RunError
from rfseek.params import MAX_SOURCES, MAX_UAVS, WALK_SPEED_MPS, TeamConfig
from rfseek.radio.sensing import NO_ROTOR_SLOT, Sensor, sense_window
from rfseek.radio.site import Site
from rfseek.world import FloorPlan, shortest_flight
from rfseek.world.geometry import HEADING_UX, HEADING_UY, N_HEADINGS
from rfseek.world.team import (
    SourceTrack,
    check_free_point,
    draw_source_cells,
    floor_starts,
    spread_starts,
    walk_track,
)

from .batch import default_workers, episode_rng, run_chunks_on_processes
from .kernel import TIME_EPS_S, EpisodeParams, Epoch, closest_sample_d2, reached_source, step
from .site import build_site
from .spec import EpisodeSpec

__all__ = [
    "READINGS",
    "START_RULES",
    "WALK_SPEED_MPS",
    "Mission",
    "MissionWorld",
    "TeamBatchResult",
    "TeamOutcome",
    "TeamSpec",
    "TeamTrace",
    "run_mission",
    "run_team_batch",
    "sense_source",
    "sum_readings",
    "world_rng",
]

READINGS = ("per-source", "sum")
START_RULES = ("entry", "spread")
WORLD_STREAM = 0x7EA4  # spawn-key tail of the mission's world generator ("team")
_ORACLE_TOL_S = 0.01  # the moving-source bound's resolution [s]


@nb.njit(cache=True, nogil=True)
def sense_source(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    scratch: npt.NDArray[np.float64],
    x: float,
    y: float,
    t_s: float,
    heading: int,
    flown_m: float,
    samples_out: npt.NDArray[np.float64],
) -> tuple[float, float]:
    """One source's reading of a segment already flown (``kernel.epoch``'s sensing, as is).

    ``p`` carries this source's position and power, ``table`` and ``site`` its own channel.
    Returns (window-averaged RSS [dBm], smallest squared sample distance to it [m²]).
    """
    ux = HEADING_UX[heading]
    uy = HEADING_UY[heading]
    sensor = Sensor(
        p.pathloss_lines, p.p_tx_dbm, p.generator, p.iid_sigma, p.temporal, p.linear_average
    )
    mean = sense_window(
        sensor, table, rng, site, scratch, p.source_x_m, p.source_y_m, x, y, t_s, ux, uy,
        flown_m, p.speed_mps, p.window_s, p.n_samples, samples_out, NO_ROTOR_SLOT,
    )  # fmt: skip
    return mean, closest_sample_d2(p, x, y, ux, uy, flown_m)


def sum_readings(
    samples_dbm: npt.NDArray[np.float64], linear_average: bool, floor_dbm: float
) -> tuple[float, npt.NDArray[np.float64]]:
    """The summed-power reading of one window: (M, n) per-source samples [dBm] → (P̄, (n,)).

    Each sample is 10·log10 of the linear sum of the sources' powers (a lost sample, NaN,
    adds nothing; a sample no source reached stays NaN); the window average is then taken as
    the channel takes it (mean of dB, or dB of the mean power) over the received samples, and
    a window with none reads the receiver's floor ``floor_dbm``.
    """
    lin = np.where(np.isnan(samples_dbm), 0.0, 10.0 ** (samples_dbm / 10.0))
    total = lin.sum(axis=0)
    received = ~np.all(np.isnan(samples_dbm), axis=0)
    with np.errstate(divide="ignore"):
        summed = np.where(received, 10.0 * np.log10(total), np.nan)
    if not received.any():
        return float(floor_dbm), summed
    if linear_average:
        return float(10.0 * math.log10(float(np.mean(total[received])))), summed
    return float(np.mean(summed[received])), summed


def world_rng(seed: int, index: int, stream: Sequence[int] = ()) -> np.random.Generator:
    """Mission ``index``'s generator of source positions and walks (a child of its seed)."""
    ss = np.random.SeedSequence(seed, spawn_key=(*stream, index, WORLD_STREAM))
    return np.random.Generator(np.random.PCG64(ss))


@dataclass(frozen=True)
class MissionWorld:
    """One mission's team and sources (drawn from ``world_rng``).

    Attributes:
        starts_m: K UAV starts (x, y) [m].
        tracks: M source tracks (a still source has one knot).
        p_tx_dbm: (M,) transmit powers [dBm].
    """

    starts_m: tuple[tuple[float, float], ...]
    tracks: tuple[SourceTrack, ...]
    p_tx_dbm: tuple[float, ...]

    @property
    def sources_m(self) -> tuple[tuple[float, float], ...]:
        """The sources' positions at t = 0 [m]."""
        return tuple(tr.at(0.0) for tr in self.tracks)


@dataclass(frozen=True)
class TeamSpec:
    """A cell of team missions (docs/model.md §10).

    Args:
        episode: the shared world: map, channel, speed, window, rules, and the single-UAV
            navigator the default team flies K independent copies of.
        n_uavs: K ≥ 1.
        n_sources: M ≥ 1.
        starts_m: given UAV starts [m] (at most K); the rest are placed by ``start_rule``
            from the entry point (the first given start, else the plan's start).
        start_rule: ``entry`` (the nearest free cells to the entry point: a team launched
            from one door) or ``spread`` (over the floor's free space, ``floor_starts``);
            docs/model.md §10.1.
        sources_m: given source positions [m] (at most M; default: the plan's source); the rest
            are drawn per mission uniformly over the free cell centres farther than r_v from
            every start.
        p_tx_dbm: transmit power per source [dBm] (at most M; the rest: the channel's).
        motion: ``still``, ``walk`` (random waypoints at a speed drawn per leg in
            ``walk_speed_mps``) or ``path`` (the first source follows ``path``).
        path: the scripted track of ``motion = "path"`` (``world.team.load_source_path``).
        walk_speed_mps: (low, high) walking speed [m/s], 0 < low ≤ high.
        readings: ``per-source`` (one RSS per source: packets carry an ID) or ``sum``.
        agent: the team navigator; default ``IndependentTeam(episode.agent)``.
    """

    episode: EpisodeSpec
    n_uavs: int = 1
    n_sources: int = 1
    starts_m: tuple[tuple[float, float], ...] = ()
    start_rule: str = "entry"
    sources_m: tuple[tuple[float, float], ...] = ()
    p_tx_dbm: tuple[float, ...] = ()
    motion: str = "still"
    path: SourceTrack | None = None
    walk_speed_mps: tuple[float, float] = WALK_SPEED_MPS
    readings: str = "per-source"
    agent: TeamAgent | None = field(default=None)

    def __post_init__(self) -> None:
        for name, value, hi in (
            ("uavs", self.n_uavs, MAX_UAVS),
            ("sources", self.n_sources, MAX_SOURCES),
        ):
            if isinstance(value, bool) or int(value) != value or not 1 <= value <= hi:
                raise ConfigError(f"--{name} must be an integer in 1..{hi}, got {value!r}")
        if self.motion not in SOURCE_MOTIONS:
            raise ConfigError(
                f"--source-motion must be one of {', '.join(SOURCE_MOTIONS)}, got {self.motion!r}"
            )
        if self.readings not in READINGS:
            raise ConfigError(
                f"--readings must be one of {', '.join(READINGS)}, got {self.readings!r}"
            )
        slow, fast = (float(v) for v in self.walk_speed_mps)
        if not (math.isfinite(slow) and math.isfinite(fast) and 0.0 < slow <= fast):
            raise ConfigError(
                f"walking speed must satisfy 0 < low <= high [m/s], got ({slow:g}, {fast:g}): "
                "give a positive walking speed"
            )
        object.__setattr__(self, "walk_speed_mps", (slow, fast))
        if self.start_rule not in START_RULES:
            raise ConfigError(
                f"--starts must be {', '.join(START_RULES)} or a CSV file x_m,y_m, got "
                f"{self.start_rule!r}"
            )
        plan = self.episode.plan
        spread_starts(plan, self.n_uavs, self.starts_m)  # validates the starts
        if len(self.sources_m) > self.n_sources:
            raise ConfigError(
                f"{len(self.sources_m)} sources given for --sources {self.n_sources}: give at "
                "most one position per source (or raise --sources)"
            )
        for p in self.sources_m:
            check_free_point(plan, "source", p)
        if len(self.p_tx_dbm) > self.n_sources or not all(
            math.isfinite(float(v)) for v in self.p_tx_dbm
        ):
            raise ConfigError(
                f"p_tx_dbm: at most {self.n_sources} finite powers [dBm], one per source"
            )
        if (self.motion == "path") != (self.path is not None):
            raise ConfigError(
                "--source-motion path needs --source-path FILE (t_s,x_m,y_m), and "
                "--source-path needs --source-motion path"
            )
        b = self.episode.channel.building
        if b.radio_map is not None and (self.n_sources > 1 or self.motion != "still"):
            raise ConfigError(
                "a radio map holds the field of one still source: use --sources 1 and "
                "--source-motion still with --radio-map"
            )
        if b.los_rule == "probability" and self.motion != "still":
            raise ConfigError(
                "los_rule 'probability' draws the LOS of one source position per episode: "
                "use the geometric LOS rule with moving sources"
            )

    @classmethod
    def from_config(cls, episode: EpisodeSpec, team: TeamConfig) -> TeamSpec:
        """The cell of missions of ``episode``'s world with the team options ``team`` (every
        door's one builder: loads and checks ``source_path`` and a ``starts`` file)."""
        from pathlib import Path

        from rfseek.world.team import load_source_path, load_starts

        path = None
        if team.source_path is not None:
            path = load_source_path(Path(team.source_path), episode.plan)
        rule = team.starts
        starts: tuple[tuple[float, float], ...] = ()
        if rule not in START_RULES:
            rule, starts = "entry", load_starts(Path(team.starts), episode.plan, team.uavs)
        return cls(
            episode=episode, n_uavs=team.uavs, n_sources=team.sources, starts_m=starts,
            start_rule=rule, motion=team.source_motion, path=path, readings=team.readings,
        )  # fmt: skip

    # -- the world of one mission ------------------------------------------------------------

    @property
    def plan(self) -> FloorPlan:
        """The shared floor plan."""
        return self.episode.plan

    @functools.cached_property
    def starts(self) -> tuple[tuple[float, float], ...]:
        """The K starts (the same in every mission)."""
        rule = floor_starts if self.start_rule == "spread" else spread_starts
        return rule(self.plan, self.n_uavs, self.starts_m)

    @property
    def drawn_sources(self) -> bool:
        """True if some source position is drawn per mission."""
        return self.n_sources > max(1, len(self.sources_m))

    def draw_world(self, rng: np.random.Generator) -> MissionWorld:
        """One mission's sources (positions drawn after the given ones, then walks)."""
        ep = self.episode
        given = self.sources_m or (self.plan.source_m,)
        starts = self.starts
        drawn = draw_source_cells(
            self.plan, self.n_sources - len(given), starts, ep.success_radius_m, rng
        )
        positions = (*given, *drawn)
        tracks: list[SourceTrack] = []
        for j, p in enumerate(positions):
            if self.motion == "path" and j == 0:
                assert self.path is not None
                tracks.append(self.path)
            elif self.motion == "walk":
                tracks.append(walk_track(self.plan, p, self.walk_speed_mps, ep.t_max_s, rng))
            else:
                tracks.append(SourceTrack.still(p))
        return MissionWorld(starts, tuple(tracks), self.source_p_tx_dbm)

    @property
    def source_p_tx_dbm(self) -> tuple[float, ...]:
        """(M,) the sources' transmit powers [dBm]: the given ones, then the channel's."""
        p_tx = [float(v) for v in self.p_tx_dbm]
        return (*p_tx, *[float(self.episode.channel.p_tx_dbm)] * (self.n_sources - len(p_tx)))

    def source_spec(self, p_m: tuple[float, float]) -> EpisodeSpec:
        """The single-UAV spec with its source at ``p_m`` (its site fields follow the source)."""
        if p_m == self.plan.source_m:
            return self.episode
        return _source_spec(self.episode, p_m)

    @functools.cached_property
    def view(self) -> TeamView:
        """What the team navigator may know: the UAVs' views, M, the readings, the motion."""
        base = self.episode.navigator_view
        return TeamView(
            uavs=tuple(replace(base, start_m=s) for s in self.starts),
            n_sources=self.n_sources,
            per_source=self.readings == "per-source",
            source_motion=self.motion,
            walk_speed_mps=self.walk_speed_mps if self.motion == "walk" else None,
            p_tx_dbm=self.source_p_tx_dbm,
        )

    @property
    def team_agent(self) -> TeamAgent:
        """The team navigator: ``agent``, else the episode's navigator if it is a team navigator
        (``bayes-team``), else K independent copies of it."""
        if self.agent is not None:
            return self.agent
        if isinstance(self.episode.agent, TeamAgent):  # bayes-team named as the navigator
            return self.episode.agent
        from rfseek.agents.team import IndependentTeam

        return IndependentTeam(self.episode.agent)

    @property
    def label(self) -> str:
        """The team navigator's label."""
        return self.team_agent.label

    # -- the oracle ---------------------------------------------------------------------------

    def oracle_time_s(self, world: MissionWorld) -> float:
        """The team oracle (a lower bound on the mission time) [s]: the latest over sources of
        each source's earliest interception by the nearest UAV (docs/model.md §10.6)."""
        return max(self._intercept_s(world.starts_m, tr) for tr in world.tracks)

    def _flight_m(self, start: tuple[float, float], p: tuple[float, float]) -> float:
        plan = replace(self.plan, start_m=start, source_m=p)
        return float(shortest_flight(plan, goal_radius_m=self.episode.success_radius_m).length_m)

    def _intercept_s(self, starts: tuple[tuple[float, float], ...], track: SourceTrack) -> float:
        """Earliest t with min_k L_k(p(t)) ≤ v·t, L the shortest flight into the goal disc.

        L is Lipschitz in t with the source's top speed u, so from a time where the gap
        g = L − v·t is positive no interception happens before t + g/(v + u): the scan steps
        by that much, never past a crossing, and stops when the gap is below v·0.01 s (the
        time it returns has not yet been reached: a lower bound), or at T_max.
        """
        v = self.episode.speed_mps
        t_max = self.episode.t_max_s
        u = track.max_speed_mps
        t = 0.0
        while True:
            p = track.at(t)
            gap = min(self._flight_m(s, p) for s in starts) - v * t
            if not track.moving:
                return max(0.0, gap) / v
            if gap <= v * _ORACLE_TOL_S:
                return t
            t += gap / (v + u)
            if t >= t_max:
                return t_max


@functools.lru_cache(maxsize=256)
def _source_spec(episode: EpisodeSpec, p_m: tuple[float, float]) -> EpisodeSpec:
    """``episode`` with its source moved to ``p_m`` (cached: its site fields are built once)."""
    return replace(episode, plan=replace(episode.plan, source_m=p_m))


def _cell_site(team: TeamSpec, site: Site, cell: tuple[int, int]) -> Site:
    """``site`` (a mission's draw) with the cell fields of a source at ``cell``'s centre."""
    plan = team.plan
    centre = ((cell[1] + 0.5) * plan.cell_m, (cell[0] + 0.5) * plan.cell_m)
    fields = _cell_fields(team.episode, centre)
    return site._replace(loss_db=fields[0], los=fields[1])


@functools.lru_cache(maxsize=256)
def _cell_fields(
    episode: EpisodeSpec, centre: tuple[float, float]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    plan = replace(episode.plan, source_m=centre)
    sf = build_site(plan, episode.channel)
    return sf.loss_db, sf.los


# -- one mission -------------------------------------------------------------------------------


class TeamOutcome:
    """One mission's outcome.

    Attributes:
        time_s: mission time: when the last source was found, or T_max [s].
        success: every source found (False: truncated at T_max, censored).
        epochs: epochs flown (every UAV flies each).
        found_time_s: (M,) when each source was found [s] (NaN: not found).
        found_by: (M,) the UAV that found it (−1: not found).
        metres_flown: (K,) metres flown per UAV [m].
        redraws: (K,) blocked headings re-drawn per UAV.
        oracle_time_s: the team oracle of this mission's world [s].
        world: the mission's starts and sources.
    """

    __slots__ = (
        "epochs", "found_by", "found_time_s", "metres_flown", "oracle_time_s", "redraws",
        "success", "time_s", "world",
    )  # fmt: skip

    def __init__(
        self, time_s: float, success: bool, epochs: int, found_time_s: npt.NDArray[np.float64],
        found_by: npt.NDArray[np.int64], metres_flown: npt.NDArray[np.float64],
        redraws: npt.NDArray[np.int64], oracle_time_s: float, world: MissionWorld,
    ) -> None:  # fmt: skip
        self.time_s, self.success, self.epochs = time_s, success, epochs
        self.found_time_s, self.found_by = found_time_s, found_by
        self.metres_flown, self.redraws = metres_flown, redraws
        self.oracle_time_s, self.world = oracle_time_s, world


@dataclass(frozen=True)
class TeamTrace:
    """What one logged mission did, epoch by epoch (for ``rfseek fly``).

    Attributes:
        time_s: (E + 1,) epoch end times, 0 first [s].
        uav_m: (E + 1, K, 2) UAV positions, the starts first [m].
        source_m: (E + 1, M, 2) source positions at those times [m].
        rss_avg_dbm: (E, K, R) the readings (R = M per source, 1 summed) [dBm].
        samples_dbm: (E, K, R, n) the readings' samples [dBm].
        found_time_s: (M,) [s], NaN where not found.
        belief: the team navigator's belief at the end (per source), if it has one.
    """

    time_s: npt.NDArray[np.float64]
    uav_m: npt.NDArray[np.float64]
    source_m: npt.NDArray[np.float64]
    rss_avg_dbm: npt.NDArray[np.float64]
    samples_dbm: npt.NDArray[np.float64]
    found_time_s: npt.NDArray[np.float64]
    belief: list[npt.NDArray[np.float64]] | None = None


class Mission:
    """One mission, stepped epoch by epoch (the mission loop's state; docs/model.md §10.5).

    ``Mission(team, seed, index)`` draws the mission's world and channel; ``fly(headings)``
    flies one epoch of every UAV (``None`` for the random first epoch) and returns what the
    team observes. ``run_mission`` and the PettingZoo environment both step through it.
    """

    def __init__(
        self, team: TeamSpec, seed: int, index: int = 0, *, stream: Sequence[int] = (),
        trace: bool = False,
    ) -> None:  # fmt: skip
        ep = team.episode
        self.team = team
        self.rng = episode_rng(seed, index, stream)
        self.world = world = team.draw_world(world_rng(seed, index, stream))
        k_uavs, m_src = team.n_uavs, team.n_sources
        specs = [team.source_spec(tr.at(0.0)) for tr in world.tracks]
        self.tables: list[npt.NDArray[np.float64]] = []
        self.sites: list[Site | None] = []
        for spec in specs:  # each source's own fading, then its own shadowing
            table, site = spec.draw_channel(self.rng)
            self.tables.append(table)
            self.sites.append(site)
        base = ep.kernel_params()
        self.params = [
            [
                base._replace(
                    start_x_m=sx, start_y_m=sy, source_x_m=tr.at(0.0)[0],
                    source_y_m=tr.at(0.0)[1], p_tx_dbm=world.p_tx_dbm[j],
                    pathloss_lines=specs[j].site.lines,
                )
                for j, tr in enumerate(world.tracks)
            ]
            for sx, sy in world.starts_m
        ]  # fmt: skip
        self.scratch = [np.empty((4, t.shape[1])) for t in self.tables]
        self.moving = [tr.moving for tr in world.tracks]
        self.site_cells: list[tuple[int, int] | None] = [None] * m_src
        self.per_source = team.readings == "per-source"
        sens = ep.channel.sensitivity_dbm
        self.floor_dbm = -math.inf if sens is None else float(sens)
        self.linear = ep.channel.average == "linear"
        self.edges = base.state_edges_dbm
        self.x = np.array([s[0] for s in world.starts_m])
        self.y = np.array([s[1] for s in world.starts_m])
        self.means = np.zeros((k_uavs, m_src))
        self.found_time = np.full(m_src, np.nan)
        self.found_by = np.full(m_src, -1, dtype=np.int64)
        self.metres = np.zeros(k_uavs)
        self.redraws = np.zeros(k_uavs, dtype=np.int64)
        self.t = 0.0
        self.epochs = 0
        self.done = False  # every source found
        self.truncated = False
        self._trace = trace
        self.log_t: list[float] = [0.0]
        self.log_uav: list[npt.NDArray[np.float64]] = [np.stack([self.x, self.y], axis=1)]
        self.log_src: list[npt.NDArray[np.float64]] = [np.array(world.sources_m)]
        self.log_rss: list[npt.NDArray[np.float64]] = []
        self.log_samples: list[npt.NDArray[np.float64]] = []

    @property
    def ended(self) -> bool:
        """True once every source is found or the clock reached T_max."""
        return self.done or self.truncated

    def _move_sources(self) -> None:
        """The sources where they are at the epoch's start (and their site's cell fields)."""
        ep = self.team.episode
        for j, tr in enumerate(self.world.tracks):
            if not self.moving[j]:
                continue
            sx, sy = tr.at(self.t)
            for row in self.params:
                row[j] = row[j]._replace(source_x_m=sx, source_y_m=sy)
            site = self.sites[j]
            if site is not None and site.loss_db.shape[0] > 0:
                cell = (math.floor(sy / ep.plan.cell_m), math.floor(sx / ep.plan.cell_m))
                if cell != self.site_cells[j]:
                    self.site_cells[j] = cell
                    self.sites[j] = _cell_site(self.team, site, cell)

    def fly(self, headings: npt.NDArray[np.int64] | None) -> TeamEpochResult:
        """Every UAV flies one epoch on its heading (None: the random first epoch)."""
        if self.ended:
            raise RunError("the mission has ended: start a new one")
        ep, rng = self.team.episode, self.rng
        k_uavs, m_src = self.team.n_uavs, self.team.n_sources
        first = self.epochs == 0
        if headings is None:
            if not first:
                raise RunError("only the first epoch flies random headings")
            headings = np.array([int(rng.integers(0, N_HEADINGS)) for _ in range(k_uavs)])
        headings = np.asarray(headings, dtype=np.int64)
        if headings.shape != (k_uavs,) or np.any((headings < 0) | (headings >= N_HEADINGS)):
            raise RunError(
                f"team navigator {self.team.label!r} chose headings {headings.tolist()}: it "
                f"must return {k_uavs} headings in 0..7"
            )
        self._move_sources()
        n = ep.n_samples
        samples = np.full((k_uavs, m_src, n), np.nan)
        flown_heading = np.zeros(k_uavs, dtype=np.int64)
        flown = np.zeros(k_uavs)
        reached = np.zeros((k_uavs, m_src), dtype=np.bool_)
        epoch_redraws = np.zeros(k_uavs, dtype=np.int64)
        tables, sites, scratch, means = self.tables, self.sites, self.scratch, self.means
        for k in range(k_uavs):
            p = self.params[k]
            x, y = float(self.x[k]), float(self.y[k])
            e = Epoch._make(
                step(p[0], tables[0], sites[0], rng, scratch[0], x, y, self.t,
                     float(means[k, 0]), int(headings[k]), samples[k, 0])
            )  # fmt: skip
            means[k, 0] = e.rss_avg_dbm
            reached[k, 0] = e.terminated
            for j in range(1, m_src):
                mean, d2 = sense_source(
                    p[j], tables[j], sites[j], rng, scratch[j], x, y, self.t,
                    e.heading_flown, e.flown_m, samples[k, j],
                )  # fmt: skip
                means[k, j] = mean
                reached[k, j] = reached_source(p[j], rss_state_of(mean, self.edges), d2)
            self.x[k], self.y[k] = e.x_m, e.y_m
            flown_heading[k], flown[k] = e.heading_flown, e.flown_m
            epoch_redraws[k] = e.redraws
            self.redraws[k] += e.redraws
            self.metres[k] += e.flown_m
        self.t += ep.window_s
        self.epochs += 1
        for j in range(m_src):
            if self.found_by[j] < 0 and reached[:, j].any():
                self.found_by[j] = int(np.argmax(reached[:, j]))
                self.found_time[j] = self.t
        if self.per_source:
            rss, window = means.copy(), samples
        else:
            rss = np.empty((k_uavs, 1))
            window = np.empty((k_uavs, 1, n))
            for k in range(k_uavs):
                rss[k, 0], window[k, 0] = sum_readings(samples[k], self.linear, self.floor_dbm)
        self.done = bool((self.found_by >= 0).all())
        self.truncated = (not self.done) and self.t >= ep.t_max_s - TIME_EPS_S
        if self._trace:
            self.log_t.append(self.t)
            self.log_uav.append(np.stack([self.x, self.y], axis=1))
            self.log_src.append(np.array([tr.at(self.t) for tr in self.world.tracks]))
            self.log_rss.append(rss)
            self.log_samples.append(window)
        return TeamEpochResult(
            time_s=self.t, x_m=self.x.copy(), y_m=self.y.copy(), heading_chosen=headings.copy(),
            heading_flown=flown_heading, flown_m=flown, rss_avg_dbm=rss, samples_dbm=window,
            found=self.found_by >= 0, first=first, redraws=epoch_redraws,
            found_by=self.found_by.copy(),
        )  # fmt: skip

    def outcome(self) -> TeamOutcome:
        """The mission's outcome so far (with its team oracle)."""
        return TeamOutcome(
            self.t, self.done, self.epochs, self.found_time.copy(), self.found_by.copy(),
            self.metres.copy(), self.redraws.copy(), self.team.oracle_time_s(self.world),
            self.world,
        )  # fmt: skip

    def trace(self, belief: list[npt.NDArray[np.float64]] | None = None) -> TeamTrace:
        """The logged mission (needs ``trace=True``)."""
        if not self._trace:
            raise RunError("this mission was not logged: create it with trace=True")
        return TeamTrace(
            time_s=np.array(self.log_t), uav_m=np.array(self.log_uav),
            source_m=np.array(self.log_src), rss_avg_dbm=np.array(self.log_rss),
            samples_dbm=np.array(self.log_samples), found_time_s=self.found_time.copy(),
            belief=belief,
        )  # fmt: skip


def run_mission(
    team: TeamSpec, seed: int, index: int = 0, *, stream: Sequence[int] = (),
    trace: bool = False,
) -> tuple[TeamOutcome, TeamTrace | None]:  # fmt: skip
    """Mission ``index`` of the cell under root ``seed``; with ``trace``, its full log too."""
    mission = Mission(team, seed, index, stream=stream, trace=trace)
    nav = team.team_agent.team_navigator(team.view, mission.rng)
    first = nav.first_headings(mission.rng)
    result = mission.fly(None if first is None else np.asarray(first, dtype=np.int64))
    while True:
        nav.observe(result, mission.rng)
        if mission.ended:
            break
        result = mission.fly(np.asarray(nav.choose(mission.rng), dtype=np.int64))
    outcome = mission.outcome()
    return outcome, (mission.trace(nav.belief()) if trace else None)


def rss_state_of(mean_dbm: float, edges: npt.NDArray[np.float64]) -> int:
    """The 0-based Table 1 state of a reading (the compiled learners' ``rss_state``)."""
    from rfseek.agents.tabular import rss_state

    return int(rss_state(mean_dbm, edges))


# -- batches -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class TeamBatchResult:
    """Per-mission outcomes of a batch: (n,) arrays unless stated (M sources, K UAVs)."""

    mission: npt.NDArray[np.int64]
    time_s: npt.NDArray[np.float64]  # when the last source was found, or T_max
    success: npt.NDArray[np.bool_]  # every source found (False: truncated, censored)
    epochs: npt.NDArray[np.int64]
    found_time_s: npt.NDArray[np.float64]  # (n, M) [s], NaN: not found
    found_by: npt.NDArray[np.int64]  # (n, M), −1: not found
    metres_flown: npt.NDArray[np.float64]  # (n, K) [m]
    redraws: npt.NDArray[np.int64]  # (n, K)
    oracle_time_s: npt.NDArray[np.float64]  # the team oracle per mission [s]

    @property
    def n(self) -> int:
        """Number of missions."""
        return int(self.mission.shape[0])

    @property
    def time_ratio(self) -> npt.NDArray[np.float64]:
        """Mission time over the team oracle's (NaN where truncated)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.success, self.time_s / self.oracle_time_s, np.nan)

    @property
    def columns(self) -> tuple[str, ...]:
        """The columns of ``rows``."""
        m, k = self.found_time_s.shape[1], self.metres_flown.shape[1]
        return (
            "mission", "time_s", "success", "epochs", "sources_found", "metres_flown",
            "redraws", "oracle_time_s", "time_ratio",
            *(f"source{j + 1}_found_s" for j in range(m)),
            *(f"source{j + 1}_found_by" for j in range(m)),
            *(f"uav{i + 1}_metres_flown" for i in range(k)),
        )  # fmt: skip

    def rows(self) -> list[dict[str, float | int | bool]]:
        """One dict per mission with the ``columns`` (UAVs and sources counted from 1)."""
        ratio = self.time_ratio
        out: list[dict[str, float | int | bool]] = []
        for i in range(self.n):
            row: dict[str, float | int | bool] = {
                "mission": int(self.mission[i]),
                "time_s": float(self.time_s[i]),
                "success": bool(self.success[i]),
                "epochs": int(self.epochs[i]),
                "sources_found": int((self.found_by[i] >= 0).sum()),
                "metres_flown": float(self.metres_flown[i].sum()),
                "redraws": int(self.redraws[i].sum()),
                "oracle_time_s": float(self.oracle_time_s[i]),
                "time_ratio": float(ratio[i]),
            }
            for j, v in enumerate(self.found_time_s[i]):
                row[f"source{j + 1}_found_s"] = float(v)
            for j, v in enumerate(self.found_by[i]):
                row[f"source{j + 1}_found_by"] = int(v) + 1 if v >= 0 else 0
            for k, v in enumerate(self.metres_flown[i]):
                row[f"uav{k + 1}_metres_flown"] = float(v)
            out.append(row)
        return out


def _stack(outcomes: list[TeamOutcome], first: int) -> TeamBatchResult:
    n = len(outcomes)
    return TeamBatchResult(
        mission=np.arange(first, first + n, dtype=np.int64),
        time_s=np.array([o.time_s for o in outcomes], dtype=np.float64),
        success=np.array([o.success for o in outcomes], dtype=np.bool_),
        epochs=np.array([o.epochs for o in outcomes], dtype=np.int64),
        found_time_s=np.array([o.found_time_s for o in outcomes], dtype=np.float64).reshape(n, -1),
        found_by=np.array([o.found_by for o in outcomes], dtype=np.int64).reshape(n, -1),
        metres_flown=np.array([o.metres_flown for o in outcomes]).reshape(n, -1),
        redraws=np.array([o.redraws for o in outcomes], dtype=np.int64).reshape(n, -1),
        oracle_time_s=np.array([o.oracle_time_s for o in outcomes], dtype=np.float64),
    )


def _merge(parts: list[TeamBatchResult]) -> TeamBatchResult:
    parts = sorted((p for p in parts if p.n), key=lambda r: int(r.mission[0]))

    def cat(name: str) -> Any:
        return np.concatenate([getattr(r, name) for r in parts])

    return TeamBatchResult(**{f: cat(f) for f in TeamBatchResult.__dataclass_fields__})


def _chunk(
    team: TeamSpec, n: int, seed: int, first: int, stream: tuple[int, ...]
) -> TeamBatchResult:
    """Missions ``first .. first + n − 1`` here, one after the other."""
    return _stack([run_mission(team, seed, first + i, stream=stream)[0] for i in range(n)], first)


def _chunk_at(
    team: TeamSpec, seed: int, stream: tuple[int, ...], first: int, n: int
) -> TeamBatchResult:
    """``_chunk`` with the chunk's bounds last (``batch.run_chunks_on_processes``' form)."""
    return _chunk(team, n, seed, first, stream)


def run_team_batch(
    team: TeamSpec,
    n_missions: int,
    seed: int,
    *,
    first_mission: int = 0,
    stream: Sequence[int] = (),
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> TeamBatchResult:
    """Missions ``first_mission .. first_mission + n_missions − 1`` of a team cell.

    The mission loop runs in Python around the compiled kernels (it holds the GIL), so with
    ``workers`` > 1 the missions go to spawned processes in chunks; each mission's result
    depends on the seed and its index only, never on the worker count.
    """
    if n_missions < 1 or int(n_missions) != n_missions:
        raise ConfigError(f"missions must be a positive integer, got {n_missions!r}")
    if workers is not None and workers < 1:
        raise ConfigError(f"workers must be >= 1, got {workers!r}")
    n_workers = min(workers or default_workers(), n_missions)
    stream = tuple(stream)
    if n_workers == 1 or multiprocessing.current_process().daemon:
        outcomes = []
        for i in range(n_missions):
            outcomes.append(run_mission(team, seed, first_mission + i, stream=stream)[0])
            if progress is not None:
                progress(1)
        return _stack(outcomes, first_mission)
    chunk = functools.partial(_chunk_at, team, seed, stream)
    parts = run_chunks_on_processes(chunk, first_mission, n_missions, n_workers, progress)
    return _merge(parts)
