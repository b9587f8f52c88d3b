"""The oracle: the shortest feasible flight from the start into the source's vicinity.

Its flight time is the lower bound every navigator's convergence time is compared with.

Method: Theta* (Nash, Daniel, Koenig & Felner 2007, "Theta*: Any-Angle Path Planning on
Grids") over the free cells' centres, A*-ordered with the admissible heuristic
max(0, |p − source| − r), and with ``segment_blocked`` as the line-of-sight test, so every
leg obeys the UAV's own touching rule (no cutting a wall corner, no sliding along a wall
edge): the oracle never flies a segment the UAV could not. The goal is the disc of radius r
round the source; the flight ends where it first enters the disc, either on a straight leg
aimed at the source or on a leg towards a cell centre inside the disc. A final greedy
pass drops waypoints that a later waypoint can see past.

Approximations (each makes the path at most slightly longer than the true infimum):

- waypoints are cell centres (plus the start and the end point), so the path rounds a
  wall corner at the centre of the free cell diagonal to it, cell_m/√2 off the corner,
  instead of grazing it (which the touching rule forbids anyway);
- Theta* is not guaranteed optimal among such paths; in practice it is within a fraction
  of a percent (the tests compare it with an exhaustive visibility graph on the toy map).
"""

from __future__ import annotations

import functools
import heapq
import math
from dataclasses import dataclass

import numba
import numpy as np

from rfseek.errors import MapError, check_nonnegative, check_positive

from .floorplan import FloorPlan
from .geometry import segment_blocked

__all__ = ["OraclePath", "shortest_flight"]


@dataclass(frozen=True, eq=False)
class OraclePath:
    """The oracle's flight.

    Attributes:
        length_m: path length [m] from the start to where it enters the goal disc.
        waypoints_m: (k, 2) [m], k ≥ 1: the start, the turning points, the end point
            (on the goal disc's edge; just the start if it is already inside the disc).
            Read-only.
        goal_radius_m: radius [m] of the goal disc round the source.
    """

    length_m: float
    waypoints_m: np.ndarray  # (k, 2) [m]
    goal_radius_m: float

    def time_s(self, speed_mps: float) -> float:
        """Flight time [s] at constant ``speed_mps`` [m/s]."""
        return self.length_m / check_positive("speed_mps", speed_mps, "m/s")


def shortest_flight(plan: FloorPlan, goal_radius_m: float = 5.0) -> OraclePath:
    """The shortest flight from ``plan.start_m`` to within ``goal_radius_m`` [m] of the source.

    Any-angle through free space (Theta*, see the module docstring for the approximation).
    Cached per (plan, goal radius).
    """
    return _shortest_flight(plan, check_nonnegative("goal_radius_m", goal_radius_m, "m"))


@functools.lru_cache(maxsize=64)
def _shortest_flight(plan: FloorPlan, goal_radius_m: float) -> OraclePath:
    sx, sy = plan.start_m
    tx, ty = plan.source_m
    length, points = _theta_star(plan.walls, plan.cell_m, sx, sy, tx, ty, goal_radius_m)
    if not math.isfinite(length):  # FloorPlan checks connectivity, so this is a bug
        raise MapError(
            f"floor plan {plan.name!r}: no flight from the start to the source's vicinity; "
            f"check that they are connected through free space"
        )
    points = _shortcut(plan.walls, plan.cell_m, points)
    legs = np.diff(points, axis=0)
    length = float(np.sum(np.hypot(legs[:, 0], legs[:, 1])))
    points.setflags(write=False)
    return OraclePath(length_m=length, waypoints_m=points, goal_radius_m=goal_radius_m)


def _shortcut(walls: np.ndarray, cell_m: float, points: np.ndarray) -> np.ndarray:
    """Greedy string pulling: from each kept waypoint jump to the farthest one in sight."""
    keep = [0]
    i, k = 0, len(points)
    while i < k - 1:
        j = k - 1
        while j > i + 1 and segment_blocked(walls, cell_m, *points[i], *points[j]):
            j -= 1
        keep.append(j)
        i = j
    return np.ascontiguousarray(points[keep])


@numba.njit(cache=True, nogil=True)
def _disc_entry(px: float, py: float, qx: float, qy: float, cx: float, cy: float, r: float):
    """Smallest t ∈ [0, 1] where p + t·(q − p) is at distance r from c (p outside, q inside)."""
    dx = qx - px
    dy = qy - py
    fx = px - cx
    fy = py - cy
    a = dx * dx + dy * dy
    b = 2.0 * (fx * dx + fy * dy)
    c = fx * fx + fy * fy - r * r
    disc = max(b * b - 4.0 * a * c, 0.0)
    t = (-b - math.sqrt(disc)) / (2.0 * a)
    return min(max(t, 0.0), 1.0)


