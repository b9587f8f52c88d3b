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
- ``los`` (ny, nx): geometric line of sight per cell. Where it is False and ``k_plus_1`` > 1,
  the fast fading is Rayleigh: the diffuse waves alone, rescaled to unit mean power
  (the LOS wave is the table's last column, ``fading.py``); where it is True the full
  Rician table.

The sensor walks a straight leg in *runs* (``site_run``): consecutive samples in one floor
cell and between the same node rows and columns, spanning at most ``RUN_NODE_FRACTION`` of
the node spacing. The cell terms are constant over a run (exact); the smooth terms are
evaluated exactly at its first and last sample and linearly in between — within 0.03 dB of
the per-sample value for σ = 8 dB shadowing on a 1 m grid (docs/model.md §9).

Every array of shape (0, 0) means "none", and a site with nothing active (``active`` False)
leaves the sensor's arithmetic exactly as it was (the paper preset is bit-for-bit unchanged).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np
import numpy.typing as npt

from .shadowing import shadow_at

__all__ = [
    "NO_GRID",
    "NO_MASK",
    "NO_RHO",
    "ORIGIN",
    "Site",
    "no_site",
    "run_cap",
    "site_run",
    "smooth_gain_db",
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


def no_site() -> Site:
    """A site that adds nothing: the distance path loss and the fading table alone."""
    return Site(False, NO_GRID, NO_MASK, 1.0, 1.0, NO_GRID, NO_GRID, ORIGIN, 1.0, NO_RHO)


# A run spans at most this fraction of the node spacing (the smooth terms are linear in it).
RUN_NODE_FRACTION = 0.125
# Samples within this fraction of a step of a cell or node-cell edge end their run: each run
# lies strictly inside its cells, whatever the rounding of the positions.
EDGE_MARGIN_STEPS = 1e-6


@nb.njit(cache=True, nogil=True, inline="always")
def _stay(x: float, dx: float, lo: float, hi: float, cap: int) -> int:
    """How many of the samples x + k·dx, k = 1..cap, lie in [lo, hi) in a row (≥ 1: the first
    is inside by construction); samples within ``EDGE_MARGIN_STEPS`` of an edge end the run."""
    if dx > 0.0:
        r = (hi - x) / dx  # inside while k < r
        if r - EDGE_MARGIN_STEPS > cap:
            return cap
        return max(1, math.ceil(r - EDGE_MARGIN_STEPS) - 1)
    if dx < 0.0:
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
def smooth_gain_db(
    field_db: npt.NDArray[np.float64],
    shadow_db: npt.NDArray[np.float64],
    origin_m: npt.NDArray[np.float64],
    field_cell_m: float,
    rho_side: float,
    rho_diag: float,
    x: float,
    y: float,
) -> float:
    """The smooth terms at (x, y) [dB]: the static field plus the shadowing (its
    renormalisation's neighbour correlations ``rho_side``/``rho_diag`` of the condition)."""
    gain = 0.0
    if field_db.shape[0] > 0:
        gain += shadow_at(field_db, origin_m, field_cell_m, x, y, 1.0, 1.0)
    if shadow_db.shape[0] > 0:
        gain += shadow_at(shadow_db, origin_m, field_cell_m, x, y, rho_side, rho_diag)
    return gain


@nb.njit(cache=True, nogil=True)
def run_cap(
    field_db: npt.NDArray[np.float64],
    shadow_db: npt.NDArray[np.float64],
    field_cell_m: float,
    dx: float,
    dy: float,
    n: int,
) -> int:
    """Most samples one run may hold on a leg of ``n`` steps (dx, dy) [m]: a run spans at most
    ``RUN_NODE_FRACTION`` of the node spacing (no limit without smooth terms or when hovering)."""
    step_m = math.hypot(dx, dy)
    if step_m == 0.0 or (field_db.shape[0] == 0 and shadow_db.shape[0] == 0):
        return max(n, 1)
    return max(1, int(RUN_NODE_FRACTION * field_cell_m / step_m))


@nb.njit(cache=True, nogil=True)
def site_run(
    loss_db: npt.NDArray[np.float64],
    los_grid: npt.NDArray[np.bool_],
    cell_m: float,
    field_db: npt.NDArray[np.float64],
    shadow_db: npt.NDArray[np.float64],
    origin_m: npt.NDArray[np.float64],
    h: float,
    rho: npt.NDArray[np.float64],
    x: float,
    y: float,
    dx: float,
    dy: float,
    cap: int,
) -> tuple[int, float, float, bool]:
    """The next run of samples x + k·dx, y + k·dy (k = 1..count ≤ ``cap``) on a straight leg:
    (count, gain [dB] at k = 1, its change per sample [dB], geometric LOS of the run).

    A run lies in one floor cell (one ``loss_db`` and ``los``: exact) and between the same
    node rows and columns of the smooth grids; there the smooth terms are evaluated exactly at
    the run's first and last sample and linearly in between (docs/model.md §9). Takes a
    ``Site``'s fields one by one (the caller reads them out of the record once per leg).
    """
    x1 = x + dx
    y1 = y + dy
    count = cap
    gain = 0.0
    los = True
    if loss_db.shape[0] > 0:
        ny, nx = loss_db.shape
        ix, lo_x, hi_x = _cell_span(x1 / cell_m, nx)
        iy, lo_y, hi_y = _cell_span(y1 / cell_m, ny)
        gain -= loss_db[iy, ix]
        los = los_grid[iy, ix]
        count = min(
            count,
            _stay(x, dx, lo_x * cell_m, hi_x * cell_m, cap),
            _stay(y, dy, lo_y * cell_m, hi_y * cell_m, cap),
        )
    if field_db.shape[0] == 0 and shadow_db.shape[0] == 0:
        return count, gain, 0.0, los
    grid = shadow_db if shadow_db.shape[0] > 0 else field_db
    my, mx = grid.shape
    lo_x, hi_x = _node_span((x1 - origin_m[0]) / h, mx)
    lo_y, hi_y = _node_span((y1 - origin_m[1]) / h, my)
    count = min(
        count,
        _stay(x, dx, origin_m[0] + lo_x * h, origin_m[0] + hi_x * h, cap),
        _stay(y, dy, origin_m[1] + lo_y * h, origin_m[1] + hi_y * h, cap),
    )
    k = 0 if los else 2
    first = smooth_gain_db(field_db, shadow_db, origin_m, h, rho[k], rho[k + 1], x1, y1)
    slope = 0.0
    if count > 1:
        last = smooth_gain_db(
            field_db, shadow_db, origin_m, h, rho[k], rho[k + 1], x + count * dx, y + count * dy
        )
        slope = (last - first) / (count - 1)
    return count, gain + first, slope, los
