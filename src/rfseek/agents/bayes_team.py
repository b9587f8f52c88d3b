"""``bayes-team``: K UAVs sharing one grid posterior per source (issue 16, docs/model.md §4.12).

The team keeps one grid filter per source, on ``bayes``'s hypothesis grid (``hypothesis_grid``:
one hypothesis per free block of about ``grid_m``), with ``bayes``'s likelihood of a window
average (agents/bayes.py, docs/model.md §4.7): every UAV's reading of source m updates source
m's posterior (the measurements are broadcast), so K UAVs gather K readings per epoch.

The first epoch (``first_epoch = "prior"``, K ≥ 2): before any reading, each UAV flies the
planner's heading toward the hypothesis nearest the prior-weighted centroid of its *share*
(the hypotheses nearer to it than to any other UAV through free space); ``random``, and one
UAV, leave the engine's random first epoch.

Each epoch:

1. **Predict** (moving sources only, ``walk`` or ``path``): a diffusion step of per-axis
   spread σ = ``diffusion_scale`` · v · Δt, with v the fastest walking speed of the view
   (``path``: ``path_speed_mps``) and Δt the epoch's duration: ``n`` steps of a lazy random walk
   on the free blocks' 4-neighbour graph (``block_adjacency``: two blocks are neighbours when a
   free cell of one shares a side with a free cell of the other), each moving a fraction q ≤
   ``MAX_WALK_RATE`` of a block's mass to each neighbour, n·2q·h² = σ² (h the block spacing). It
   conserves mass exactly, keeps it on free blocks and moves it only through free space
   (never across a wall). A still source skips it: its filter is ``bayes``'s to the last bit.
2. **Update**: every UAV's reading of each unfound source, ``bayes``'s Normal likelihood.
3. **Targets**: the MAP of every unfound source's posterior; when K exceeds the unfound count
   U, the K − U extra UAVs go to further modes (``pick_peaks``: greedy peak picking with a
   suppression radius, a mode counting only if its unsuppressed mass within the radius is at
   least ``min_peak_mass``), one at a time to the source whose chosen modes cover the least
   posterior mass (the most uncertain one).
4. **Assignment**: UAVs to targets by their free-space travel cost (the geodesic distance
   field of each target read at each UAV, §1.5), ``scipy.optimize.linear_sum_assignment``;
   a UAV left over (more UAVs than distinct modes) joins its cheapest target. An assignment is
   kept (hysteresis) for ``hold_epochs`` epochs while every held target finds a new target of
   the same source within ``retarget_m`` (the held UAV follows it there) and no two held
   targets merge; a found source's UAVs, a mode that moved or vanished, re-assign at once.
5. **Planning**: each UAV flies ``bayes``'s planner toward its target (the feasible heading
   whose end point is nearest on the target's distance field, a revisit penalty on its own
   visits, a two-move look-ahead).

Found sources (``TeamEpochResult.found``) drop out of the targets and their filters stop.

Readings summed over the sources (``TeamView.per_source = False``) are modelled for one source
only (M = 1: the sum is that source's reading, exactly the per-source filter); M ≥ 2 summed
sources are refused with one line: a sound filter of the sum needs a joint posterior over M
positions, not built here.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.optimize import linear_sum_assignment

from rfseek.errors import ConfigError, check_nonnegative, check_positive
from rfseek.world.geometry import N_HEADINGS

from .bayes import (
    BayesAgent,
    HypothesisGrid,
    fade_stats_db,
    field_at,
    geodesic_field,
    heading_moves,
    hypothesis_grid,
    window_pathloss_db,
)
from .team_base import TeamNavigator

if TYPE_CHECKING:
    from rfseek.radio import Channel
    from rfseek.world.distance import WallsGrid

    from .base import Navigator
    from .team_base import TeamEpochResult, TeamView
    from .view import NavigatorView

__all__ = [
    "TEAM_AGENTS",
    "BayesTeamAgent",
    "BayesTeamNavigator",
    "SourceFilter",
    "assign_targets",
    "block_adjacency",
    "diffuse",
    "pick_peaks",
    "plan_routes",
    "window_pathloss_db",
]

MAX_WALK_RATE = 0.2  # q: most of a block's mass moved to each neighbour per walk step [-]
UNREACHABLE_COST_M = 1e9  # travel cost of a target a UAV cannot reach through free space [m]
MASS_FLOOR = 1e-300  # smallest probability kept in a moving source's log posterior
MOVE_CACHE_SIZE = 20_000  # points whose moves a UAV remembers (as bayes.py)
ASSIGNMENTS = ("makespan", "sum")  # BayesTeamAgent.assignment's rules
FIRST_EPOCHS = ("random", "prior")  # BayesTeamAgent.first_epoch's rules
ROUTE_SEARCH_LIMIT = 4096  # most owner choices (K^U) ``plan_routes`` searches exhaustively
ROUTE_SEARCH_SOURCES = 5  # most unfound sources it searches exhaustively (orders ≤ 5!)

Moves = tuple[npt.NDArray[np.bool_], npt.NDArray[np.float64], npt.NDArray[np.float64]]
"""``heading_moves``'s (feasible (8,), end x (8,) [m], end y (8,) [m])."""


