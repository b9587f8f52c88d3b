"""The site of a cell: the fields the sensor adds to the distance path loss (radio/site.py).

``build_site`` joins the floor plan (walls per material crossed from the source, geometric
LOS: ``world.crossings``) with the channel's building (``radio.building``) and indoor model
(``radio.propagation``) into the kernel's plain arrays, once per (plan, channel), cached on
the ``EpisodeSpec``. Each episode then draws its own shadowing realisation
(``SiteFields.draw_shadow``) right after its fading field, from the episode's generator.

Per floor cell: ``loss_db`` = the model's loss at the cell centre minus its LOS line (walls,
NLOS formula), ``los`` = no wall crossed. The shadowing has one unit field per condition
(LOS, NLOS, each with its d_corr) on a node grid over the floor; a node takes the condition
of the floor cell that holds it, and its value is σ_cond · u_cond there.

With ``los_rule = "probability"`` (38.901 InH only) the LOS condition is not the map's: each
episode draws it first (``LosDraw``), from its generator, before its shadowing — a unit
Gaussian field on a 1 m node grid with correlation exp(−Δ/10 m), u = Φ(g) at the node
nearest each cell centre, LOS where u < Pr_LOS(d_2D) (Table 7.4.2-1, mixed office; the
spatial consistency of 38.901 clause 7.6.3.3) — and the cell's loss, fading and shadowing
condition follow it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from rfseek.errors import ConfigError
from rfseek.radio import Channel, Fading
from rfseek.radio.building import DEFAULT_CORR_M
from rfseek.radio.fading import FUSED, FUSED_WAVES
from rfseek.radio.propagation import (
    LOS_STATE_CORR_M,
    WALL_MATERIALS,
    indoor_model,
    inh_los_probability,
    los_from_gaussian,
)
from rfseek.radio.shadowing import Shadowing, draw_shadowing, unit_fields
from rfseek.radio.site import NO_GRID, NO_MASK, NO_RHO, ORIGIN, Site, no_site
from rfseek.world import FloorPlan
from rfseek.world.crossings import crossing_field
from rfseek.world.materials import DEFAULT_LOSS_DB

ZERO_LINES = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0])  # PL = 0 dB: a radio map holds the gain
ZERO_LINES.setflags(write=False)

__all__ = ["Coverage", "LosDraw", "SiteFields", "build_site", "coverage", "wall_losses_db"]

# The standards that give their own per-wall losses for light and heavy walls; every other
# loss default is world.materials.DEFAULT_LOSS_DB (COST 231 MWM; 3GPP 38.901 Table 7.4.3-1).


@dataclass(frozen=True)
class LosDraw:
    """The LOS condition drawn per episode (``los_rule = "probability"``, docs/model.md §9.2).

    Attributes:
        loss_los_db, loss_nlos_db: (ny, nx) excess loss per floor cell if LOS / if NLOS [dB].
        distance_m: (ny, nx) d_2D from the source to the cell centre [m].
        node_iy, node_ix: (ny,), (nx,) the node of the LOS field nearest each cell centre.
        field_ny, field_nx: the LOS field's node grid; field_cell_m its spacing [m].
        corr_m: the field's correlation distance [m] (38.901 Table 7.6.3.1-2, InH).
    """

    loss_los_db: npt.NDArray[np.float64]
    loss_nlos_db: npt.NDArray[np.float64]
    distance_m: npt.NDArray[np.float64]
    node_iy: npt.NDArray[np.int64]
    node_ix: npt.NDArray[np.int64]
    field_ny: int
    field_nx: int
    field_cell_m: float = 1.0
    corr_m: float = LOS_STATE_CORR_M

    def draw(self, rng: np.random.Generator) -> npt.NDArray[np.bool_]:
        """One episode's LOS per floor cell (one correlated Gaussian field from ``rng``)."""
        g = unit_fields(self.field_ny, self.field_nx, self.field_cell_m, self.corr_m, rng)[0]
        return np.ascontiguousarray(
            los_from_gaussian(self.distance_m, g[np.ix_(self.node_iy, self.node_ix)])
        )

    @property
    def p_los(self) -> npt.NDArray[np.float64]:
        """(ny, nx) Pr_LOS(d_2D) of each cell centre (38.901 Table 7.4.2-1, mixed office)."""
        return inh_los_probability(self.distance_m)