@numba.njit(cache=True, nogil=True)
def _theta_star(
    walls: np.ndarray,
    cell_m: float,
    sx: float,
    sy: float,
    tx: float,
    ty: float,
    r: float,
):
    """Theta* from (sx, sy) into the disc of radius r round (tx, ty); all in metres.

    Returns (length [m], waypoints (k, 2) [m]); length is inf if the disc is unreachable.
    Nodes are the free cells' centres, index iy·nx + ix, and the start, index ny·nx.
    """
    ny, nx = walls.shape
    n_cells = ny * nx
    start = n_cells
    if math.hypot(sx - tx, sy - ty) <= r:
        out = np.empty((1, 2))
        out[0, 0] = sx
        out[0, 1] = sy
        return 0.0, out
    node_x = np.empty(n_cells + 1)
    node_y = np.empty(n_cells + 1)
    for iy in range(ny):
        for ix in range(nx):
            node_x[iy * nx + ix] = (ix + 0.5) * cell_m
            node_y[iy * nx + ix] = (iy + 0.5) * cell_m
    node_x[start] = sx
    node_y[start] = sy
    g = np.full(n_cells + 1, np.inf)
    parent = np.full(n_cells + 1, -1, dtype=np.int64)
    closed = np.zeros(n_cells + 1, dtype=np.bool_)
    tried_direct = np.zeros(n_cells + 1, dtype=np.bool_)
    g[start] = 0.0
    best = np.inf
    best_q = -1
    best_ex = 0.0
    best_ey = 0.0
    heap = [(max(0.0, math.hypot(sx - tx, sy - ty) - r), start)]
    s_ix = min(max(math.floor(sx / cell_m), 0), nx - 1)
    s_iy = min(max(math.floor(sy / cell_m), 0), ny - 1)
    while len(heap) > 0:
        f, n = heapq.heappop(heap)
        if closed[n]:
            continue
        if f >= best:
            break
        closed[n] = True
        p = parent[n]
        # Straight final legs from n and from its parent, aimed at the source.
        for q in (p, n):
            if q < 0 or tried_direct[q]:
                continue
            tried_direct[q] = True
            d = math.hypot(node_x[q] - tx, node_y[q] - ty)
            if g[q] + d - r >= best:
                continue
            ex = tx + (node_x[q] - tx) * (r / d)
            ey = ty + (node_y[q] - ty) * (r / d)
            if not segment_blocked(walls, cell_m, node_x[q], node_y[q], ex, ey):
                best = g[q] + d - r
                best_q = q
                best_ex = ex
                best_ey = ey
        if n == start:
            cx, cy, first = s_ix, s_iy, 0  # the start's own cell is a neighbour too
        else:
            cx, cy, first = n % nx, n // nx, 1
        for k in range(first, 9):
            if k == 0:
                mx, my = cx, cy
            else:
                mx = cx + (-1, 0, 1, -1, 1, -1, 0, 1)[k - 1]
                my = cy + (-1, -1, -1, 0, 0, 1, 1, 1)[k - 1]
            if mx < 0 or mx >= nx or my < 0 or my >= ny or walls[my, mx]:
                continue
            m = my * nx + mx
            if closed[m]:
                continue
            in_disc = math.hypot(node_x[m] - tx, node_y[m] - ty) <= r
            # Theta*: try the parent's line of sight first (path 2), else the grid edge.
            for option in range(2):
                q = p if option == 0 else n
                if q < 0:
                    continue
                if segment_blocked(walls, cell_m, node_x[q], node_y[q], node_x[m], node_y[m]):
                    continue
                leg = math.hypot(node_x[m] - node_x[q], node_y[m] - node_y[q])
                if in_disc:
                    t = _disc_entry(node_x[q], node_y[q], node_x[m], node_y[m], tx, ty, r)
                    cost = g[q] + t * leg
                    if cost < best:
                        best = cost
                        best_q = q
                        best_ex = node_x[q] + t * (node_x[m] - node_x[q])
                        best_ey = node_y[q] + t * (node_y[m] - node_y[q])
                else:
                    cost = g[q] + leg
                    if cost < g[m]:
                        g[m] = cost
                        parent[m] = q
                        h = max(0.0, math.hypot(node_x[m] - tx, node_y[m] - ty) - r)
                        heapq.heappush(heap, (cost + h, m))
                    break  # Theta* takes the parent's line of sight when it exists
    if best_q < 0:
        return np.inf, np.empty((0, 2))
    k = 1
    q = best_q
    while q >= 0:
        k += 1
        q = parent[q]
    out = np.empty((k, 2))
    out[k - 1, 0] = best_ex
    out[k - 1, 1] = best_ey
    q = best_q
    i = k - 2
    while q >= 0:
        out[i, 0] = node_x[q]
        out[i, 1] = node_y[q]
        q = parent[q]
        i -= 1
    return best, out
