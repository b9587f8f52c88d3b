"""A Bayesian source localizer robust to model mismatch (``bayes-robust``; docs/model.md §4.9).

``bayes`` assumes the exact path-loss line and P_tx of ``view.channel``. This one assumes only
the *form* of an indoor model, with its parameters unknown:

    P̄ = P0 − 10·n·⟨log10(d / d_ref)⟩ − L_w·W(c, p) + b(n_eff) + s + f   (NLOS: W > 0)
    P̄ = P0 − 10·n_LOS·⟨log10(d / d_ref)⟩ + b(n_eff) + s + f             (LOS: W = 0)

- P0 = P_tx − PL(d_ref), the power at the reference distance d_ref = ``reference_m`` (4 m):
  unknown, uniform on [p_tx_lo − intercept_hi, p_tx_hi − intercept_lo], marginalised
  analytically as in ``bayes-ptx``. P_tx ∈ (0, 23) dBm: 23 dBm is 3GPP's default UE power
  class 3 (TS 36.101 / 38.101-1), 0 dBm *assumed* (a low-power BLE/Wi-Fi device).
  PL(d_ref) ∈ (47, 57) dB: free space at 4 m at 2.4 GHz (52.1 dB) ± 5 dB, *assumed*. Near
  the antenna the indoor models agree with free space and fan out beyond (3GPP InH LOS and
  NLOS are 50.4 and 49.8 dB at 4 m); anchoring the unknown exponent there keeps a steep
  exponent from starting at a high intercept, which put weak readings next to the source.
- n: the distance exponent, unknown on ``exponents`` (*assumed* 1.6–4.0: 3GPP InH LOS 1.73,
  NLOS 3.83, free space 2); ⟨log10 d⟩ the mean over the window's path points (d ≥ 1 m).
- n_LOS: the exponent where no wall of the plan lies between the hypothesis and the leg's
  middle, unknown on ``los_exponents`` (*assumed* 1.6–2.4: InH LOS 1.73, WINNER II A1 LOS
  1.87, free space 2), every indoor model's LOS line; both lines share P0 (at 4 m the
  standards' LOS and NLOS lines lie within 1 dB). A source along the UAV's own aisle would be
  loud: weak readings there refute it from far away. ``los_exponents = ()``: LOS takes n.
- L_w: the loss per wall crossed, unknown on ``wall_losses_db`` (*assumed* 0–6 dB: an
  *effective* loss per wall, which with many walls crossed is far below one wall's
  penetration loss, as the measured multi-wall models' sub-linear count terms say); W(c, p)
  the walls of the floor plan crossed on the straight line from the hypothesis c to the middle
  of the window's leg (``rfseek.world.crossings.wall_crossings``, any material: the view has
  no materials, and one unknown loss per wall absorbs them).
- s: the shadowing, correlated along the flown path with the Gudmundson kernel
  σ_s²·exp(−Δ/d_corr) (σ_s, d_corr *assumed*: ``shadowing_db`` = 8 dB, ``shadowing_corr_m``
  = 6 m). Taken as an AR(1) process in epoch order — exact along a straight path, where the
  exponential kernel is Markov —, with ρ_t = exp(−Δ_t/d_corr) and Δ_t the distance between
  consecutive legs' middles; the residuals are pre-whitened: u_t = r_t − ρ_t·r_{t−1}, whose
  offset is (1 − ρ_t)·P0 and variance σ_s²(1 − ρ_t²) + σ_f²(1 + ρ_t²) + σ_model² (the fade
  terms f of the two windows taken independent).
- f: the fast fading's window statistics b, σ_f as in ``bayes`` (Rayleigh).

- Revisits: the shadowing and the fade field are fixed in space, so a reading whose leg middle
  falls in a ``revisit_block_m`` (2 m, *assumed*) square where k earlier ones did repeats
  their error; it is weighted 1/(1 + k) (the AR(1) chain is exact only along a straight path).

Per hypothesis and per (n_LOS, n, L_w) triple the filter keeps the sufficient statistics
S0 = Σ w a², S1 = Σ w a u, S2 = Σ w u² (a = 1 − ρ, w = 1/var); P0 is integrated out in closed
form (log L = −½(S2 − S1²/S0) + log[Φ((hi − m)/s) − Φ((lo − m)/s)], m = S1/S0, s = S0^−½),
and the triples are summed over with a uniform prior. The statistics are (K, J) arrays
(hypotheses × triples) and the per-epoch work is compiled (``_robust_kernels``); the wall
counts from a leg's middle cell to every hypothesis are one compiled loop, remembered per
cell (with the map: shared by a process's navigators on the same plan).

- Heavy tail (``residual_dof`` ν > 0): the innovation is Student-t (a Gaussian scale mixture,
  the scale fixed per reading at its posterior mean: ``fold_reading``).
- Receiver sensitivity (``censored``, where ``view.channel.sensitivity_dbm`` is set): a lost
  sample (NaN in ``samples_dbm``) says "below S" (``fold_censored``); an epoch with none
  received adds only that term, a partial one its received samples' reading as well.

Planning (``planner = "info"``, the default since session 9; an option since session 7): once
the readings have moved the posterior off the flat prior (its entropy ``info_after_nats`` below
the prior's; before that, on a posterior that is the same wherever the source is, the committed
goal flies) and while it is spread — no goal disc holds ``info_mass`` of it — the UAV flies to
look, not to a guess: to the reading point (a lattice of ``info_spacing_m``) of most
information per metre, I(q) / (D(q) + D0), I(q) the mutual information between a reading at q
and the source's position under the posterior (each hypothesis predicting with its own P0 and
most likely triple; ``information``), a point read once flown within ``info_read_m`` (its
shadowing is then known) and never chosen again, and only while the look pays more than
committing (``info_worth``). From a corridor crossing the level tells apart the hypotheses in
line of sight down both corridors from those behind walls, which the readings along one aisle
cannot. Otherwise the committed goal below flies (``commit``). Chosen over ``commit`` on
held-out source placements (``benchmarks/placements.py``; docs/model.md §4.9).

Committed goal (``planner = "commit"``, the default before session 9): neither towards the
MAP hypothesis, which under model mismatch is for most of the flight a wrong one near the UAV,
nor down the posterior's expected distance, whose minimum lies *between* two modes (the UAV
hovered there): it commits to a goal, the hypothesis c maximising M(c) / (D(c) + D0) — M the
posterior mass within ``goal_radius_m`` of c, D the geodesic distance from the UAV, D0 =
``travel_offset_m`` —, and keeps it until another scores ``switch_ratio`` times more
(``goal_field``). The rest of the planner — feasible headings, revisit penalty, look-ahead —
and ``map_known`` are ``bayes``'s. ``planner = "expected"``: the mean geodesic distance to
``plan_samples`` posterior draws re-drawn every ``resample_epochs`` epochs (the previous
design); ``"map"``: ``bayes``'s."""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba
import numpy as np
import numpy.typing as npt
from scipy import sparse, spatial
from scipy.sparse import csgraph