@dataclass(frozen=True)
class SiteFields:
    """The static site fields of one (plan, channel), in the kernel's plain arrays.

    Attributes:
        loss_db: (ny, nx) excess loss per floor cell [dB], or (0, 0) for none.
        los: (ny, nx) geometric LOS per floor cell (with ``loss_db``), or (0, 0).
        k_plus_1: Rician K + 1 of the fading table's LOS wave where the LOS/NLOS mixture
            applies (1 = the same fading everywhere).
        fading: the fading the episodes draw (the channel's, with the model's LOS K-factor
            when the mixture applies).
        field_db: (my, mx) static smooth gain [dB] on the node grid, or (0, 0).
        field_origin_m: (2,) node (0, 0) of the node grid [m]; field_cell_m its spacing [m].
        shadowing: the shadowing's σ and d_corr per condition, or None.
        node_los: (my, mx) the condition of each shadowing node, or (0, 0).
        shadow_rho: (4,) neighbour correlations of the unit fields (LOS, then NLOS).
        width_m, height_m: the area the shadowing covers [m].
        cell_m: the floor plan's cell side [m].
        lines: the kernel's distance line (``PathLoss.lines``; zero with a radio map, whose
            gain is ``field_db``).
    """

    loss_db: npt.NDArray[np.float64] = field(default_factory=lambda: NO_GRID)
    los: npt.NDArray[np.bool_] = field(default_factory=lambda: NO_MASK)
    k_plus_1: float = 1.0
    fading: Fading = field(default_factory=Fading)
    field_db: npt.NDArray[np.float64] = field(default_factory=lambda: NO_GRID)
    field_origin_m: npt.NDArray[np.float64] = field(default_factory=lambda: ORIGIN)
    field_cell_m: float = 1.0
    shadowing: Shadowing | None = None
    node_los: npt.NDArray[np.bool_] = field(default_factory=lambda: NO_MASK)
    shadow_rho: npt.NDArray[np.float64] = field(default_factory=lambda: NO_RHO)
    width_m: float = 0.0
    height_m: float = 0.0
    lines: npt.NDArray[np.float64] = field(default_factory=lambda: ZERO_LINES)
    cell_m: float = 1.0  # the floor plan's cell side [m] (the cell fields' grid)
    los_draw: LosDraw | None = None  # los_rule = "probability": LOS drawn per episode
    # The receiver's sensitivity [dBm] (Channel.sensitivity_dbm; None: every sample received).
    sensitivity_dbm: float | None = None

    @property
    def rician_fused(self) -> bool:
        """The episodes' table is the Rician N = 32 one (32 diffuse waves + the LOS wave, the
        ``sos`` generator), which the compiled site sensor rotates with the fused kernel."""
        f = self.fading
        return FUSED and f.generator == "sos" and f.k_factor > 0.0 and f.n_sinusoids == FUSED_WAVES

    @property
    def active(self) -> bool:
        """True if the site adds anything to the distance path loss and the fading."""
        return bool(
            self.loss_db.shape[0] > 0 or self.field_db.shape[0] > 0 or self.shadowing is not None
        )

    def episode_site(self, rng: np.random.Generator) -> Site | None:
        """The kernel's site for one episode (its shadowing drawn from ``rng``), or None.

        None (the sensor's site-free loop) only without site terms and without a receiver
        sensitivity; a sensitivity alone gives a site that adds nothing but the floor, and
        draws nothing from ``rng``. So does a Rician table of N = 32 (``rician_fused``): the
        site sensor takes it through the fused 32 + LOS-wave rotation, the site-free loop
        through the general one, with the very same samples (docs/model.md §2.4)."""
        if not self.active:
            if self.sensitivity_dbm is None and not self.rician_fused:
                return None
            return no_site(self.sensitivity_dbm)
        if self.los_draw is not None:
            return self.with_los(self.los_draw.draw(rng)).episode_site(rng)
        floor = -math.inf if self.sensitivity_dbm is None else float(self.sensitivity_dbm)
        return Site(
            True, self.loss_db, self.los, self.cell_m, float(self.k_plus_1), self.field_db,
            self.draw_shadow(rng), self.field_origin_m, float(self.field_cell_m),
            self.shadow_rho, floor,
        )  # fmt: skip

    def with_los(self, los: npt.NDArray[np.bool_]) -> SiteFields:
        """These fields with the LOS condition ``los`` per floor cell (``los_rule =
        "probability"``): the loss of each cell's condition, its shadowing nodes' condition."""
        d = self.los_draw
        assert d is not None
        los = np.asarray(los, dtype=np.bool_)
        loss_db = np.ascontiguousarray(np.where(los, d.loss_los_db, d.loss_nlos_db))
        node_los = self.node_los
        if self.shadowing is not None:
            node_los = np.ascontiguousarray(los[np.ix_(self._node_iy, self._node_ix)])
        return replace(self, los_draw=None, loss_db=loss_db, los=los, node_los=node_los)

    @property
    def _node_iy(self) -> npt.NDArray[np.int64]:
        h, n = self.field_cell_m, self.node_los.shape[0]
        return _node_index(n, h, self.cell_m, self.los.shape[0])

    @property
    def _node_ix(self) -> npt.NDArray[np.int64]:
        h, n = self.field_cell_m, self.node_los.shape[1]
        return _node_index(n, h, self.cell_m, self.los.shape[1])

    def draw_shadow(self, rng: np.random.Generator) -> npt.NDArray[np.float64]:
        """One episode's shadowing field on the node grid [dB], or (0, 0) for none."""
        sh = self.shadowing
        if sh is None:
            return NO_GRID
        m = draw_shadowing(sh, self.width_m, self.height_m, rng)
        return np.ascontiguousarray(
            np.where(self.node_los, sh.sigma_los_db * m.unit_los, sh.sigma_nlos_db * m.unit_nlos)
        )