# -- the filter ---------------------------------------------------------------------------


class SourceFilter:
    """One source's grid posterior over the H hypotheses, with P_tx known.

    A still source keeps ``bayes``'s sufficient statistics S0 = Σ w, S1 = Σ w·r, S2 = Σ w·r² of
    the weighted residuals r = P̄ − (−PL̄ + b), so its posterior is ``bayes``'s to the last bit;
    a moving one keeps its log posterior, since the predict step mixes hypotheses.
    """

    def __init__(self, log_prior: npt.NDArray[np.float64], p_tx_dbm: float, moving: bool):
        self.log_prior = log_prior
        self.p_tx_dbm = p_tx_dbm
        self.moving = moving
        self.s0 = 0.0
        self.s1 = np.zeros(log_prior.shape[0])
        self.s2 = np.zeros(log_prior.shape[0])
        self.log_w = np.array(log_prior, dtype=np.float64)  # moving: log posterior (unnormed)

    def update(self, resid_db: npt.NDArray[np.float64], weight: float) -> None:
        """Fold one reading's residuals r (H,) [dB] of weight w = 1/σ² [1/dB²] in."""
        if self.moving:
            d = resid_db - self.p_tx_dbm
            self.log_w -= 0.5 * weight * d * d
            self.log_w -= float(self.log_w.max())
        else:
            self.s0 += weight
            self.s1 += weight * resid_db
            self.s2 += weight * resid_db * resid_db

    def log_posterior(self) -> npt.NDArray[np.float64]:
        """(H,) log posterior, normalised (log Σ exp = 0); the still case is
        ``BayesNavigator.log_posterior`` with P_tx known."""
        if self.moving:
            log_p = self.log_w
        else:
            p = self.p_tx_dbm
            if self.s0 == 0.0:
                log_l = np.zeros_like(self.s1)
            else:
                log_l = -0.5 * (self.s2 - 2.0 * p * self.s1 + p * p * self.s0)
            log_p = log_l + self.log_prior
        top = float(log_p.max())
        return np.asarray(log_p - (top + math.log(float(np.exp(log_p - top).sum()))))

    def posterior(self) -> npt.NDArray[np.float64]:
        """(H,) posterior probability per hypothesis."""
        return np.exp(self.log_posterior())

    def predict(self, adjacency: sparse.csr_array, spacing_m: float, sigma_m: float) -> None:
        """The motion model: ``diffuse`` the posterior by a per-axis spread ``sigma_m`` [m]."""
        if not self.moving or sigma_m <= 0.0:
            return
        p = diffuse(self.posterior(), adjacency, spacing_m, sigma_m)
        self.log_w = np.log(np.maximum(p, MASS_FLOOR))


@functools.lru_cache(maxsize=16)
def block_adjacency(plan: WallsGrid, grid_m: float) -> sparse.csr_array:
    """(H, H) 0/1 symmetric adjacency of ``hypothesis_grid(plan, grid_m)``'s blocks: two
    blocks are neighbours when a free cell of one shares a side with a free cell of the other
    (so a wall between them, unless a door crosses it, separates them). Cached."""
    grid = hypothesis_grid(plan, grid_m)
    edges = sparse.coo_array(grid.graph)
    side = np.abs(edges.data - plan.cell_m) <= 1e-9 * plan.cell_m  # orthogonal fine edges
    a = grid.block_of_cell[edges.row[side]]
    b = grid.block_of_cell[edges.col[side]]
    keep = a != b
    n = grid.xy_m.shape[0]
    adj = sparse.csr_array(
        (np.ones(int(keep.sum())), (a[keep], b[keep])), shape=(n, n), dtype=np.float64
    )
    adj.sum_duplicates()
    adj.data[:] = 1.0
    return adj


def block_spacing_m(plan: WallsGrid, grid_m: float) -> float:
    """Spacing of ``hypothesis_grid``'s blocks [m] (its rounding of ``grid_m`` to cells)."""
    return max(1, round(grid_m / plan.cell_m)) * plan.cell_m


