"""A Bayesian source localizer that plans its flight on the floor plan (beyond the paper).

The navigator keeps a grid filter over the source position: one hypothesis per free block of
about ``grid_m`` × ``grid_m`` on the floor plan (the centre of the block's free cell nearest
its free centroid, prior weight ∝ its free area). It knows the channel's *model*
(``view.channel``: path loss, transmit power, fading statistics) but not the source position.

Likelihood of one window average P̄ [dBm] under a hypothesised source c (docs/model.md §2–§3):

    P̄ ~ Normal(P_tx − PL̄(c) + b(n_eff), σ²(n_eff) + σ_model²)

- PL̄(c): the path loss averaged over the window's sample points (up to ``path_points`` of
  them, evenly spaced along the flown leg: the UAV knows where it flew); for linear averaging
  the dB of the mean linear gain instead.
- n_eff = min(n, 1 + ℓ / ℓ_c): the effectively independent fades in the window, with ℓ the
  distance over which the fade decorrelates (metres flown in the ``spatial`` domain, v·T_S in
  the ``temporal`` one) and ℓ_c = ``decorrelation_wavelengths``·λ. The Rayleigh field's
  autocorrelation J0(2πℓ/λ) first vanishes at 0.38 λ; the default 0.5 λ is conservative.
- b, σ: the mean and standard deviation of the dB average of n_eff independent unit-power
  Rayleigh fades: b = −2.51 dB, σ = 5.57 dB / √n_eff for the dB average (exact for n_eff = 1);
  b = 10·log10(e)·(ψ(n) − ln n), σ = 10·log10(e)·√ψ′(n) for the linear average (the log of
  a Gamma(n, 1/n) variable). No fading (``generator = none``): b = σ = 0.
- σ_model: a floor for what the model leaves out (finite sum of sinusoids, fades revisited
  when the UAV flies over the same spot, samples within ℓ_c treated as independent). Rician
  fading (K > 0) is modelled as Rayleigh: its spread is over-estimated (conservative), its
  mean under-estimated by up to 2.5 dB (hypotheses biased up to ~15 % too close; ``bayes-ptx``
  absorbs the offset into P_tx).

``bayes-ptx`` does not know P_tx either: it is uniform on ``p_tx_range_dbm`` and, being an
additive offset in dB, is marginalised analytically per hypothesis from the sufficient
statistics S0 = Σ w, S1 = Σ w·r, S2 = Σ w·r² of the residuals r = P̄ − (−PL̄ + b),
w = 1/σ²: log L(c) = −½ (S2 − S1²/S0) + log[Φ((hi − m)/s) − Φ((lo − m)/s)], m = S1/S0,
s = S0^−½ (constants dropped).

Planning: each epoch the navigator takes the most probable hypothesis (MAP) as its target,
and flies the feasible heading whose end point has the smallest geodesic distance to it
through free space (a distance field over the floor plan's cells, 8-connected, no corner
cutting), plus a small penalty for end points it has already visited (so it never
oscillates between two points); when no heading gains on the field it looks two moves
ahead. Feasible means the obstacle rule will fly it as chosen: the whole leg is free
(``redraw``) or, with ``stop``, it covers at least a margin.

Map knowledge (``map_known``, agents ``bayes-nomap``, ``bayes-robust-nomap``): with
``map_known = False`` the navigator never reads ``view.walls``; it knows only the grid's
shape and cell size (the outline), starts believing every cell free (hypotheses over the whole
outline) and learns walls from blocked headings: when the heading flown is not the one chosen
(``redraw``) or the leg ends short (``stop``), every cell along the chosen leg that it has not
flown through is marked a wall (``learn_walls = "run"``; ``"first"``: only the first such
cell), and a marked cell it later flies through is cleared (cells flown through are free).
It plans (distance field, feasible headings) on the walls learned so far (docs/model.md §4.9).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from scipy import sparse, special

from rfseek.errors import ConfigError, check_choice, check_nonnegative, check_positive
from rfseek.world.distance import (
    field_at,
    free_cell_graph,
    geodesic_field,
    heading_moves,
)
from rfseek.world.geometry import HEADING_UX, HEADING_UY, N_HEADINGS

from ._compiled_bayes import weighted_rows
from .base import EpochResult, Navigator
from .view import WallGrid

if TYPE_CHECKING:
    from rfseek.radio import Channel
    from rfseek.world.distance import WallsGrid

    from .view import NavigatorView

__all__ = [
    "BayesAgent",
    "BayesNavigator",
    "HypothesisGrid",
    "fade_stats_db",
    "field_at",
    "geodesic_field",
    "heading_moves",
    "hypothesis_grid",
]

DB_PER_NEPER = 10.0 / math.log(10.0)  # 10·log10(e) [dB]
MOVE_CACHE_SIZE = 20_000  # points whose moves a navigator remembers
LEARN_WALLS = ("first", "run")  # map_known = False: what a blocked heading marks a wall


@dataclass(frozen=True, eq=False)
class HypothesisGrid:
    """Candidate source positions on a floor plan and its free-space graph.

    Attributes:
        xy_m: (K, 2) candidate positions [m] (free cell centres).
        cell_index: (K,) flat fine-cell index (iy·nx + ix) of each candidate.
        log_prior: (K,) log prior weight (∝ free area of the candidate's block).
        block_of_cell: (ny·nx,) candidate of each fine cell (−1 on walls).
        graph: (ny·nx, ny·nx) sparse 8-connected free-cell graph, edge weights [m].
    """

    xy_m: npt.NDArray[np.float64]
    cell_index: npt.NDArray[np.int64]
    log_prior: npt.NDArray[np.float64]
    block_of_cell: npt.NDArray[np.int64]
    graph: sparse.csr_array


@functools.lru_cache(maxsize=16)
def hypothesis_grid(plan: WallsGrid, grid_m: float) -> HypothesisGrid:
    """The candidate grid of ``plan`` (walls and cell size) with blocks of about ``grid_m`` [m]
    (cached)."""
    walls = np.asarray(plan.walls)
    ny, nx = walls.shape
    cell = plan.cell_m
    k = max(1, round(grid_m / cell))
    iy, ix = np.nonzero(~walls)
    block = (iy // k) * (-(-nx // k)) + ix // k
    uniq, inverse, counts = np.unique(block, return_inverse=True, return_counts=True)
    cx = np.bincount(inverse, weights=ix + 0.5) / counts
    cy = np.bincount(inverse, weights=iy + 0.5) / counts
    # The free cell of each block nearest the block's free centroid.
    d2 = (ix + 0.5 - cx[inverse]) ** 2 + (iy + 0.5 - cy[inverse]) ** 2
    order = np.lexsort((d2, inverse))
    first = order[np.searchsorted(inverse[order], np.arange(uniq.shape[0]))]
    cell_index = (iy[first] * nx + ix[first]).astype(np.int64)
    xy = np.column_stack(((ix[first] + 0.5) * cell, (iy[first] + 0.5) * cell))
    block_of_cell = np.full(ny * nx, -1, dtype=np.int64)
    block_of_cell[iy * nx + ix] = inverse
    for arr in (xy, cell_index, block_of_cell):
        arr.setflags(write=False)
    log_prior = np.log(counts / counts.sum())
    log_prior.setflags(write=False)
    return HypothesisGrid(xy, cell_index, log_prior, block_of_cell, free_cell_graph(plan))


def fade_stats_db(channel: Channel, n_eff: float) -> tuple[float, float]:
    """Mean and std [dB] of the window average of n_eff independent unit-power fades."""
    if channel.fading.generator == "none":
        return 0.0, 0.0
    if channel.average == "linear":
        mean = DB_PER_NEPER * (float(special.digamma(n_eff)) - math.log(n_eff))
        return mean, DB_PER_NEPER * math.sqrt(float(special.polygamma(1, n_eff)))
    mean1 = -DB_PER_NEPER * float(np.euler_gamma)  # −2.51 dB
    std1 = DB_PER_NEPER * math.pi / math.sqrt(6.0)  # 5.57 dB
    return mean1, std1 / math.sqrt(n_eff)


def check_filter_params(agent: Any) -> None:
    """The grid filter's parameters of a Bayesian navigator's record (bayes, bayes-robust)."""
    check_positive("grid_m", agent.grid_m, "m")
    check_positive("decorrelation_wavelengths", agent.decorrelation_wavelengths)
    check_nonnegative("model_sigma_db", agent.model_sigma_db, "dB")
    check_nonnegative("revisit_penalty", agent.revisit_penalty)
    check_choice("learn_walls", agent.learn_walls, LEARN_WALLS)
    points = agent.path_points
    if int(points) != points or points < 1:
        raise ConfigError(f"path_points must be an integer >= 1, got {points!r}")


@dataclass(frozen=True)
class BayesAgent:
    """Parameters of the Bayesian source localizer (``bayes``; ``bayes-ptx`` with P_tx unknown).

    Args:
        estimate_p_tx: False: P_tx is known (``view.channel.p_tx_dbm``); True: it is unknown,
            uniform on ``p_tx_range_dbm``, and marginalised analytically.
        p_tx_range_dbm: the prior range of the unknown P_tx [dBm].
        grid_m: spacing of the source hypotheses [m] (rounded to whole map cells).
        decorrelation_wavelengths: ℓ_c / λ, the flown distance per independent fade
            (0.5: conservative beside J0's first zero at 0.38).
        model_sigma_db: σ_model, added in quadrature to the fade's spread [dB] (*assumed*).
        path_points: most path points per window for the mean path loss.
        revisit_penalty: extra cost per earlier visit of an end point's block, in steps [-].
        map_known: True: plan on the floor plan's walls; False: the outline only, walls
            learned from blocked headings (module docstring).
        learn_walls: without the map, what a blocked heading marks: ``first``, the first cell
            along the chosen leg not flown through; ``run``, every such cell of the leg (and a
            marked cell later flown through is cleared).
    """

    estimate_p_tx: bool = False
    p_tx_range_dbm: tuple[float, float] = (-20.0, 20.0)
    grid_m: float = 1.0
    decorrelation_wavelengths: float = 0.5
    model_sigma_db: float = 1.0
    path_points: int = 8
    revisit_penalty: float = 0.5
    map_known: bool = True
    learn_walls: str = "run"

    def __post_init__(self) -> None:
        lo, hi = (float(v) for v in self.p_tx_range_dbm)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"p_tx_range_dbm must be (low, high) with low < high, got {lo, hi}")
        check_filter_params(self)

    @property
    def label(self) -> str:
        """Short name: the registry name."""
        name = "bayes-ptx" if self.estimate_p_tx else "bayes"
        return name if self.map_known else f"{name}-nomap"

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> BayesNavigator:
        """A fresh filter with a uniform prior over the free space of ``view.grid``."""
        if view.channel.fading.generator == "none" and self.model_sigma_db == 0.0:
            raise ConfigError(
                "bayes: without fading the readings are exact; set model_sigma_db > 0 dB"
            )
        return BayesNavigator(self, view)


class BayesNavigator(Navigator):
    """One episode of the Bayesian localizer: the grid filter and the planner."""

    def __init__(self, params: BayesAgent, view: NavigatorView) -> None:
        self.params = params
        self.view = view
        self.map_known = bool(getattr(params, "map_known", True))
        if self.map_known:
            self.plan = view.grid
        else:  # the outline only: every cell free until a blocked heading says otherwise
            self.plan = WallGrid(np.zeros(view.grid.shape, dtype=np.bool_), view.cell_m)
            self._known_free = np.zeros(view.grid.shape, dtype=np.bool_)
            self._mark_free(*view.start_m, 0, 0.0)
        self.grid = hypothesis_grid(self.plan, params.grid_m)
        self.walls = np.asarray(self.plan.walls)
        self.x_m, self.y_m = view.start_m
        k = self.grid.xy_m.shape[0]
        # Sufficient statistics of the weighted residuals r = P̄ − (−PL̄ + b) per hypothesis.
        self.s0 = 0.0
        self.s1 = np.zeros(k)
        self.s2 = np.zeros(k)
        self.visits: dict[int, int] = {}
        self._move_cache: dict[
            tuple[float, float],
            tuple[npt.NDArray[np.bool_], npt.NDArray[np.float64], npt.NDArray[np.float64]],
        ] = {}
        self.epochs = 0
        ch = view.channel
        self.decorrelation_m = params.decorrelation_wavelengths * ch.fading.wavelength_m
        self.p_tx_dbm = float(ch.p_tx_dbm)
        self._lines = ch.pathloss.lines
        self._hx = self.grid.xy_m[:, :1]  # (K, 1) [m]
        self._hy = self.grid.xy_m[:, 1:]
        # Distance along the leg of up to path_points of the window's n samples [m].
        n = view.n_samples
        sample = np.linspace(1.0, n, min(n, int(params.path_points))).round()
        self._along_m = sample * (view.step_m / n)

    # -- the filter ---------------------------------------------------------------------

    def log_posterior(self) -> npt.NDArray[np.float64]:
        """(K,) log posterior of the hypotheses, normalised (log Σ exp = 0)."""
        if self.s0 == 0.0:
            log_l = np.zeros_like(self.s1)
        elif self.params.estimate_p_tx:
            lo, hi = self.params.p_tx_range_dbm
            m = self.s1 / self.s0
            s = 1.0 / math.sqrt(self.s0)
            mass = special.ndtr((hi - m) / s) - special.ndtr((lo - m) / s)
            log_l = -0.5 * (self.s2 - self.s1 * m) + np.log(np.maximum(mass, 1e-300))
        else:
            p = self.p_tx_dbm
            log_l = -0.5 * (self.s2 - 2.0 * p * self.s1 + p * p * self.s0)
        log_p = log_l + self.grid.log_prior
        top = float(log_p.max())
        return np.asarray(log_p - (top + math.log(float(np.exp(log_p - top).sum()))))

    def belief(self) -> npt.NDArray[np.float64]:
        """(K, 3) [x [m], y [m], posterior probability] of every hypothesis."""
        return np.column_stack([self.grid.xy_m, self.posterior()])

    def posterior(self) -> npt.NDArray[np.float64]:
        """(K,) posterior probability of each hypothesis (``grid.xy_m``)."""
        return np.exp(self.log_posterior())

    def _mean_pathloss_db(self, x0: float, y0: float, r: EpochResult) -> npt.NDArray[np.float64]:
        """(K,) the window's path loss averaged over its sample points, per hypothesis [dB]."""
        return window_pathloss_db(
            self._lines,
            self.view.channel.average,
            self._hx,
            self._hy,
            self._along_m,
            x0,
            y0,
            r.heading_flown,
            r.flown_m,
        )

    def _update(self, x0: float, y0: float, r: EpochResult) -> None:
        view = self.view
        travelled = r.flown_m if view.channel.fading.domain == "spatial" else view.step_m
        n_eff = min(float(view.n_samples), 1.0 + travelled / self.decorrelation_m)
        bias, fade_sd = fade_stats_db(view.channel, n_eff)
        w = 1.0 / (fade_sd**2 + self.params.model_sigma_db**2)
        resid = r.rss_avg_dbm - (bias - self._mean_pathloss_db(x0, y0, r))
        self.s0 += w
        self.s1 += w * resid
        self.s2 += w * resid * resid

    # -- map learning (map_known = False) ----------------------------------------------

    def _leg_cells(self, x0: float, y0: float, heading: int, length_m: float) -> list[int]:
        """Flat indices of the cells along a leg, in flight order (sampled at cell/8)."""
        ny, nx = self.plan.shape
        cell = self.view.cell_m
        n = max(2, math.ceil(8.0 * length_m / cell) + 1)
        t = np.linspace(0.0, length_m, n)
        ix = np.clip(np.floor((x0 + t * HEADING_UX[heading]) / cell), 0, nx - 1).astype(int)
        iy = np.clip(np.floor((y0 + t * HEADING_UY[heading]) / cell), 0, ny - 1).astype(int)
        flat = iy * nx + ix
        keep = np.ones(n, dtype=np.bool_)
        keep[1:] = flat[1:] != flat[:-1]
        return [int(c) for c in flat[keep]]

    def _mark_free(self, x0: float, y0: float, heading: int, length_m: float) -> None:
        free = self._known_free.reshape(-1)
        free[self._leg_cells(x0, y0, heading, length_m)] = True

    def _learn(self, x0: float, y0: float, r: EpochResult) -> None:
        """Record the cells flown through as free; a blocked chosen heading marks a wall."""
        self._mark_free(x0, y0, r.heading_flown, r.flown_m)
        if self.params.learn_walls == "run":
            false_wall = self.walls & self._known_free  # flown through: not a wall after all
            if false_wall.any():
                self._set_walls(self.walls & ~false_wall)
        blocked = r.heading_flown != r.heading_chosen or r.redraws > 0
        if not blocked and r.flown_m >= self.view.step_m - 1e-9:
            return
        free = self._known_free.reshape(-1)
        unknown = [c for c in self._leg_cells(x0, y0, r.heading_chosen, self.view.step_m)
                   if not free[c]]  # fmt: skip
        if unknown:
            walls = np.array(self.plan.walls)
            if self.params.learn_walls == "run":
                walls.reshape(-1)[unknown] = True
            else:
                walls.reshape(-1)[unknown[0]] = True
            self._set_walls(walls)

    def _set_walls(self, walls: npt.NDArray[np.bool_]) -> None:
        self.plan = WallGrid(walls, self.view.cell_m)
        self.walls = np.asarray(self.plan.walls)
        self._move_cache.clear()

    def observe(self, result: EpochResult, rng: np.random.Generator) -> None:
        """Fold the window average into the posterior and move to the reported position."""
        if not self.map_known:
            self._learn(self.x_m, self.y_m, result)
        self._update(self.x_m, self.y_m, result)
        self.x_m, self.y_m = result.x_m, result.y_m
        self.epochs += 1
        block = self._block_at(self.x_m, self.y_m)
        self.visits[block] = self.visits.get(block, 0) + 1

    # -- the planner --------------------------------------------------------------------

    def _block_at(self, x_m: float, y_m: float) -> int:
        nx = self.walls.shape[1]
        cell = self.view.cell_m
        ix = min(max(int(x_m / cell), 0), nx - 1)
        iy = min(max(int(y_m / cell), 0), self.walls.shape[0] - 1)
        return int(self.grid.block_of_cell[iy * nx + ix])

    def target(self) -> int:
        """Index of the hypothesis the navigator heads for (the MAP; without the map, the
        MAP among hypotheses not on a learned wall)."""
        log_p = self.log_posterior()
        if not self.map_known:
            log_p = np.where(self.walls.reshape(-1)[self.grid.cell_index], -np.inf, log_p)
        return int(np.argmax(log_p))

    def goal_field(self, rng: np.random.Generator) -> npt.NDArray[np.float64]:
        """(ny·nx,) the distance field [m] the planner descends: to the MAP hypothesis."""
        goal = self.grid.cell_index[self.target()]
        return geodesic_field(self.plan, int(goal))

    def _moves(
        self, x_m: float, y_m: float
    ) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """``heading_moves`` from (x_m, y_m), remembered per point (the UAV revisits points)."""
        key = (x_m, y_m)
        moves = self._move_cache.get(key)
        if moves is None:
            view = self.view
            moves = heading_moves(
                self.walls, view.cell_m, x_m, y_m, view.step_m,
                stop_rule=view.stop_rule, stop_margin_m=view.stop_margin_m,
            )  # fmt: skip
            if len(self._move_cache) < MOVE_CACHE_SIZE:
                self._move_cache[key] = moves
        return moves

    def choose(self, rng: np.random.Generator) -> int:
        """The feasible heading that brings the UAV closest to the MAP source through free space
        (``goal_field``: ``bayes-robust`` descends its posterior's expected distance instead).

        Cost of a heading: the distance field at its end point, plus ``revisit_penalty``
        steps per earlier visit of that block. When no heading gains a quarter step on the
        field (a turn too tight for the step, or the lattice of reachable points missing the
        target), the cost looks one move further: the best end point reachable in two moves.
        """
        view = self.view
        cell_m = view.cell_m
        shape = self.walls.shape
        field = self.goal_field(rng)
        feasible, ex, ey = self._moves(self.x_m, self.y_m)
        if not feasible.any():
            return int(rng.integers(0, N_HEADINGS))
        ends = np.flatnonzero(feasible)
        reach = np.full(N_HEADINGS, np.inf)
        reach[ends] = field_at(field, shape, cell_m, ex[ends], ey[ends])
        here = field_at(field, shape, cell_m, np.array([self.x_m]), np.array([self.y_m]))
        if not reach.min() < here[0] - 0.25 * view.step_m:
            for a in ends:
                ok2, ex2, ey2 = self._moves(float(ex[a]), float(ey[a]))
                if ok2.any():
                    further = field_at(field, shape, cell_m, ex2[ok2], ey2[ok2]).min()
                    reach[a] = min(reach[a], float(further))
        cost = reach.copy()
        for a in ends:
            seen = self.visits.get(self._block_at(ex[a], ey[a]), 0)
            cost[a] += self.params.revisit_penalty * view.step_m * seen
        best = np.flatnonzero(cost <= cost.min() + 1e-9)
        return int(best[0] if best.shape[0] == 1 else rng.choice(best))


def window_pathloss_db(
    lines: npt.NDArray[np.float64],
    average: str,
    hx_m: npt.NDArray[np.float64],
    hy_m: npt.NDArray[np.float64],
    along_m: npt.NDArray[np.float64],
    x0_m: float,
    y0_m: float,
    heading_flown: int,
    flown_m: float,
) -> npt.NDArray[np.float64]:
    """(H,) a window's path loss averaged over its sample points, per hypothesis [dB].

    The sample points at ``along_m`` [m] along the leg before the stop point, then the stop
    point (where the UAV hovers) counted once per sample taken there; ``hx_m``, ``hy_m``
    (H, 1) the hypotheses; ``lines`` is ``PathLoss.lines`` ([a1, b1, a2, b2, d_min²,
    use_max]: PL = a + b·log10(d²), or the larger of two such lines); ``average`` the
    channel's ("db" or "linear"). The weighted mean is summed in one fixed order on every CPU
    (``weighted_rows``; ``@`` sums in its BLAS kernel's). Shared by ``BayesNavigator`` and
    ``bayes-team``'s filters.
    """
    m = along_m.shape[0]
    k = int(np.searchsorted(along_m, flown_m, side="left"))
    if k < m:
        along = np.append(along_m[:k], flown_m)  # (k + 1,) [m]
        weight = np.append(np.ones(k), m - k) / m
    else:
        along, weight = along_m, np.full(m, 1.0 / m)
    px = x0_m + along * HEADING_UX[heading_flown]
    py = y0_m + along * HEADING_UY[heading_flown]
    d2 = (hx_m - px) ** 2 + (hy_m - py) ** 2  # (H, m) [m²]
    a1, b1, a2, b2, d2_min, use_max = lines
    log_d2 = np.log10(np.maximum(d2, d2_min))
    loss = a1 + b1 * log_d2
    if use_max:
        loss = np.maximum(loss, a2 + b2 * log_d2)
    if average == "linear":
        return np.asarray(-10.0 * np.log10(weighted_rows(10.0 ** (-loss / 10.0), weight)))
    return weighted_rows(loss, weight)