def wall_losses_db(channel: Channel) -> dict[str, float]:
    """Loss per wall crossed [dB] for each material: the building's, else the model's default
    (its standard's own value where it gives one, else ``world.materials.DEFAULT_LOSS_DB``)."""
    pl = channel.pathloss
    if pl.model in ("cost231-multiwall", "winner2-a1"):
        model = indoor_model(
            pl.model, pl.carrier_hz, wall_loss_db=dict(channel.building.wall_loss_db)
        )
        return dict(zip(WALL_MATERIALS, model.wall_losses_db, strict=True))  # type: ignore[attr-defined]
    return {
        **{m: float(DEFAULT_LOSS_DB[m]) for m in WALL_MATERIALS},
        **channel.building.wall_loss_db,
    }


def _node_index(n_nodes: int, node_m: float, cell_m: float, n_cells: int) -> npt.NDArray[np.int64]:
    """The floor cell holding each shadowing node (node k at k·node_m) [index]."""
    return np.minimum((np.arange(n_nodes) * node_m / cell_m).astype(np.int64), n_cells - 1)


def _los_draw(
    plan: FloorPlan, model: object, d_cell: npt.NDArray[np.float64], counts: npt.NDArray[np.float64]
) -> LosDraw:
    """What ``los_rule = "probability"`` draws from: both conditions' loss, Pr_LOS, the field."""
    excess = model.excess_db  # type: ignore[attr-defined]
    shape = d_cell.shape
    loss_los = np.ascontiguousarray(excess(d_cell, counts, np.ones(shape, dtype=np.bool_)))
    loss_nlos = np.ascontiguousarray(excess(d_cell, counts, np.zeros(shape, dtype=np.bool_)))
    h = 1.0  # LOS field node spacing [m]: d_corr / 10
    field_nx = math.ceil(plan.width_m / h - 1e-9) + 1
    field_ny = math.ceil(plan.height_m / h - 1e-9) + 1
    ny, nx = plan.shape
    iy = np.minimum(np.floor((np.arange(ny) + 0.5) * plan.cell_m / h + 0.5), field_ny - 1)
    ix = np.minimum(np.floor((np.arange(nx) + 0.5) * plan.cell_m / h + 0.5), field_nx - 1)
    dist = np.array(d_cell, dtype=np.float64)
    for a in (loss_los, loss_nlos, dist):
        a.setflags(write=False)
    return LosDraw(
        loss_los, loss_nlos, dist, iy.astype(np.int64), ix.astype(np.int64), field_ny,
        field_nx, h,
    )  # fmt: skip