def diffuse(
    p: npt.NDArray[np.float64], adjacency: sparse.csr_array, spacing_m: float, sigma_m: float
) -> npt.NDArray[np.float64]:
    """A posterior ``p`` (H,) after a random walk of per-axis spread ``sigma_m`` [m] on the
    blocks' graph (``adjacency``, spacing ``spacing_m`` [m]).

    n steps, each moving a fraction q of every block's mass to each of its neighbours and
    keeping the rest (1 − q·degree ≥ 0): per axis, a step's variance is 2q·h² in the open, so
    n = ⌈σ² / (2·MAX_WALK_RATE·h²)⌉ and q = σ² / (2n·h²). The transition's columns sum to one:
    mass is conserved exactly and stays on the graph's nodes (free blocks).
    """
    var = sigma_m * sigma_m / (spacing_m * spacing_m)
    if var <= 0.0:
        return np.array(p, dtype=np.float64)
    n = max(1, math.ceil(var / (2.0 * MAX_WALK_RATE)))
    q = var / (2.0 * n)
    degree = np.asarray(adjacency.sum(axis=0)).ravel()
    out = np.array(p, dtype=np.float64)
    for _ in range(n):
        out = out * (1.0 - q * degree) + q * (adjacency @ out)
    return out


# -- targets and assignment ---------------------------------------------------------------


def pick_peaks(
    log_post: npt.NDArray[np.float64],
    xy_m: npt.NDArray[np.float64],
    n_peaks: int,
    radius_m: float,
    min_mass: float,
) -> list[tuple[int, float]]:
    """Up to ``n_peaks`` separated modes of a posterior: [(hypothesis, mass)].

    Greedy peak picking with suppression: the first peak is the MAP (``np.argmax``, as
    ``bayes``); each next one the most probable hypothesis not within ``radius_m`` [m] of an
    earlier peak. A peak's mass is the unsuppressed posterior within ``radius_m`` of it; a
    later peak with less than ``min_mass`` ends the list.
    """
    post = np.exp(log_post)
    free = np.ones(post.shape[0], dtype=np.bool_)
    peaks: list[tuple[int, float]] = []
    while len(peaks) < n_peaks and free.any():
        h = int(np.argmax(np.where(free, log_post, -np.inf)))
        near = free & (np.hypot(xy_m[:, 0] - xy_m[h, 0], xy_m[:, 1] - xy_m[h, 1]) <= radius_m)
        mass = float(post[near].sum())
        if peaks and mass < min_mass:
            break
        peaks.append((h, mass))
        free &= ~near
    return peaks


def assign_targets(cost_m: npt.NDArray[np.float64]) -> npt.NDArray[np.int64]:
    """(K,) target of each UAV from the (K, T) travel costs [m]: a minimum-cost assignment
    (``linear_sum_assignment``, every target at most one UAV); a UAV left over (K > T) joins
    its cheapest target. Unreachable (infinite) costs count as ``UNREACHABLE_COST_M``."""
    cost = np.where(np.isfinite(cost_m), cost_m, UNREACHABLE_COST_M)
    rows, cols = linear_sum_assignment(cost)
    target = np.argmin(cost, axis=1).astype(np.int64)
    target[rows] = cols
    return target


def _route_key(
    owner: tuple[int, ...], uav_m: npt.NDArray[np.float64], between_m: npt.NDArray[np.float64]
) -> tuple[float, float, list[list[int]]]:
    """(latest arrival [m], sum of arrivals [m], per UAV its best order) of one owner choice."""
    k_uavs = uav_m.shape[0]
    latest, total = 0.0, 0.0
    routes: list[list[int]] = []
    for k in range(k_uavs):
        mine = [j for j, o in enumerate(owner) if o == k]
        best: tuple[float, float, list[int]] = (0.0, 0.0, [])
        if mine:
            best = (math.inf, math.inf, [])
            for order in itertools.permutations(mine):
                arrive = float(uav_m[k, order[0]])
                worst, acc = arrive, arrive
                for a, b in itertools.pairwise(order):
                    arrive += float(between_m[a, b])
                    worst, acc = max(worst, arrive), acc + arrive
                if (worst, acc) < best[:2]:
                    best = (worst, acc, list(order))
        latest, total = max(latest, best[0]), total + best[1]
        routes.append(best[2])
    return latest, total, routes