from rfseek.errors import ConfigError, check_choice, check_nonnegative, check_positive
from rfseek.world.crossings import wall_crossings
from rfseek.world.distance import free_cell_graph
from rfseek.world.geometry import HEADING_UX, HEADING_UY
from rfseek.world.materials import N_MATERIALS

from ._robust_kernels import candidate_information, fold_censored, fold_reading, log_likelihood
from .bayes import BayesNavigator, check_filter_params, fade_stats_db

if TYPE_CHECKING:
    from .base import EpochResult
    from .view import NavigatorView

__all__ = ["RobustBayesAgent", "RobustBayesNavigator", "walls_to_points"]

CROSSING_CACHE_SIZE = 4_000  # leg-middle cells whose wall counts a navigator remembers
SHARED_CROSSING_CACHE_SIZE = 3_000  # cells whose wall counts (map known) a process keeps
# Wall counts from a leg-middle cell to every hypothesis, per (plan digest, cell): the same
# for every episode on a plan, so a process's navigators share them (uint16, read-only use).
SHARED_CROSSINGS: dict[tuple[bytes, int], npt.NDArray[np.uint16]] = {}
GOAL_CACHE_SIZE = 256  # cells (goals, the UAV's) whose distance fields a navigator keeps
PLANNERS = ("info", "commit", "expected", "map")
INFO_TABLES_SIZE = 4  # plans whose reading-point tables a process keeps
INFO_PRUNE = 1e-6  # information: hypotheses below this share of the most probable one left out
# Reading points of the information phase per (plan digest, spacing): (Q,) hypothesis index of
# each point, (Q, K) log10(max(d, 1 m) / d_ref) and walls crossed to every hypothesis.
INFO_TABLES: dict[
    tuple[bytes, float, float],
    tuple[npt.NDArray[np.int64], npt.NDArray[np.float32], npt.NDArray[np.uint16]],
] = {}


@functools.lru_cache(maxsize=8)
def disc_neighbours(xy_m: bytes, n: int, radius_m: float) -> sparse.csr_array:
    """(n, n) 0/1 sparse matrix: hypothesis j within ``radius_m`` [m] of hypothesis i
    (``xy_m`` the (n, 2) float64 positions as bytes, for the cache)."""
    xy = np.frombuffer(xy_m, dtype=np.float64).reshape(n, 2)
    pairs = spatial.cKDTree(xy).query_pairs(radius_m, output_type="ndarray")
    rows = np.concatenate([pairs[:, 0], pairs[:, 1], np.arange(n)])
    cols = np.concatenate([pairs[:, 1], pairs[:, 0], np.arange(n)])
    return sparse.csr_array((np.ones(rows.shape[0]), (rows, cols)), shape=(n, n))