def build_site(plan: FloorPlan, channel: Channel) -> SiteFields:
    """The site fields of ``channel`` on ``plan``: none for a distance-only channel."""
    pl, b = channel.pathloss, channel.building
    fading = channel.fading
    loss_db, los, k_plus_1 = NO_GRID, NO_MASK, 1.0
    los_draw: LosDraw | None = None
    sigma = (0.0, 0.0)
    corr = (DEFAULT_CORR_M, DEFAULT_CORR_M)
    if b.los_rule == "probability" and (pl.model != "3gpp-38.901-inh" or b.radio_map is not None):
        raise ConfigError(
            f"los_rule 'probability' is 3GPP TR 38.901 InH's LOS probability: use it with "
            f"pathloss '3gpp-38.901-inh' and no radio map (got {pl.model!r}"
            f"{' and a radio map' if b.radio_map is not None else ''})"
        )
    if pl.indoor:
        model = indoor_model(
            pl.model, pl.carrier_hz, min_distance_m=pl.min_distance_m,
            **({} if pl.model in ("3gpp-38.901-inh", "itu-p1238")
               else {"wall_loss_db": wall_losses_db(channel)}),
        )  # fmt: skip
        crossings = crossing_field(plan)
        ny, nx = plan.shape
        cx = (np.arange(nx) + 0.5) * plan.cell_m - plan.source_m[0]
        cy = (np.arange(ny) + 0.5) * plan.cell_m - plan.source_m[1]
        d_cell = np.hypot(cx[None, :], cy[:, None])  # (ny, nx) [m]
        loss_db = np.ascontiguousarray(
            model.excess_db(d_cell, crossings.counts.astype(np.float64), crossings.los)
        )
        loss_db.setflags(write=False)
        los = crossings.los
        if b.los_rule == "probability":
            los_draw = _los_draw(plan, model, d_cell, crossings.counts.astype(np.float64))
        cond_los, cond_nlos = model.condition(True), model.condition(False)
        sigma = (cond_los.sigma_sf_db, cond_nlos.sigma_sf_db)
        corr = (cond_los.corr_distance_m, cond_nlos.corr_distance_m)
        if b.los_fading and cond_los.k_factor_db is not None and fading.generator == "sos":
            k = 10.0 ** (cond_los.k_factor_db / 10.0)
            fading, k_plus_1 = replace(fading, k_factor=k), k + 1.0
    if b.shadowing_db is not None:
        sigma = (b.shadowing_db, b.shadowing_db)
    if b.shadowing_corr_m is not None:
        corr = (b.shadowing_corr_m, b.shadowing_corr_m)
    site = SiteFields(
        loss_db=loss_db,
        los=los,
        k_plus_1=k_plus_1,
        fading=fading,
        lines=pl.lines,
        cell_m=float(plan.cell_m),
        los_draw=los_draw,
        sensitivity_dbm=channel.sensitivity_dbm,
    )
    gain = None
    if b.radio_map is not None:
        gain = _radio_map_gain(plan, channel)
        site = replace(
            site, lines=ZERO_LINES, field_db=gain.grid, field_origin_m=gain.origin_m,
            field_cell_m=gain.cell_m,
        )  # fmt: skip
        if b.shadowing_db is None:
            sigma = (0.0, 0.0)
    if max(sigma) <= 0.0:
        return site
    shadowing = Shadowing(sigma[0], sigma[1], corr[0], corr[1])
    h = shadowing.cell_m
    nodes_x = math.ceil(plan.width_m / h - 1e-9) + 1
    nodes_y = math.ceil(plan.height_m / h - 1e-9) + 1
    if los.shape[0] > 0:
        ix = _node_index(nodes_x, h, plan.cell_m, los.shape[1])
        iy = _node_index(nodes_y, h, plan.cell_m, los.shape[0])
        node_los = np.ascontiguousarray(los[np.ix_(iy, ix)])
    else:
        node_los = np.ones((nodes_y, nodes_x), dtype=np.bool_)
    rho = np.array(
        [math.exp(-h / corr[0]), math.exp(-math.sqrt(2.0) * h / corr[0]),
         math.exp(-h / corr[1]), math.exp(-math.sqrt(2.0) * h / corr[1])]
    )  # fmt: skip
    if node_los.shape != (nodes_y, nodes_x):  # pragma: no cover - guarded by construction
        raise ConfigError("shadowing node grid does not match its condition grid")
    field_db = site.field_db
    if gain is not None:  # the map's gain resampled onto the shadowing's nodes
        field_db = _resample(gain, h, nodes_y, nodes_x)
    return replace(
        site, field_cell_m=h, field_origin_m=ORIGIN, field_db=field_db, shadowing=shadowing,
        node_los=node_los, shadow_rho=rho, width_m=plan.width_m, height_m=plan.height_m,
    )  # fmt: skip


