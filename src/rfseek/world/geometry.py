"""Grid geometry kernels: line of sight, free distance along a ray, free points.

The inner loop of every episode calls these, so they are numba kernels on primitive
arguments: ``walls`` is the floor plan's occupancy grid (bool, shape (ny, nx), True = wall,
row ``iy = 0`` at the south edge) and ``cell_m`` its cell size [m]. Cell ``(iy, ix)`` is the
closed square x ∈ [ix·cell_m, (ix+1)·cell_m], y ∈ [iy·cell_m, (iy+1)·cell_m].

The touching rule, shared by every kernel here, by the oracle and by the UAV:

- a segment (or a point) is *blocked* if it touches the closed square of any wall cell:
  passing exactly through a grid vertex shared with a wall cell (cutting a corner) or
  running exactly along a wall cell's edge counts as touching;
- the outside of the map counts as wall, so touching the map's border x = 0, x = width,
  y = 0 or y = height, or leaving the map, is blocked too.

The test is exact (cells are found by a column sweep, not by sampling points) up to a
tolerance of ``TOUCH_EPS_CELLS`` = 1e-9 cell: wall squares are grown by that much, so
floating-point rounding can only ever block a segment that misses a wall by less than a
nanometre, never free a segment that touches one.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rfseek._compiled import uncounted, uncounted_inline

__all__ = [
    "HEADING_UX",
    "HEADING_UY",
    "N_HEADINGS",
    "TOUCH_EPS_CELLS",
    "free_distance",
    "point_free",
    "segment_blocked",
]

TOUCH_EPS_CELLS = 1e-9  # [cells] wall squares are grown by this much (see module doc)

N_HEADINGS = 8
_DIAG = math.sqrt(0.5)
# Unit vectors of the eight headings a·45° counter-clockwise from east (exact on the axes).
HEADING_UX = np.array([1.0, _DIAG, 0.0, -_DIAG, -1.0, -_DIAG, 0.0, _DIAG])
HEADING_UY = np.array([0.0, _DIAG, 1.0, _DIAG, 0.0, -_DIAG, -1.0, -_DIAG])


@uncounted_inline
def segment_blocked(
    walls: np.ndarray, cell_m: float, x0: float, y0: float, x1: float, y1: float
) -> bool:
    """True if the closed segment (x0, y0)–(x1, y1) [m] touches a wall cell or the map border.

    ``walls``: bool (ny, nx), True = wall, row 0 south; ``cell_m`` [m]. A zero-length
    segment is blocked iff its point touches a wall cell or lies on or off the border.
    Non-finite coordinates are blocked.
    """
    eps = TOUCH_EPS_CELLS
    ny, nx = walls.shape
    gx0 = x0 / cell_m
    gy0 = y0 / cell_m
    gx1 = x1 / cell_m
    gy1 = y1 / cell_m
    # Inside the open map (border grown by eps) at both ends; the map is convex. Written as
    # positive conditions so that NaN is blocked.
    if not (
        gx0 > eps
        and gx0 < nx - eps
        and gx1 > eps
        and gx1 < nx - eps
        and gy0 > eps
        and gy0 < ny - eps
        and gy1 > eps
        and gy1 < ny - eps
    ):
        return True
    if gx1 < gx0:
        gx0, gx1 = gx1, gx0
        gy0, gy1 = gy1, gy0
    dx = gx1 - gx0
    dy = gy1 - gy0
    y_min = min(gy0, gy1)
    y_max = max(gy0, gy1)
    ix_lo = max(math.ceil(gx0 - eps) - 1, 0)
    ix_hi = min(math.floor(gx1 + eps), nx - 1)
    for ix in range(ix_lo, ix_hi + 1):
        # The part of the segment inside column ix (grown by eps) spans [ya, yb] in y.
        if dx > 0.0:
            xa = max(gx0, ix - eps)
            xb = min(gx1, ix + 1.0 + eps)
            ya = gy0 + (xa - gx0) / dx * dy
            yb = gy0 + (xb - gx0) / dx * dy
        else:
            ya = gy0
            yb = gy1
        ylo = min(max(min(ya, yb), y_min), y_max)
        yhi = max(min(max(ya, yb), y_max), y_min)
        iy_lo = max(math.ceil(ylo - eps) - 1, 0)
        iy_hi = min(math.floor(yhi + eps), ny - 1)
        for iy in range(iy_lo, iy_hi + 1):
            if walls[iy, ix]:
                return True
    return False


@numba.njit(cache=True, nogil=True)
def point_free(walls: np.ndarray, cell_m: float, x: float, y: float) -> bool:
    """True if the point (x, y) [m] touches no wall cell and lies strictly inside the map."""
    return not segment_blocked(walls, cell_m, x, y, x, y)


@uncounted
def free_distance(
    walls: np.ndarray,
    cell_m: float,
    x0: float,
    y0: float,
    ux: float,
    uy: float,
    max_len_m: float,
) -> float:
    """Distance [m] from (x0, y0) along direction (ux, uy) to the first wall or the border.

    The smallest t ≥ 0 at which the point (x0, y0) + t·u touches a blocked cell under the
    module's touching rule, capped at ``max_len_m`` [m]; ``u`` is normalised here (a zero
    direction, a blocked start point or ``max_len_m`` ≤ 0 give 0). For every t below the
    result, ``segment_blocked`` calls the segment from the start to (x0, y0) + t·u free.
    """
    eps = TOUCH_EPS_CELLS
    ny, nx = walls.shape
    norm = math.hypot(ux, uy)
    if not (norm > 0.0 and max_len_m > 0.0) or not point_free(walls, cell_m, x0, y0):
        return 0.0
    ux = ux / norm
    uy = uy / norm
    gx0 = x0 / cell_m
    gy0 = y0 / cell_m
    t_best = max_len_m / cell_m  # [cells]
    # The map border (the outside counts as wall, grown by eps).
    if ux > 0.0:
        t_best = min(t_best, (nx - eps - gx0) / ux)
    elif ux < 0.0:
        t_best = min(t_best, (eps - gx0) / ux)
    if uy > 0.0:
        t_best = min(t_best, (ny - eps - gy0) / uy)
    elif uy < 0.0:
        t_best = min(t_best, (eps - gy0) / uy)
    t_best = max(t_best, 0.0)
    # Columns touched by the capped ray, visited in the ray's order so that the sweep can
    # stop once a column is entered after the best hit so far.
    gx1 = gx0 + t_best * ux
    ix_first = max(math.ceil(min(gx0, gx1) - eps) - 1, 0)
    ix_last = min(math.floor(max(gx0, gx1) + eps), nx - 1)
    n_cols = ix_last - ix_first + 1
    for k in range(n_cols):
        ix = ix_first + k if ux >= 0.0 else ix_last - k
        if ux != 0.0:
            ta = (ix - eps - gx0) / ux
            tb = (ix + 1.0 + eps - gx0) / ux
            t_in = min(ta, tb)
            t_out = max(ta, tb)
        else:
            t_in = -math.inf
            t_out = math.inf
        if t_in >= t_best:
            break
        t_lo = max(t_in, 0.0)
        t_hi = min(t_out, t_best)
        if t_lo > t_hi:
            continue
        ya = gy0 + t_lo * uy
        yb = gy0 + t_hi * uy
        iy_lo = max(math.ceil(min(ya, yb) - eps) - 1, 0)
        iy_hi = min(math.floor(max(ya, yb) + eps), ny - 1)
        for iy in range(iy_lo, iy_hi + 1):
            if not walls[iy, ix]:
                continue
            if uy > 0.0:
                t_enter = max(t_lo, (iy - eps - gy0) / uy)
            elif uy < 0.0:
                t_enter = max(t_lo, (iy + 1.0 + eps - gy0) / uy)
            else:
                t_enter = t_lo
            t_best = min(t_best, t_enter)
    return max(t_best, 0.0) * cell_m