@numba.njit(cache=True, nogil=True)
def walls_to_points(
    materials: np.ndarray, cell_m: float, x_m: float, y_m: float, px_m: np.ndarray,
    py_m: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Walls crossed (any material) on the straight line from (x_m, y_m) to each point [m]."""
    counts = np.zeros(N_MATERIALS, dtype=np.int64)
    out = np.empty(px_m.shape[0], dtype=np.float64)
    for k in range(px_m.shape[0]):
        wall_crossings(materials, cell_m, x_m, y_m, px_m[k], py_m[k], counts)
        out[k] = counts.sum()
    return out


def entropy_nats(p: npt.NDArray[np.float64]) -> float:
    """Entropy −Σ p·log p [nats] of a normalised probability vector (0·log 0 = 0)."""
    q = p[p > 0.0]
    return float(-(q @ np.log(q)))


def searched_radius_m(params: RobustBayesAgent, view: NavigatorView) -> float | None:
    """Distance [m] from a leg's segment within which a hypothesis is searched, or None.

    A source anywhere in the hypothesis's block (side b = the grid's block, diagonal b·√2
    from any of its points) within r_v of a sample ends the episode; the samples lie
    ``step_m / n_samples`` apart on the segment, so a hypothesis at distance d from it has
    every point of its block within d + b·√2 + spacing / 2 of a sample: searched when that
    is ≤ r_v. None without the radius rule, with ``exclude_searched`` off, or when the
    margin leaves nothing.
    """
    if view.success_radius_m is None or not params.exclude_searched:
        return None
    block_m = max(1, round(params.grid_m / view.cell_m)) * view.cell_m
    radius = view.success_radius_m - block_m * math.sqrt(2.0) - 0.5 * view.step_m / view.n_samples
    return radius if radius > 0.0 else None


def _check_range(name: str, values: tuple[float, ...], unit: str) -> tuple[float, ...]:
    vals = tuple(float(v) for v in values)
    if not vals or not all(math.isfinite(v) for v in vals):
        raise ConfigError(f"{name} must be a non-empty tuple of finite numbers [{unit}]")
    return vals


@dataclass(frozen=True)
class RobustBayesAgent:
    """Parameters of the robust Bayesian localizer (``bayes-robust``; module docstring).

    Args:
        p_tx_range_dbm: prior range of the unknown P_tx [dBm] (*assumed*).
        intercept_range_db: prior range of the path loss at ``reference_m`` [dB] (*assumed*).
        exponents: the distance exponents n considered, uniform prior [-] (*assumed*).
        los_exponents: the exponents n_LOS where no wall is crossed, uniform prior [-]
            (*assumed*); empty: LOS takes n.
        wall_losses_db: the losses per wall crossed considered, uniform prior [dB] (*assumed*).
        shadowing_db: σ_s of the correlated shadowing [dB] (*assumed*: 3GPP InH NLOS
            8.03 dB; tuned on seeds 1000, 1001, 6 dB before).
        shadowing_corr_m: its decorrelation distance d_corr [m] (*assumed*).
        reference_m: the reference distance d_ref of the intercept, PL(d_ref) on
            ``intercept_range_db`` [m] (*assumed*).
        revisit_block_m: a reading is weighted 1/(1 + k), k the earlier readings whose leg
            middle fell in the same square of this side [m] (*assumed*); 0: off.
        planner: ``info`` by default (session 9; ``commit`` before): while the posterior is
            spread, fly to the reading point of most information per metre, then as
            ``commit``: ``info_mass``, ``info_spacing_m``, ``info_read_m``, ``info_worth``,
            ``info_after_nats``; ``commit`` (fly to a committed goal: the most mass
            found per metre, ``goal_radius_m``, ``travel_offset_m``, ``switch_ratio``), ``expected``
            (descend the posterior's expected geodesic distance, estimated from ``plan_samples``
            draws re-drawn every ``resample_epochs`` epochs) or ``map`` (``bayes``'s).
        info_mass: planner ``info``: the information phase lasts while no goal disc holds
            this much posterior mass [-] (*assumed*, tuned on seeds 1–3).
        info_spacing_m: spacing of the lattice of reading points of the information phase [m]
            (*assumed*).
        info_read_m: a reading point within this distance of a leg flown is read (its
            shadowing is then known: about d_corr / 2) [m] (*assumed*).
        info_worth: planner ``info``: κ, a reading point is flown to only while κ times its
            expected gain of disc mass per metre exceeds the committed goal's score, else the
            committed goal flies (session 8; ``_info_point``) [-] (*assumed*: 1, the two on one
            scale); 0: session 7's rule (look while no disc holds ``info_mass``).
        info_after_nats: planner ``info``: Δ, the information phase opens only once the
            readings have taken this much entropy off the prior, H(prior) − H(posterior) ≥ Δ
            (session 9; before that, and on a flat posterior the same for every placement,
            the committed goal flies) [nats] (*assumed*: 0.5, chosen over 1 on the tuning
            placements of ``benchmarks/placements.py``); 0: from the first epoch (session 8).
        goal_radius_m: radius of the disc whose posterior mass scores a goal [m] (*assumed*:
            the success radius r_v).
        travel_offset_m: D0 of the score M / (D + D0) [m] (*assumed*, tuned on seed 1: 50 m;
            20 m before session 6 sent the UAV to small modes near it, docs/model.md §4.9).
        switch_ratio: how many times more another goal must score to replace the committed
            one [-] (*assumed*).
        residual_dof: ν of a Student-t innovation (heavy tail: one outlying reading cannot
            pin the posterior) [-] (*assumed*); 0: Gaussian.
        censored: with a receiver sensitivity on the channel, read lost samples as "below
            the sensitivity" (a censored likelihood); False: an empty epoch is skipped.
        exclude_searched: under the radius rule (``view.success_radius_m`` set), refute the
            hypotheses whose whole block lies within r_v of a sample flown (the flight
            going on says the source is not there); False: the readings only.

    ``grid_m``, ``decorrelation_wavelengths``, ``model_sigma_db``, ``path_points``,
    ``revisit_penalty``, ``map_known`` and ``learn_walls`` are as in ``BayesAgent``.
    """

    p_tx_range_dbm: tuple[float, float] = (0.0, 23.0)
    intercept_range_db: tuple[float, float] = (47.0, 57.0)
    exponents: tuple[float, ...] = (1.6, 2.0, 2.4, 2.8, 3.2, 3.6, 4.0)
    los_exponents: tuple[float, ...] = (1.6, 2.0, 2.4)
    wall_losses_db: tuple[float, ...] = (0.0, 2.0, 4.0, 6.0)
    shadowing_db: float = 8.0
    shadowing_corr_m: float = 6.0
    reference_m: float = 4.0
    revisit_block_m: float = 2.0
    planner: str = "info"
    info_mass: float = 0.25
    info_spacing_m: float = 4.0
    info_read_m: float = 3.0
    info_worth: float = 1.0
    info_after_nats: float = 0.5
    goal_radius_m: float = 5.0
    travel_offset_m: float = 50.0
    switch_ratio: float = 1.5
    residual_dof: float = 0.0
    censored: bool = True
    exclude_searched: bool = True
    plan_samples: int = 32
    resample_epochs: int = 2
    grid_m: float = 1.0
    decorrelation_wavelengths: float = 0.5
    model_sigma_db: float = 1.0
    path_points: int = 8
    revisit_penalty: float = 0.5
    map_known: bool = True
    learn_walls: str = "run"

    def __post_init__(self) -> None:
        for name in ("p_tx_range_dbm", "intercept_range_db"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ConfigError(f"{name} must be (low, high) with low < high, got {lo, hi}")
        exps = _check_range("exponents", self.exponents, "-")
        if min(exps) <= 0.0:
            raise ConfigError(f"exponents must be > 0, got {exps}")
        if self.los_exponents:
            los = _check_range("los_exponents", self.los_exponents, "-")
            if min(los) <= 0.0:
                raise ConfigError(f"los_exponents must be > 0, got {los}")
        losses = _check_range("wall_losses_db", self.wall_losses_db, "dB")
        if min(losses) < 0.0:
            raise ConfigError(f"wall_losses_db must be >= 0 dB, got {losses}")
        check_nonnegative("shadowing_db", self.shadowing_db, "dB")
        check_positive("shadowing_corr_m", self.shadowing_corr_m, "m")
        check_positive("reference_m", self.reference_m, "m")
        check_choice("planner", self.planner, PLANNERS)
        check_positive("goal_radius_m", self.goal_radius_m, "m")
        if not (math.isfinite(self.info_mass) and 0.0 <= self.info_mass <= 1.0):
            raise ConfigError(f"info_mass must be a number in [0, 1], got {self.info_mass!r}")
        check_positive("info_spacing_m", self.info_spacing_m, "m")
        check_nonnegative("info_worth", self.info_worth)
        check_nonnegative("info_after_nats", self.info_after_nats, "nats")
        check_nonnegative("info_read_m", self.info_read_m, "m")
        check_positive("travel_offset_m", self.travel_offset_m, "m")
        if not (math.isfinite(self.switch_ratio) and self.switch_ratio >= 1.0):
            raise ConfigError(f"switch_ratio must be a number >= 1, got {self.switch_ratio!r}")
        check_nonnegative("revisit_block_m", self.revisit_block_m, "m")
        check_nonnegative("residual_dof", self.residual_dof)
        for name in ("plan_samples", "resample_epochs"):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < 1:
                raise ConfigError(f"{name} must be an integer >= 1, got {value!r}")
        check_filter_params(self)

    @property
    def label(self) -> str:
        """Short name: the registry name."""
        return "bayes-robust" if self.map_known else "bayes-robust-nomap"

    @property
    def p0_range_dbm(self) -> tuple[float, float]:
        """Prior range of P0 = P_tx − PL(d_ref) [dBm]."""
        (p_lo, p_hi), (i_lo, i_hi) = self.p_tx_range_dbm, self.intercept_range_db
        return p_lo - i_hi, p_hi - i_lo

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> RobustBayesNavigator:
        """A fresh filter with a uniform prior over the (known or assumed-open) free space."""
        if (
            view.channel.fading.generator == "none"
            and self.model_sigma_db == 0.0
            and self.shadowing_db == 0.0
        ):
            raise ConfigError(
                "bayes-robust: without fading the readings are exact; set model_sigma_db > 0 dB"
            )
        return RobustBayesNavigator(self, view)


class RobustBayesNavigator(BayesNavigator):
    """One episode of the robust localizer: the (n_LOS, n, L_w, P0)-marginal filter and its
    planner (the information phase, then the committed goal)."""

    params: RobustBayesAgent  # type: ignore[assignment]
    s0: npt.NDArray[np.float64]  # type: ignore[assignment]  # (K, J): per hypothesis and triple

    def __init__(self, params: RobustBayesAgent, view: NavigatorView) -> None:
        super().__init__(params, view)  # type: ignore[arg-type]
        k = self.grid.xy_m.shape[0]
        exps = np.asarray(params.exponents, dtype=np.float64)
        losses = np.asarray(params.wall_losses_db, dtype=np.float64)
        los_exps = np.asarray(params.los_exponents or (np.nan,), dtype=np.float64)
        # Every (n_LOS, n, L_w) triple, n_LOS slowest (NaN: LOS takes n).
        grid = np.array(np.meshgrid(los_exps, exps, losses, indexing="ij")).reshape(3, -1)
        self._split_los = bool(params.los_exponents)
        j = grid.shape[1]
        # The distinct exponents (rows of the per-epoch distance-loss table) and each
        # triple's rows for NLOS and LOS hypotheses (−1: LOS takes n).
        self._exp_values = np.unique(np.concatenate([exps, los_exps[np.isfinite(los_exps)]]))
        self._nlos_row = np.searchsorted(self._exp_values, grid[1]).astype(np.int64)
        self._los_row = (
            np.searchsorted(self._exp_values, grid[0]).astype(np.int64)
            if self._split_los
            else np.full(j, -1, dtype=np.int64)
        )
        self._wall_row = np.ascontiguousarray(grid[2])
        # Sufficient statistics per (hypothesis, triple), the additive log-likelihood terms
        # (heavy tail, censored epochs) and the previous reading's residuals.
        self.s0 = np.zeros((k, j))
        self.s1 = np.zeros((k, j))
        self.s2 = np.zeros((k, j))
        self.extra = np.zeros((k, j))
        self._prev = np.zeros((k, j))
        self._has_prev = False
        self._prev_noise2 = 0.0
        self._prev_mid: tuple[float, float] | None = None
        self._crossings: dict[tuple[int, int], npt.NDArray[np.float64]] = {}
        self._plan_key = hashlib.blake2b(
            np.ascontiguousarray(self.walls).tobytes()
            + repr((self.walls.shape, view.cell_m, params.grid_m)).encode(),
            digest_size=16,
        ).digest()
        self._hxk = np.ascontiguousarray(self.grid.xy_m[:, 0])
        self._hyk = np.ascontiguousarray(self.grid.xy_m[:, 1])
        self._loglik = np.empty(k)
        self._scratch = np.empty((k, j))
        floor = view.channel.sensitivity_dbm
        self._floor_dbm = None if floor is None or not params.censored else float(floor)
        self._field: npt.NDArray[np.float64] | None = None
        self._field_epoch = -1
        self._field_plan = self.plan
        self._readings: dict[tuple[int, int], int] = {}
        self._goal: int | None = None  # committed hypothesis (planner = "commit")
        self._info_goal: int | None = None  # reading point of the information phase
        self._info_read: npt.NDArray[np.bool_] | None = None  # (Q,) reading points read
        self._info_open = params.info_after_nats == 0.0  # the information phase may start
        if params.planner == "info" and self.map_known:
            self._info_read = np.zeros(self._info_tables()[0].shape[0], dtype=np.bool_)
        self._goal_fields: dict[int, npt.NDArray[np.float64]] = {}
        self._goal_plan = self.plan
        xy = np.ascontiguousarray(self.grid.xy_m, dtype=np.float64)
        self._disc = disc_neighbours(xy.tobytes(), xy.shape[0], params.goal_radius_m)
        # Searched: hypotheses whose block lies wholly within r_v of a sample flown.
        self._searched = np.zeros(k, dtype=np.bool_)
        self._search_radius_m = searched_radius_m(params, view)

    def observe(self, result: EpochResult, rng: np.random.Generator) -> None:
        """Fold the window in (``bayes``'s observe), then mark the hypotheses it searched."""
        x0, y0 = self.x_m, self.y_m
        super().observe(result, rng)
        if self._search_radius_m is not None:
            self._mark_searched(x0, y0, result)
        if self._info_read is not None:
            points = self.grid.xy_m[self._info_tables()[0]]
            near = self._near_leg(x0, y0, result, points, self.params.info_read_m)
            self._info_read |= near

    def _mark_searched(self, x0: float, y0: float, r: EpochResult) -> None:
        """Mark the hypotheses within ``_search_radius_m`` of the leg's samples [m]."""
        radius = self._search_radius_m
        assert radius is not None
        self._searched |= self._near_leg(x0, y0, r, self.grid.xy_m, radius)

    def _near_leg(
        self, x0: float, y0: float, r: EpochResult, xy_m: npt.NDArray[np.float64], radius_m: float
    ) -> npt.NDArray[np.bool_]:
        """(N,) the points ``xy_m`` [m] within ``radius_m`` of the leg's samples (the segment
        from its first sample to where it ended: every sample lies on it)."""
        spacing = self.view.step_m / self.view.n_samples
        ux, uy = HEADING_UX[r.heading_flown], HEADING_UY[r.heading_flown]
        first = min(spacing, r.flown_m)
        ax, ay = x0 + first * ux, y0 + first * uy
        length = r.flown_m - first
        hx, hy = xy_m[:, 0], xy_m[:, 1]
        along = np.clip((hx - ax) * ux + (hy - ay) * uy, 0.0, length)
        d2 = (hx - ax - along * ux) ** 2 + (hy - ay - along * uy) ** 2
        return np.asarray(d2 <= radius_m * radius_m)

    def goal_field(self, rng: np.random.Generator) -> npt.NDArray[np.float64]:
        """(ny·nx,) the field the planner descends [m].

        ``info`` (the default) and ``commit``: the geodesic distance to the committed goal or,
        in the information phase, to a reading point (``_commit_field``). ``map``: to the MAP
        hypothesis (``bayes``'s). ``expected``: the mean geodesic distance to ``plan_samples``
        hypotheses drawn from the posterior (with replacement; without the map, among those
        not on a learned wall), re-drawn every ``resample_epochs`` epochs and whenever a wall
        is learned: a Monte Carlo estimate of the posterior's expected distance, so a diffuse
        posterior is not chased mode by mode.
        """
        params = self.params
        if params.planner == "map":
            return super().goal_field(rng)
        if params.planner in ("commit", "info"):
            return self._commit_field()
        stale = self.epochs - self._field_epoch >= params.resample_epochs
        if self._field is None or stale or self._field_plan is not self.plan:
            log_p = self.log_posterior()
            if not self.map_known:
                log_p = np.where(self.walls.reshape(-1)[self.grid.cell_index], -np.inf, log_p)
            p = np.exp(log_p - log_p.max())
            draws = rng.choice(p.shape[0], size=params.plan_samples, p=p / p.sum())
            goals, counts = np.unique(self.grid.cell_index[draws], return_counts=True)
            graph = free_cell_graph(self.plan)
            fields = np.atleast_2d(csgraph.dijkstra(graph, directed=False, indices=goals))
            self._field = np.asarray(counts @ fields / counts.sum())
            self._field_epoch = self.epochs
            self._field_plan = self.plan
        return self._field

    def _commit_field(self) -> npt.NDArray[np.float64]:
        """(ny·nx,) the distance field [m] to the committed goal (planner ``commit``).

        Score of a hypothesis c: M(c) / (D(c) + D0), with M(c) the posterior mass within
        ``goal_radius_m`` of c (what flying to c would find), D(c) the geodesic distance from
        the UAV to c and D0 = ``travel_offset_m``: mass found per metre of flight. The goal is
        kept until another hypothesis scores ``switch_ratio`` times more (no dithering between
        modes); arriving where the mass was refutes it (the readings there are strong if the
        source is near), so the score falls and the goal moves on.
        """
        params = self.params
        if self._goal_plan is not self.plan:  # a wall learned (map_known = False)
            self._goal_fields.clear()
            self._goal_plan = self.plan
        p = self.posterior()
        if not self.map_known:
            p = np.where(self.walls.reshape(-1)[self.grid.cell_index], 0.0, p)
        found = self._disc @ p  # (K,) mass within the goal radius
        graph = free_cell_graph(self.plan)
        here = self._distance_from(self._cell_at(self.x_m, self.y_m), graph)
        if params.planner == "info" and self.map_known and not found.max() >= params.info_mass:
            point = self._info_point(p, here, found) if self._opened(p) else None
            if point is not None:
                self._goal = None
                return self._distance_from(point, graph)
        self._info_goal = None
        score = found / (here[self.grid.cell_index] + params.travel_offset_m)
        best = int(np.argmax(score))
        goal = self._goal
        if goal is not None and self._searched[goal]:
            goal = None  # visited within r_v and not found: abandoned
        if goal is None or not score[best] <= params.switch_ratio * score[goal]:
            goal = best
        self._goal = goal
        return self._distance_from(int(self.grid.cell_index[goal]), graph)

    def _opened(self, p: npt.NDArray[np.float64]) -> bool:
        """Whether the information phase may run (``info_after_nats`` Δ; session 9): once the
        posterior's entropy has fallen Δ below the prior's, and from then on."""
        if not self._info_open:
            prior = np.exp(self.grid.log_prior - self.grid.log_prior.max())
            prior /= prior.sum()
            drop = entropy_nats(prior) - entropy_nats(p)
            self._info_open = bool(drop >= self.params.info_after_nats)
        return self._info_open

    def _info_point(
        self, p: npt.NDArray[np.float64], here: npt.NDArray[np.float64],
        found: npt.NDArray[np.float64],
    ) -> int | None:  # fmt: skip
        """The cell of the reading point to fly to in the information phase, or None (every
        point read, or none informative).

        Score of a reading point q not yet read: I(q) / (D(q) + D0), I the information a
        reading there would give on the source's position (``information``), D the geodesic
        distance from the UAV, D0 = ``travel_offset_m``: information per metre of flight. Kept,
        as the committed goal is, until another point scores ``switch_ratio`` times more or it
        is read (flown within ``info_read_m``).

        Looked at only while it pays (``info_worth`` κ > 0; session 8): the best point q's
        expected gain of disc mass per metre, M_max·(e^I(q) − 1) / (D(q) + D0), times κ must
        exceed the committed goal's score max_c M(c) / (D(c) + D0); else None (commit now).
        """
        params = self.params
        points = self._info_tables()[0]
        assert self._info_read is not None
        open_points = ~self._info_read
        if not open_points.any():
            return None
        info = self.information(p)
        dist = here[self.grid.cell_index[points]]
        score = np.where(open_points, info / (dist + params.travel_offset_m), 0.0)
        best = int(np.argmax(score))
        if not score[best] > 0.0:
            return None
        if params.info_worth > 0.0:
            # Look only while it pays: I nats shrink the posterior's effective support e^H by
            # e^−I, so the densest disc would hold about e^I times its mass. The reading's gain
            # of disc mass per metre against the mass the committed goal finds per metre.
            gain = found.max() * float(np.expm1(info[best])) / (dist[best] + params.travel_offset_m)
            commit = found / (here[self.grid.cell_index] + params.travel_offset_m)
            if not params.info_worth * gain > float(commit.max()):
                return None
        goal = self._info_goal
        if goal is not None and not open_points[goal]:
            goal = None
        if goal is None or not score[best] <= params.switch_ratio * score[goal]:
            goal = best
        self._info_goal = goal
        return int(self.grid.cell_index[points[goal]])

    def information(self, p: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """(Q,) mutual information [nats] between a reading at each reading point and the
        source's position under the posterior ``p`` (after ``log_posterior``, whose per-triple
        terms pick each hypothesis's most likely triple; ``candidate_information``).

        Each hypothesis predicts with its most likely (n_LOS, n, L_w) and its P0 estimate
        (S1/S0 clipped to the prior range); the reading's spread σ² = σ_s² + σ_f² + σ_model²
        + the posterior mean of var(P0) (a point away from the track: its shadowing
        uncorrelated with the readings so far)."""
        params = self.params
        points, log_dist, walls = self._info_tables()
        keep = np.flatnonzero(p > INFO_PRUNE * p.max())
        triple = np.argmax(self._scratch[keep], axis=1)
        s0 = self.s0[keep, triple]
        s1 = self.s1[keep, triple]
        lo, hi = params.p0_range_dbm
        prior_var = (hi - lo) ** 2 / 12.0
        seen = s0 > 0.0
        p0 = np.where(seen, np.clip(s1 / np.where(seen, s0, 1.0), lo, hi), 0.5 * (lo + hi))
        var_p0 = np.where(seen, np.minimum(1.0 / np.where(seen, s0, 1.0), prior_var), prior_var)
        n_nlos = self._exp_values[self._nlos_row[triple]]
        los_row = self._los_row[triple]
        n_los = np.where(los_row >= 0, self._exp_values[np.maximum(los_row, 0)], n_nlos)
        weight = p[keep] / p[keep].sum()
        view = self.view
        n_eff = min(float(view.n_samples), 1.0 + view.step_m / self.decorrelation_m)
        _, fade_sd = fade_stats_db(view.channel, n_eff)
        sigma2 = params.shadowing_db**2 + fade_sd**2 + params.model_sigma_db**2
        sigma2 += float(weight @ var_p0)
        out = np.empty(points.shape[0])
        candidate_information(
            np.ascontiguousarray(weight), np.ascontiguousarray(p0), np.ascontiguousarray(n_nlos),
            np.ascontiguousarray(n_los), np.ascontiguousarray(self._wall_row[triple]),
            keep.astype(np.int64), log_dist, walls, math.sqrt(sigma2), out,
        )  # fmt: skip
        return out

    def _info_tables(
        self,
    ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float32], npt.NDArray[np.uint16]]:
        """The reading points (one hypothesis per ``info_spacing_m`` square: the one nearest
        its centre) with log10(max(d, 1 m)/d_ref) and the walls crossed from each to every
        hypothesis; computed once per plan and shared by a process's navigators."""
        params = self.params
        key = (self._plan_key, params.info_spacing_m, params.reference_m)
        tables = INFO_TABLES.get(key)
        if tables is None:
            xy = self.grid.xy_m
            spacing = params.info_spacing_m
            block = np.floor(xy / spacing)
            off = np.hypot(*((xy - (block + 0.5) * spacing).T))
            order = np.lexsort((off, block[:, 0], block[:, 1]))
            first = np.ones(order.shape[0], dtype=np.bool_)
            sorted_block = block[order]
            first[1:] = np.any(sorted_block[1:] != sorted_block[:-1], axis=1)
            points = np.sort(order[first]).astype(np.int64)
            d2 = (xy[points, :1] - xy[None, :, 0]) ** 2 + (xy[points, 1:] - xy[None, :, 1]) ** 2
            log_dist = (
                0.5 * np.log10(np.maximum(d2, 1.0)) - math.log10(params.reference_m)
            ).astype(np.float32)
            walls = np.empty((points.shape[0], xy.shape[0]), dtype=np.uint16)
            materials = self.walls.astype(np.uint8)
            for i, k in enumerate(points):
                walls[i] = walls_to_points(
                    materials, self.view.cell_m, xy[k, 0], xy[k, 1], self._hxk, self._hyk
                )
            tables = (points, log_dist, walls)
            if len(INFO_TABLES) >= INFO_TABLES_SIZE:
                INFO_TABLES.clear()
            INFO_TABLES[key] = tables
        return tables

    def _distance_from(self, cell: int, graph: sparse.csr_array) -> npt.NDArray[np.float64]:
        """(ny·nx,) geodesic distance from ``cell`` [m] (one Dijkstra, remembered per cell
        until a wall is learned: goals and the UAV's own cells, which it comes back to)."""
        field = self._goal_fields.get(cell)
        if field is None:
            field = np.asarray(csgraph.dijkstra(graph, directed=False, indices=cell))
            if len(self._goal_fields) >= GOAL_CACHE_SIZE:
                self._goal_fields.clear()
            self._goal_fields[cell] = field
        return field

    def _cell_at(self, x_m: float, y_m: float) -> int:
        ny, nx = self.walls.shape
        cell = self.view.cell_m
        return min(max(int(y_m / cell), 0), ny - 1) * nx + min(max(int(x_m / cell), 0), nx - 1)

    def log_posterior(self) -> npt.NDArray[np.float64]:
        """(K,) log posterior of the hypotheses, (n_LOS, n, L_w, P0) summed out, normalised."""
        lo, hi = self.params.p0_range_dbm
        log_likelihood(
            self.s0,
            self.s1,
            self.s2,
            self.extra,
            lo,
            hi,
            self.params.residual_dof == 0.0,
            self._scratch,
            self._loglik,
        )
        log_p = self._loglik + self.grid.log_prior
        if self._searched.any() and not self._searched.all():
            log_p = np.where(self._searched, -np.inf, log_p)
        top = float(log_p.max())
        return np.asarray(log_p - (top + math.log(float(np.exp(log_p - top).sum()))))

    def _walls_from(self, x_m: float, y_m: float) -> npt.NDArray[np.float64]:
        """(K,) walls crossed from the cell containing (x_m, y_m) to every hypothesis
        (remembered per cell; with the map, across this process's navigators on that plan)."""
        ny, nx = self.walls.shape
        cell = self.view.cell_m
        ix = min(max(int(x_m / cell), 0), nx - 1)
        iy = min(max(int(y_m / cell), 0), ny - 1)
        if self.map_known:
            key = (self._plan_key, iy * nx + ix)
            stored = SHARED_CROSSINGS.get(key)
            if stored is None:
                stored = self._count_walls(ix, iy).astype(np.uint16)
                if len(SHARED_CROSSINGS) >= SHARED_CROSSING_CACHE_SIZE:
                    SHARED_CROSSINGS.clear()
                SHARED_CROSSINGS[key] = stored
            return stored.astype(np.float64)
        local = (iy * nx + ix, hash(self.plan))
        hit = self._crossings.get(local)
        if hit is None:
            hit = self._count_walls(ix, iy)
            if len(self._crossings) >= CROSSING_CACHE_SIZE:
                self._crossings.clear()
            self._crossings[local] = hit
        return hit

    def _count_walls(self, ix: int, iy: int) -> npt.NDArray[np.float64]:
        cell = self.view.cell_m
        materials = self.walls.astype(np.uint8)
        return walls_to_points(
            materials, cell, (ix + 0.5) * cell, (iy + 0.5) * cell, self._hxk, self._hyk
        )

    def _path(self, x0: float, y0: float, r: EpochResult) -> tuple[
        npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]
    ]:  # fmt: skip
        """The window's sample points (x, y) [m] and their weights (as ``bayes``)."""
        m = self._along_m.shape[0]
        k = int(np.searchsorted(self._along_m, r.flown_m, side="left"))
        if k < m:
            along = np.append(self._along_m[:k], r.flown_m)
            weight = np.append(np.ones(k), m - k) / m
        else:
            along, weight = self._along_m, np.full(m, 1.0 / m)
        px = x0 + along * HEADING_UX[r.heading_flown]
        py = y0 + along * HEADING_UY[r.heading_flown]
        return px, py, weight

    def _loss_table(self, x0: float, y0: float, r: EpochResult) -> npt.NDArray[np.float64]:
        """(E, K) the distance loss 10·n·⟨log10(d/d_ref)⟩ [dB] per distinct exponent n
        (linear average: the dB of the mean linear gain) over the window's path points."""
        px, py, weight = self._path(x0, y0, r)
        d2 = (self._hx - px) ** 2 + (self._hy - py) ** 2  # (K, m) [m²]
        # log10(d / d_ref), d clamped at 1 m
        log_d = 0.5 * np.log10(np.maximum(d2, 1.0)) - math.log10(self.params.reference_m)
        values = self._exp_values
        if self.view.channel.average == "linear":
            rows = [-10.0 * np.log10((10.0 ** (-e * log_d)) @ weight) for e in values]
            return np.ascontiguousarray(np.array(rows))
        return np.ascontiguousarray((10.0 * values)[:, None] * (log_d @ weight)[None, :])

    def _received(self, r: EpochResult) -> int:
        """Samples of the window the receiver reported (all of them without a sensitivity)."""
        n = int(self.view.n_samples)
        if self.view.channel.sensitivity_dbm is None:
            return n
        return min(n, int(np.count_nonzero(np.isfinite(r.samples_dbm))))

    def _update(self, x0: float, y0: float, r: EpochResult) -> None:
        view, params = self.view, self.params
        n = float(view.n_samples)
        received = self._received(r)
        travelled = r.flown_m if view.channel.fading.domain == "spatial" else view.step_m
        n_eff_all = min(n, 1.0 + travelled / self.decorrelation_m)
        share = received / n
        mid_x = x0 + 0.5 * r.flown_m * HEADING_UX[r.heading_flown]
        mid_y = y0 + 0.5 * r.flown_m * HEADING_UY[r.heading_flown]
        censored = self._floor_dbm is not None and received < n
        if received == 0 and not censored:
            return  # nothing heard, and no sensitivity to read it by
        loss = self._loss_table(x0, y0, r)
        walls = self._walls_from(mid_x, mid_y)
        sig_s2 = params.shadowing_db**2
        model2 = params.model_sigma_db**2
        if not self._has_prev or self._prev_mid is None:
            rho = 0.0
        else:
            gap = math.hypot(mid_x - self._prev_mid[0], mid_y - self._prev_mid[1])
            rho = math.exp(-gap / params.shadowing_corr_m) if sig_s2 > 0.0 else 0.0
        weight = 1.0
        if params.revisit_block_m > 0.0:
            # The shadowing and the fade field are fixed in space: a reading whose leg middle
            # falls where earlier ones did repeats their error. Weight 1/(1 + earlier ones).
            key = (int(mid_x // params.revisit_block_m), int(mid_y // params.revisit_block_m))
            seen = self._readings.get(key, 0)
            self._readings[key] = seen + 1
            weight = 1.0 / (1.0 + seen)
        else:
            seen = 0
        lo, hi = params.p0_range_dbm
        if censored and self._floor_dbm is not None:
            # The lost samples: each below the sensitivity (docs/model.md §4.9).
            var_g = sig_s2 * (1.0 - rho * rho) + self._prev_noise2 * rho * rho + model2
            fold_censored(
                self.s0, self.s1, self.extra, self._prev, loss, self._nlos_row, self._los_row,
                self._wall_row, walls, self._floor_dbm, rho, var_g,
                (1.0 - share) * n_eff_all, weight, lo, hi, params.residual_dof == 0.0,
            )  # fmt: skip
        if received == 0:
            return
        n_eff = n_eff_all if received == n else max(1.0, share * n_eff_all)
        bias, fade_sd = fade_stats_db(view.channel, n_eff)
        noise2 = fade_sd**2 + model2
        if not self._has_prev:
            var = sig_s2 + noise2
        else:
            var = sig_s2 * (1.0 - rho * rho) + noise2 * (1.0 + rho * rho)
        w = 1.0 / var
        if seen:
            w /= 1.0 + seen
        fold_reading(
            self.s0, self.s1, self.s2, self.extra, self._prev, loss, self._nlos_row,
            self._los_row, self._wall_row, walls, r.rss_avg_dbm - bias, rho, w, var, weight,
            float(params.residual_dof), lo, hi,
        )  # fmt: skip
        self._has_prev = True
        self._prev_noise2 = noise2
        self._prev_mid = (mid_x, mid_y)