@dataclass(frozen=True)
class _Gain:
    grid: npt.NDArray[np.float64]  # (my, mx) path gain [dB] on nodes, NaN filled
    origin_m: npt.NDArray[np.float64]  # (2,) node (0, 0) [m]
    cell_m: float


def _radio_map_gain(plan: FloorPlan, channel: Channel) -> _Gain:
    """The building's radio map, checked against the plan, as a node grid without NaN.

    Values sit at the map's cell centres; cells no ray reached (NaN, on walls only after the
    check) take the value of the nearest covered cell, so interpolation never meets a NaN.
    """
    from scipy import ndimage

    from rfseek.radio.radiomap import load_radio_map, validate_for_plan

    path = channel.building.radio_map
    assert path is not None
    rmap = validate_for_plan(load_radio_map(path), plan, carrier_hz=channel.pathloss.carrier_hz)
    grid = np.array(rmap.path_gain_db, dtype=np.float64)
    missing = ~np.isfinite(grid)
    if missing.all():
        raise ConfigError(f"radio map {path}: no covered cell; rebuild it with more rays")
    if missing.any():
        _, (iy, ix) = ndimage.distance_transform_edt(missing, return_indices=True)
        grid = grid[iy, ix]
    c = float(rmap.cell_m)
    origin = np.array([rmap.origin_m[0] + 0.5 * c, rmap.origin_m[1] + 0.5 * c])
    grid = np.ascontiguousarray(grid)
    grid.setflags(write=False)
    origin.setflags(write=False)
    return _Gain(grid, origin, c)


def _resample(gain: _Gain, cell_m: float, ny: int, nx: int) -> npt.NDArray[np.float64]:
    """``gain`` bilinearly at the nodes (j·cell, i·cell), i < ny, j < nx (edges clamped)."""
    from rfseek.radio.shadowing import shadow_at

    out = np.empty((ny, nx))
    for i in range(ny):
        for j in range(nx):
            out[i, j] = shadow_at(
                gain.grid, gain.origin_m, gain.cell_m, j * cell_m, i * cell_m, 1.0, 1.0
            )
    return out