def plan_routes(
    uav_m: npt.NDArray[np.float64], between_m: npt.NDArray[np.float64]
) -> list[list[int]]:
    """Per UAV the sources it visits, in order, from the (K, U) travel costs UAV → source and
    the (U, U) costs source → source [m]: the routes whose latest arrival is earliest (the
    mission ends with the last source found), ties broken by the sum of arrivals.

    Exhaustive over every owner per source (K^U choices, each UAV's best order) while K^U ≤
    ``ROUTE_SEARCH_LIMIT`` and U ≤ ``ROUTE_SEARCH_SOURCES``; beyond that the max-min rule
    (repeatedly, the source whose earliest arrival by any UAV, after that UAV's route so far,
    is latest goes to that UAV). Unreachable (infinite) costs count as ``UNREACHABLE_COST_M``.
    """
    cost = np.where(np.isfinite(uav_m), uav_m, UNREACHABLE_COST_M)
    between = np.where(np.isfinite(between_m), between_m, UNREACHABLE_COST_M)
    k_uavs, n_src = cost.shape
    if n_src <= ROUTE_SEARCH_SOURCES and k_uavs**n_src <= ROUTE_SEARCH_LIMIT:
        best: tuple[float, float, list[list[int]]] | None = None
        for owner in itertools.product(range(k_uavs), repeat=n_src):
            key = _route_key(owner, cost, between)
            if best is None or key[:2] < best[:2]:
                best = key
        assert best is not None
        return best[2]
    routes: list[list[int]] = [[] for _ in range(k_uavs)]
    free_at = np.zeros(k_uavs)  # (K,) arrival at each UAV's last source so far [m]
    left = list(range(n_src))
    while left:
        arrive = np.array(
            [[free_at[k] + (between[routes[k][-1], j] if routes[k] else cost[k, j])
              for k in range(k_uavs)] for j in left]
        )  # fmt: skip
        row = int(np.argmax(arrive.min(axis=1)))
        k = int(np.argmin(arrive[row]))
        routes[k].append(left.pop(row))
        free_at[k] = arrive[row, k]
    return routes


# -- the record ---------------------------------------------------------------------------


