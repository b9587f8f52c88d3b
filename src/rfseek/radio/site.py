"""Site-specific terms of the mean received power, and LOS-dependent fast fading.

In a real building the mean RSS is not a bowl in the distance alone. On top of the distance
line PL(d) = a + b·log10(d²) (``pathloss.py``) the sensor adds, per sample at (x, y):

- ``loss_db`` (ny, nx): a piecewise-constant field over the floor plan's cells, the *excess*
  loss [dB] of the site model over its distance line (wall penetration, the NLOS formula's
  excess over the LOS one), evaluated once per cell centre for one (plan, source, model). A
  sample takes the value of the cell that contains it (the sub-cell rule).
- ``field_db`` and ``shadow_db`` (my, mx): smooth gains [dB] on a node grid with origin
  ``field_origin_m`` and spacing ``field_cell_m``, bilinearly interpolated, clamped at the
  edges (``shadowing.shadow_at``): ``field_db`` is static (a radio map's path gain),
  ``shadow_db`` one realisation of the correlated shadowing per episode, its interpolation
  renormalised to the nodes' variance with the neighbour correlations of the sample's
  condition (LOS or NLOS).
- ``sensitivity_dbm``: the receiver's floor (−inf: none); a sample below it is not received
  (the sensor then keeps its own per-sample accumulator of the received samples).
- ``los`` (ny, nx): geometric line of sight per cell. Where it is False and ``k_plus_1`` > 1,
  the fast fading is Rayleigh: the diffuse waves alone, rescaled to unit mean power
  (the LOS wave is the table's last column, ``fading.py``); where it is True the full
  Rician table.

The sensor walks a straight leg in *runs* (``cell_run``, ``node_run``; the loop is
``sensing_kernels._sense_leg_site``): consecutive samples in one floor cell and between the
same node rows and columns, spanning at most ``RUN_NODE_FRACTION`` of the node spacing. The
cell terms are constant over a run (exact); the smooth terms are evaluated exactly at its
first and last sample and linearly in between — within 0.03 dB of the per-sample value for
σ = 8 dB shadowing on a 1 m grid (docs/model.md §9.6).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np
import numpy.typing as npt

__all__ = [
    "NO_GRID",
    "NO_MASK",
    "NO_RHO",
    "ORIGIN",
    "Site",
    "SiteTerms",
    "cell_run",
    "has_floor",
    "no_site",
    "node_run",
    "run_cap",
    "site_gain_at",
    "site_terms_at",
]

NO_GRID = np.zeros((0, 0), dtype=np.float64)  # "no field" (read-only)
NO_GRID.setflags(write=False)
NO_MASK = np.zeros((0, 0), dtype=np.bool_)  # "no LOS mask" (read-only)
NO_MASK.setflags(write=False)
ORIGIN = np.zeros(2)  # (0, 0) [m]
ORIGIN.setflags(write=False)
NO_RHO = np.ones(4)  # plain bilinear interpolation
NO_RHO.setflags(write=False)


class Site(NamedTuple):
    """The site-specific terms the sensor adds to each sample (see the module docstring)."""

    active: bool  # any of the terms below is present
    loss_db: npt.NDArray[np.float64]  # (ny, nx) excess loss per floor cell [dB], or (0, 0)
    los: npt.NDArray[np.bool_]  # (ny, nx) geometric LOS per floor cell (with loss_db)
    cell_m: float  # floor cell side [m]
    k_plus_1: float  # Rician K + 1 of the table's LOS wave (1 = no LOS/NLOS mixture)
    field_db: npt.NDArray[np.float64]  # (my, mx) static gain on the node grid [dB], or (0, 0)
    shadow_db: npt.NDArray[np.float64]  # (my, mx) this episode's shadowing [dB], or (0, 0)
    field_origin_m: npt.NDArray[np.float64]  # (2,) node (0, 0) of the smooth grids [m]
    field_cell_m: float  # node spacing [m]
    # Neighbour correlations of the shadowing's unit fields, [ρ(h), ρ(√2·h)] in LOS then
    # NLOS: the interpolation is renormalised to unit variance (``shadowing.shadow_at``).
    shadow_rho: npt.NDArray[np.float64]  # (4,)
    # The receiver's sensitivity [dBm] (−inf: none): a sample below it is not received, the
    # window averages the received ones (docs/model.md §3.3). Carried here so that a channel
    # without a floor keeps the sensor's site-free loop (``site`` None) untouched.
    sensitivity_dbm: float = -math.inf


class SiteTerms(NamedTuple):
    """What a site adds at one point, term by term [dB] (``site_terms_at``)."""

    loss_db: float  # the cell's excess loss (walls, NLOS formula)
    field_db: float  # the static smooth gain (a radio map's)
    shadow_db: float  # this episode's shadowing
    los: bool  # the cell's LOS condition

    @property
    def gain_db(self) -> float:
        """−loss + field + shadow: what the sensor adds to the distance line [dB]."""
        return -self.loss_db + self.field_db + self.shadow_db


def site_terms_at(site: Site, x: float, y: float) -> SiteTerms:
    """The site's terms at (x, y): the per-point reference of what the sensor's runs evaluate
    (exact at a run's ends; the cell terms exact everywhere), for traces and tests."""
    from rfseek.radio.shadowing import shadow_at

    loss = field = shadow = 0.0
    los = True
    if site.loss_db.shape[0] > 0:  # the cell fields: loss_db and los, of the floor's shape
        ny, nx = site.loss_db.shape
        fx, fy = x / site.cell_m, y / site.cell_m
        ix = min(int(fx), nx - 1) if fx > 0.0 else 0
        iy = min(int(fy), ny - 1) if fy > 0.0 else 0
        loss = float(site.loss_db[iy, ix])
        los = bool(site.los[iy, ix])
    origin, h = site.field_origin_m, site.field_cell_m
    if site.field_db.shape[0] > 0:
        field = float(shadow_at(site.field_db, origin, h, x, y, 1.0, 1.0))
    if site.shadow_db.shape[0] > 0:
        k = 0 if los else 2
        rho = site.shadow_rho
        shadow = float(shadow_at(site.shadow_db, origin, h, x, y, rho[k], rho[k + 1]))
    return SiteTerms(loss, field, shadow, los)


def site_gain_at(site: Site, x: float, y: float) -> tuple[float, bool]:
    """(gain [dB] the site adds at (x, y), its LOS there): −loss + field + shadow
    (``site_terms_at``)."""
    terms = site_terms_at(site, x, y)
    return terms.gain_db, terms.los


def no_site(sensitivity_dbm: float | None = None) -> Site:
    """A site that adds nothing: the distance path loss and the fading table alone (with the
    receiver's ``sensitivity_dbm`` [dBm] floor, if given)."""
    floor = -math.inf if sensitivity_dbm is None else float(sensitivity_dbm)
    return Site(False, NO_GRID, NO_MASK, 1.0, 1.0, NO_GRID, NO_GRID, ORIGIN, 1.0, NO_RHO, floor)


def has_floor(site: Site | None) -> bool:
    """Whether ``site`` carries a receiver sensitivity (the sensor must then take its runs)."""
    return site is not None and site.sensitivity_dbm > -math.inf


# A run spans at most this fraction of the node spacing (the smooth terms are linear in it).
RUN_NODE_FRACTION = 0.125
# Samples within this fraction of a step of a cell or node-cell edge end their run: each run
# lies strictly inside its cells, whatever the rounding of the positions.
EDGE_MARGIN_STEPS = 1e-6


@nb.njit(cache=True, nogil=True, inline="always")
def _stay(x: float, dx: float, lo: float, hi: float, cap: int) -> int:
    """How many of the samples x + k·dx, k = 1..cap, lie in [lo, hi) in a row (≥ 1: the first
    is inside by construction); samples within ``EDGE_MARGIN_STEPS`` of an edge end the run."""
    # An edge at least cap + 2 steps away gives a quotient r ≥ cap + 2 up to rounding: the
    # cap, as the division would give, without it.
    if dx > 0.0:
        if hi - x >= (cap + 2) * dx:
            return cap
        r = (hi - x) / dx  # inside while k < r
        if r - EDGE_MARGIN_STEPS > cap:
            return cap
        return max(1, math.ceil(r - EDGE_MARGIN_STEPS) - 1)
    if dx < 0.0:
        if x - lo >= (cap + 2) * -dx:
            return cap
        r = (x - lo) / -dx  # inside while k ≤ r
        if r - EDGE_MARGIN_STEPS >= cap:
            return cap
        return max(1, math.floor(r - EDGE_MARGIN_STEPS))
    return cap


@nb.njit(cache=True, nogil=True, inline="always")
def _cell_span(f: float, n: int) -> tuple[int, float, float]:
    """Floor cell of grid coordinate ``f`` (= x / cell) on an axis of ``n`` cells, and its
    extent [lo, hi) in cells (the edge cells reach to ∓inf: positions are clamped)."""
    k = min(int(f), n - 1) if f > 0.0 else 0
    lo = k * 1.0 if k > 0 else -math.inf
    hi = k + 1.0 if k < n - 1 else math.inf
    return k, lo, hi


@nb.njit(cache=True, nogil=True, inline="always")
def _node_span(f: float, n: int) -> tuple[float, float]:
    """Extent [lo, hi) in node units of the stretch of the node axis (``n`` nodes) that holds
    grid coordinate ``f``: between two nodes, or beyond an edge node (clamped, constant)."""
    if n <= 1:
        return -math.inf, math.inf
    if f < 0.0:
        return -math.inf, 0.0
    if f >= n - 1.0:
        return n - 1.0, math.inf
    k = int(f)
    return k * 1.0, k + 1.0


@nb.njit(cache=True, nogil=True, inline="always")
def run_cap(smooth: bool, field_cell_m: float, dx: float, dy: float, n: int) -> int:
    """Most samples one run may hold on a leg of ``n`` steps (dx, dy) [m]: a run spans at most
    ``RUN_NODE_FRACTION`` of the node spacing when there are ``smooth`` terms (no limit
    without, or when hovering)."""
    step_m = math.hypot(dx, dy)
    if step_m == 0.0 or not smooth:
        return max(n, 1)
    return max(1, int(RUN_NODE_FRACTION * field_cell_m / step_m))


@nb.njit(cache=True, nogil=True, inline="always")
def cell_run(x: float, dx: float, cell_m: float, n_cells: int, cap: int) -> tuple[int, int]:
    """(floor cell of the sample x + dx on an axis of ``n_cells`` cells of ``cell_m``, how many
    of the samples x + k·dx, k = 1..cap, stay in it in a row)."""
    k, lo, hi = _cell_span((x + dx) / cell_m, n_cells)
    return k, _stay(x, dx, lo * cell_m, hi * cell_m, cap)


@nb.njit(cache=True, nogil=True, inline="always")
def node_run(x: float, dx: float, origin_m: float, h: float, n_nodes: int, cap: int) -> int:
    """How many of the samples x + k·dx, k = 1..cap, stay in a row between the node lines
    (spacing ``h``, first node at ``origin_m``, ``n_nodes`` nodes) that hold the first."""
    lo, hi = _node_span((x + dx - origin_m) / h, n_nodes)
    return _stay(x, dx, origin_m + lo * h, origin_m + hi * h, cap)