@dataclass(frozen=True)
class Coverage:
    """The mean received power over a floor's free cells (``rfseek map show --radio``).

    Arrays of shape (k,), one entry per free cell, south row first: cell centres ``x_m``,
    ``y_m`` [m]; ``pathloss_db`` the model's mean loss (distance line + walls and NLOS
    excess) [dB]; ``walls_crossed`` on the straight line from the source (all materials);
    ``los``; ``shadowing_db`` one realisation (0 without); ``mean_rss_dbm`` = P_tx −
    pathloss + shadowing [dBm] (the fast fading averaged out).
    """

    x_m: npt.NDArray[np.float64]
    y_m: npt.NDArray[np.float64]
    pathloss_db: npt.NDArray[np.float64]
    walls_crossed: npt.NDArray[np.int64]
    los: npt.NDArray[np.bool_]
    shadowing_db: npt.NDArray[np.float64]
    mean_rss_dbm: npt.NDArray[np.float64]

    COLUMNS = ("x_m", "y_m", "pathloss_db", "walls_crossed", "los", "shadowing_db",
               "mean_rss_dbm")  # fmt: skip

    def grid(self, plan: FloorPlan, column: str = "mean_rss_dbm") -> npt.NDArray[np.float64]:
        """One column as a (ny, nx) grid over ``plan`` (NaN on walls)."""
        out = np.full(plan.shape, np.nan)
        iy = np.floor(self.y_m / plan.cell_m).astype(np.int64)
        ix = np.floor(self.x_m / plan.cell_m).astype(np.int64)
        out[iy, ix] = getattr(self, column)
        return out


def coverage(plan: FloorPlan, channel: Channel, rng: np.random.Generator | None = None) -> Coverage:
    """The mean RSS of ``channel`` over ``plan``'s free cells; one shadowing draw from ``rng``
    (none if ``rng`` is None or the channel has no shadowing)."""
    from rfseek.radio.shadowing import shadow_at

    site = build_site(plan, channel)
    iy, ix = np.nonzero(~np.asarray(plan.walls))
    x = np.asarray((ix + 0.5) * plan.cell_m, dtype=np.float64)
    y = np.asarray((iy + 0.5) * plan.cell_m, dtype=np.float64)
    d = np.hypot(x - plan.source_m[0], y - plan.source_m[1])
    pathloss = channel.pathloss.loss_db(d)  # the distance line
    if site.field_db.shape[0] > 0:  # a radio map: its gain is the whole mean path loss
        pathloss = np.array([
            -shadow_at(site.field_db, site.field_origin_m, site.field_cell_m, xi, yi, 1.0, 1.0)
            for xi, yi in zip(x.tolist(), y.tolist(), strict=True)
        ])  # fmt: skip
    if site.loss_db.shape[0] > 0:
        pathloss = pathloss + site.loss_db[iy, ix]
        los = np.asarray(site.los[iy, ix], dtype=np.bool_)
    else:
        los = np.ones(x.shape, dtype=np.bool_)
    walls = crossing_field(plan).total[iy, ix].astype(np.int64)
    shadow = np.zeros(x.shape)
    if rng is not None and site.shadowing is not None:
        field_db = site.draw_shadow(rng)
        rho = site.shadow_rho
        for k in range(x.shape[0]):
            j = 0 if los[k] else 2
            shadow[k] = shadow_at(
                field_db, site.field_origin_m, site.field_cell_m, float(x[k]), float(y[k]),
                float(rho[j]), float(rho[j + 1]),
            )  # fmt: skip
    return Coverage(
        x_m=x, y_m=y, pathloss_db=np.asarray(pathloss, dtype=np.float64), walls_crossed=walls,
        los=los, shadowing_db=shadow, mean_rss_dbm=channel.p_tx_dbm - pathloss + shadow,
    )  # fmt: skip