@dataclass(frozen=True)
class BayesTeamAgent:
    """Parameters of ``bayes-team`` (docs/model.md §4.12); the filter's are ``bayes``'s.

    Args:
        grid_m: spacing of the source hypotheses [m] (rounded to whole map cells).
        decorrelation_wavelengths: ℓ_c / λ, the flown distance per independent fade.
        model_sigma_db: σ_model, added in quadrature to the fade's spread [dB] (*assumed*).
        path_points: most path points per window for the mean path loss.
        revisit_penalty: extra cost per earlier visit of an end point's block by the same UAV,
            in steps [-].
        suppression_radius_m: modes of one posterior closer than this are one mode [m]
            (*assumed*).
        min_peak_mass: a further mode needs this much posterior mass within the suppression
            radius [-] (*assumed*).
        hold_epochs: epochs an assignment is kept while its targets stay put (*assumed*).
        retarget_m: a held target follows its source's mode within this distance; a farther
            move re-assigns [m] (*assumed*).
        diffusion_scale: σ of the predict step per v·Δt [-] (*assumed*).
        path_speed_mps: speed assumed for a ``path`` source, whose speed the view does not
            give [m/s] (*assumed*: a brisk walk).
        assignment: how the unfound sources' MAPs are shared out: ``makespan`` (routes: the
            latest arrival over sources first, then their sum, a UAV may take several in
            turn) or ``sum`` (one minimum-total-cost assignment of all targets, before
            session 18).
        reach_m: how far from a source a UAV finds it, taken off every leg of a route
            (``makespan``) [m] (*assumed*: the paper's rule is met about 3.9 m out on
            average, docs/model.md §5.1; the radius rule at r_v = 5 m).
        first_epoch: ``prior`` (each UAV toward the centre of its share of the floor, K ≥ 2)
            or ``random`` (the engine's draw, before session 19).
    """

    grid_m: float = BayesAgent.grid_m
    decorrelation_wavelengths: float = BayesAgent.decorrelation_wavelengths
    model_sigma_db: float = BayesAgent.model_sigma_db
    path_points: int = BayesAgent.path_points
    revisit_penalty: float = BayesAgent.revisit_penalty
    suppression_radius_m: float = 5.0
    min_peak_mass: float = 1e-3
    hold_epochs: int = 3
    retarget_m: float = 3.0
    diffusion_scale: float = 1.0
    path_speed_mps: float = 1.4
    assignment: str = "makespan"
    reach_m: float = 4.0
    first_epoch: str = "prior"

    def __post_init__(self) -> None:
        check_positive("grid_m", self.grid_m, "m")
        check_positive("decorrelation_wavelengths", self.decorrelation_wavelengths)
        check_nonnegative("model_sigma_db", self.model_sigma_db, "dB")
        check_nonnegative("revisit_penalty", self.revisit_penalty)
        check_positive("suppression_radius_m", self.suppression_radius_m, "m")
        check_nonnegative("retarget_m", self.retarget_m, "m")
        check_nonnegative("diffusion_scale", self.diffusion_scale)
        check_nonnegative("reach_m", self.reach_m, "m")
        check_positive("path_speed_mps", self.path_speed_mps, "m/s")
        if self.first_epoch not in FIRST_EPOCHS:
            raise ConfigError(
                f"first_epoch must be one of {', '.join(FIRST_EPOCHS)}, got {self.first_epoch!r}"
            )
        if self.assignment not in ASSIGNMENTS:
            raise ConfigError(
                f"assignment must be one of {', '.join(ASSIGNMENTS)}, got {self.assignment!r}"
            )
        if not 0.0 <= self.min_peak_mass < 1.0:
            raise ConfigError(f"min_peak_mass must be in [0, 1), got {self.min_peak_mass!r}")
        for name in ("path_points", "hold_epochs"):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < 1:
                raise ConfigError(f"{name} must be an integer >= 1, got {value!r}")

    @property
    def label(self) -> str:
        """Short name: the registry name."""
        return "bayes-team"

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> Navigator:
        """Flown alone (one UAV, one source): ``bayes`` with the same filter parameters, which
        is what the team filter reduces to (tests/agents/test_bayes_team.py)."""
        return self.single().navigator(view, rng)

    def single(self) -> BayesAgent:
        """The one-UAV navigator this team filter reduces to: ``bayes`` with its parameters."""
        return BayesAgent(
            grid_m=self.grid_m,
            decorrelation_wavelengths=self.decorrelation_wavelengths,
            model_sigma_db=self.model_sigma_db,
            path_points=self.path_points,
            revisit_penalty=self.revisit_penalty,
        )

    def team_navigator(self, view: TeamView, rng: np.random.Generator) -> BayesTeamNavigator:
        """A fresh team with a uniform prior per source over the free space."""
        first = view.uavs[0]
        if not view.per_source and view.n_sources > 1:
            raise ConfigError(
                f"bayes-team: summed readings of {view.n_sources} sources are not modelled; "
                "use per-source readings (packets carry an ID, the default) or one source"
            )
        if first.channel.fading.generator == "none" and self.model_sigma_db == 0.0:
            raise ConfigError(
                "bayes-team: without fading the readings are exact; set model_sigma_db > 0 dB"
            )

        def model(ch: Channel) -> tuple[object, ...]:  # what the filter reads of a channel
            return (ch.pathloss, ch.p_tx_dbm, ch.fading, ch.average)

        for uav in view.uavs[1:]:
            if uav.grid != first.grid or model(uav.channel) != model(first.channel):
                raise ConfigError(
                    "bayes-team: every UAV must see the same floor plan and channel model"
                )
        return BayesTeamNavigator(self, view)


# -- the navigator ------------------------------------------------------------------------


class BayesTeamNavigator(TeamNavigator):
    """One mission of ``bayes-team``: M shared filters, the assignment, K planners."""

    def __init__(self, params: BayesTeamAgent, view: TeamView) -> None:
        self.params = params
        self.view = view
        first = view.uavs[0]
        self.plan = first.grid
        self.channel = first.channel
        self.walls = np.asarray(self.plan.walls)
        self.grid: HypothesisGrid = hypothesis_grid(self.plan, params.grid_m)
        moving = view.source_motion != "still"
        p_tx = view.p_tx_dbm or (float(self.channel.p_tx_dbm),) * view.n_sources
        self.filters = [SourceFilter(self.grid.log_prior, float(p), moving) for p in p_tx]
        self.found = np.zeros(view.n_sources, dtype=np.bool_)
        self.adjacency = block_adjacency(self.plan, params.grid_m)
        self.spacing_m = block_spacing_m(self.plan, params.grid_m)
        self.source_speed_mps = 0.0  # [m/s] the motion model's speed (still: none)
        if view.source_motion == "walk" and view.walk_speed_mps is not None:
            self.source_speed_mps = float(max(view.walk_speed_mps))
        elif moving:
            self.source_speed_mps = params.path_speed_mps
        self.time_s = 0.0
        k = view.n_uavs
        self.x_m = np.array([u.start_m[0] for u in view.uavs])
        self.y_m = np.array([u.start_m[1] for u in view.uavs])
        self._hx = self.grid.xy_m[:, :1]  # (H, 1) [m]
        self._hy = self.grid.xy_m[:, 1:]
        self._along_m = [self._sample_points_m(u, params.path_points) for u in view.uavs]
        self.decorrelation_m = params.decorrelation_wavelengths * self.channel.fading.wavelength_m
        self.visits: list[dict[int, int]] = [{} for _ in range(k)]
        self._move_cache: list[dict[tuple[float, float], Moves]] = [{} for _ in range(k)]
        # The held assignment: per UAV (source, hypothesis), and the epochs it has been held.
        self.held: list[tuple[int, int]] | None = None
        self.held_epochs = 0
        self.epochs = 0

    @staticmethod
    def _sample_points_m(uav: NavigatorView, path_points: int) -> npt.NDArray[np.float64]:
        """Distance along the leg of up to ``path_points`` of the window's samples [m]."""
        n = uav.n_samples
        sample = np.linspace(1.0, n, min(n, int(path_points))).round()
        return np.asarray(sample * (uav.step_m / n))

    # -- the filters --------------------------------------------------------------------

    def log_posteriors(self) -> list[npt.NDArray[np.float64]]:
        """Per source, (H,) normalised log posterior over ``grid.xy_m``."""
        return [f.log_posterior() for f in self.filters]

    def belief(self) -> list[npt.NDArray[np.float64]]:
        """Per source, (H, 3) [x [m], y [m], posterior probability]."""
        return [np.column_stack([self.grid.xy_m, f.posterior()]) for f in self.filters]

    def observe(self, result: TeamEpochResult, rng: np.random.Generator) -> None:
        """Predict (moving sources), fold every UAV's readings in, move the UAVs, drop the
        sources found."""
        dt_s = float(result.time_s) - self.time_s
        sigma_m = self.params.diffusion_scale * self.source_speed_mps * dt_s
        active = [m for m in range(self.view.n_sources) if not self.found[m]]
        for m in active:
            self.filters[m].predict(self.adjacency, self.spacing_m, sigma_m)
        rss = np.asarray(result.rss_avg_dbm, dtype=np.float64).reshape(self.view.n_uavs, -1)
        for k, uav in enumerate(self.view.uavs):
            flown_m = float(result.flown_m[k])
            heading = int(result.heading_flown[k])
            travelled = flown_m if self.channel.fading.domain == "spatial" else uav.step_m
            n_eff = min(float(uav.n_samples), 1.0 + travelled / self.decorrelation_m)
            bias, fade_sd = fade_stats_db(self.channel, n_eff)
            weight = 1.0 / (fade_sd**2 + self.params.model_sigma_db**2)
            loss = window_pathloss_db(
                self.channel.pathloss.lines, self.channel.average, self._hx, self._hy,
                self._along_m[k], float(self.x_m[k]), float(self.y_m[k]), heading, flown_m,
            )  # fmt: skip
            base = bias - loss
            for m in active:
                self.filters[m].update(rss[k, m] - base, weight)
        self.x_m = np.array(result.x_m, dtype=np.float64)
        self.y_m = np.array(result.y_m, dtype=np.float64)
        self.time_s = float(result.time_s)
        self.found = self.found | np.asarray(result.found, dtype=np.bool_)
        self.epochs += 1
        for k in range(self.view.n_uavs):
            block = self._block_at(float(self.x_m[k]), float(self.y_m[k]))
            self.visits[k][block] = self.visits[k].get(block, 0) + 1

    # -- targets and assignment ---------------------------------------------------------

    def targets(self, n_targets: int | None = None) -> list[tuple[int, int]]:
        """The targets, [(source, hypothesis)]: every unfound source's MAP, then, up to
        ``n_targets`` (default K), a further mode of the source whose modes cover the least
        mass."""
        k = self.view.n_uavs if n_targets is None else n_targets
        unfound = [m for m in range(self.view.n_sources) if not self.found[m]]
        p = self.params
        peaks = {
            m: pick_peaks(
                self.filters[m].log_posterior(),
                self.grid.xy_m,
                max(1, k - len(unfound) + 1),
                p.suppression_radius_m,
                p.min_peak_mass,
            )
            for m in unfound
        }
        chosen = [(m, peaks[m][0][0]) for m in unfound]
        used = {m: 1 for m in unfound}
        covered = {m: peaks[m][0][1] for m in unfound}
        while len(chosen) < k:
            open_ = [m for m in unfound if used[m] < len(peaks[m])]
            if not open_:
                break
            m = min(open_, key=lambda s: (covered[s], s))
            h, mass = peaks[m][used[m]]
            chosen.append((m, h))
            used[m] += 1
            covered[m] += mass
        return chosen

    def travel_cost_m(
        self,
        targets: list[tuple[int, int]],
        from_m: npt.NDArray[np.float64] | None = None,
    ) -> npt.NDArray[np.float64]:
        """(P, T) free-space distance to each target [m] from each point of ``from_m``
        (P, 2) [m], by default the K UAVs."""
        x_m, y_m = (self.x_m, self.y_m) if from_m is None else (from_m[:, 0], from_m[:, 1])
        cost = np.empty((x_m.shape[0], len(targets)))
        for t, (_, h) in enumerate(targets):
            field = geodesic_field(self.plan, int(self.grid.cell_index[h]))
            cost[:, t] = field_at(field, self.walls.shape, self.plan.cell_m, x_m, y_m)
        return cost

    def assignment(self) -> list[tuple[int, int]] | None:
        """Per UAV its (source, hypothesis) target for the next epoch (None: all found);
        updates the held assignment (hysteresis)."""
        unfound = int((~self.found).sum())
        by_routes = self.params.assignment == "makespan"
        # Every mode a UAV might hold: with routes an idle UAV may take any of K − 1 extras.
        targets = self.targets(unfound + self.view.n_uavs - 1 if by_routes else None)
        if not targets:
            self.held = None
            return None
        if self.held is not None and self.held_epochs < self.params.hold_epochs:
            kept = self._follow(self.held, targets)
            if kept is not None:
                self.held = kept
                self.held_epochs += 1
                return kept
        if by_routes:
            self.held = self._route_assignment(targets[:unfound])
        else:
            pick = assign_targets(self.travel_cost_m(targets))
            self.held = [targets[int(t)] for t in pick]
        self.held_epochs = 1
        return self.held

    def _route_assignment(self, maps: list[tuple[int, int]]) -> list[tuple[int, int]]:
        """``makespan``: the MAPs shared out by ``plan_routes`` (each UAV with a route flies
        to its first source), then the idle UAVs to further modes (``targets``) by minimum
        total cost, and any still idle to its cheapest target."""
        cost = self.travel_cost_m(maps)  # (K, U) [m]
        xy = self.grid.xy_m
        between = self.travel_cost_m(maps, xy[[h for _, h in maps]])  # (U, U) [m]
        reach = self.params.reach_m
        routes = plan_routes(np.maximum(cost - reach, 0.0), np.maximum(between - reach, 0.0))
        out: list[tuple[int, int] | None] = [maps[r[0]] if r else None for r in routes]
        idle = [k for k, t in enumerate(out) if t is None]
        if not idle:
            return [t for t in out if t is not None]
        extras = self.targets(len(maps) + len(idle))[len(maps) :]
        every = maps + extras
        every_cost = self.travel_cost_m(every)  # (K, T) [m]
        if extras:
            sub = every_cost[np.ix_(idle, range(len(maps), len(every)))]
            rows, cols = linear_sum_assignment(np.where(np.isfinite(sub), sub, UNREACHABLE_COST_M))
            for r, c in zip(rows, cols, strict=True):
                out[idle[int(r)]] = extras[int(c)]
        for k in idle:
            if out[k] is None:
                out[k] = every[int(np.argmin(every_cost[k]))]
        return [t for t in out if t is not None]

    def _follow(
        self, held: list[tuple[int, int]], targets: list[tuple[int, int]]
    ) -> list[tuple[int, int]] | None:
        """The held targets moved to the nearest new target of the same source within
        ``retarget_m``; None when one has none or two distinct ones merge (re-assign)."""
        xy = self.grid.xy_m
        moved: list[tuple[int, int]] = []
        for m, h in held:
            same = [g for s, g in targets if s == m]
            if not same:
                return None
            d = np.hypot(xy[same, 0] - xy[h, 0], xy[same, 1] - xy[h, 1])
            j = int(np.argmin(d))
            if d[j] > self.params.retarget_m:
                return None
            moved.append((m, same[j]))
        if len(set(moved)) < len(set(held)):
            return None
        return moved

    # -- the planner --------------------------------------------------------------------

    def _cell_at(self, x_m: float, y_m: float) -> int:
        """The flat index of the map cell holding (x_m, y_m) [m] (clipped to the map)."""
        nx = self.walls.shape[1]
        cell = self.plan.cell_m
        ix = min(max(int(x_m / cell), 0), nx - 1)
        iy = min(max(int(y_m / cell), 0), self.walls.shape[0] - 1)
        return iy * nx + ix

    def _block_at(self, x_m: float, y_m: float) -> int:
        return int(self.grid.block_of_cell[self._cell_at(x_m, y_m)])

    def _moves(self, k: int, x_m: float, y_m: float) -> Moves:
        """``heading_moves`` of UAV k from (x_m, y_m), remembered per point."""
        cache = self._move_cache[k]
        moves = cache.get((x_m, y_m))
        if moves is None:
            uav = self.view.uavs[k]
            moves = heading_moves(
                self.walls, uav.cell_m, x_m, y_m, uav.step_m,
                stop_rule=uav.stop_rule, stop_margin_m=uav.stop_margin_m,
            )  # fmt: skip
            if len(cache) < MOVE_CACHE_SIZE:
                cache[(x_m, y_m)] = moves
        return moves

    def _heading(self, k: int, goal_cell: int, rng: np.random.Generator) -> int:
        """UAV k's heading toward ``goal_cell``: ``BayesNavigator.choose`` (agents/bayes.py),
        copied per UAV (its attributes are one UAV's): the feasible heading whose end point
        is nearest on the goal's distance field plus ``revisit_penalty`` steps per earlier
        visit of that block; the look-ahead of two moves when none gains a quarter step."""
        uav = self.view.uavs[k]
        cell_m = uav.cell_m
        shape = self.walls.shape
        x_m, y_m = float(self.x_m[k]), float(self.y_m[k])
        field = geodesic_field(self.plan, goal_cell)
        feasible, ex, ey = self._moves(k, x_m, y_m)
        if not feasible.any():
            return int(rng.integers(0, N_HEADINGS))
        ends = np.flatnonzero(feasible)
        reach = np.full(N_HEADINGS, np.inf)
        reach[ends] = field_at(field, shape, cell_m, ex[ends], ey[ends])
        here = field_at(field, shape, cell_m, np.array([x_m]), np.array([y_m]))
        if not reach.min() < here[0] - 0.25 * uav.step_m:
            for a in ends:
                ok2, ex2, ey2 = self._moves(k, float(ex[a]), float(ey[a]))
                if ok2.any():
                    further = field_at(field, shape, cell_m, ex2[ok2], ey2[ok2]).min()
                    reach[a] = min(reach[a], float(further))
        cost = reach.copy()
        for a in ends:
            seen = self.visits[k].get(self._block_at(ex[a], ey[a]), 0)
            cost[a] += self.params.revisit_penalty * uav.step_m * seen
        best = np.flatnonzero(cost <= cost.min() + 1e-9)
        return int(best[0] if best.shape[0] == 1 else rng.choice(best))

    def first_headings(self, rng: np.random.Generator) -> npt.NDArray[np.int64] | None:
        """``first_epoch = "prior"``: each UAV toward the prior's centre of its share of the
        floor (the hypotheses nearer to it than to any other UAV through free space, prior
        weighted; the share's hypothesis nearest that centroid), by the planner; ``random``:
        None, the engine's random first epoch."""
        if self.params.first_epoch == "random" or self.view.n_uavs == 1:
            return None
        cells = self.grid.cell_index
        starts = [self._cell_at(x, y) for x, y in zip(self.x_m, self.y_m, strict=True)]
        dist = np.stack([geodesic_field(self.plan, c)[cells] for c in starts])  # (K, H) [m]
        owner = np.argmin(dist, axis=0)
        prior = np.exp(self.grid.log_prior)
        xy = self.grid.xy_m
        headings = np.empty(self.view.n_uavs, dtype=np.int64)
        for k in range(self.view.n_uavs):
            mine = np.flatnonzero((owner == k) & np.isfinite(dist[k]))
            if mine.shape[0] == 0:
                headings[k] = int(rng.integers(0, N_HEADINGS))
                continue
            w = prior[mine] / prior[mine].sum()
            centre = w @ xy[mine]
            h = int(mine[np.argmin(np.hypot(*(xy[mine] - centre).T))])
            headings[k] = self._heading(k, int(cells[h]), rng)
        return headings

    def choose(self, rng: np.random.Generator) -> npt.NDArray[np.int64]:
        """(K,) headings: each UAV toward its assigned target (UAV 0 first, then 1, …)."""
        assigned = self.assignment()
        headings = np.empty(self.view.n_uavs, dtype=np.int64)
        for k in range(self.view.n_uavs):
            if assigned is None:  # every source found: the mission is over
                headings[k] = int(rng.integers(0, N_HEADINGS))
            else:
                goal = int(self.grid.cell_index[assigned[k][1]])
                headings[k] = self._heading(k, goal, rng)
        return headings


TEAM_AGENTS = {"bayes-team": BayesTeamAgent()}
"""The team navigators of this module by registry name (the lead wires them)."""
