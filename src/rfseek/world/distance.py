"""Shortest distances through a floor plan's free cells, and where each heading leads.

Planners (the Bayesian localizer, the gradient climber) need what the oracle does not give:
the distance from every free cell to a goal through free space, and which of the eight
headings the obstacle rule would let the UAV fly as chosen. The free-cell graph is
8-connected with no corner cutting (a diagonal step needs both side cells free), so its
distances are an upper bound on the any-angle flight (at most ≈ 8 % longer).
"""

from __future__ import annotations

import collections
import functools
import math
import threading
from typing import Protocol

import numba
import numpy as np
import numpy.typing as npt
from scipy import sparse

from .geometry import HEADING_UX, HEADING_UY, N_HEADINGS, free_distance, segment_blocked

__all__ = [
    "GEODESIC_CACHE_BYTES",
    "GRID_STEPS",
    "MIN_STEP_M",
    "WallsGrid",
    "cached_field",
    "dijkstra_scratch",
    "feasible_moves",
    "field_at",
    "free_cell_graph",
    "free_cells",
    "geodesic_field",
    "grid_dijkstra",
    "grid_dijkstra_into",
    "heading_flight",
    "heading_moves",
    "store_field",
]

MIN_STEP_M = 1e-6  # [m] a stop-rule move shorter than this counts as not moving


class WallsGrid(Protocol):
    """Anything hashable with a wall grid and a cell size: a ``FloorPlan``, or the
    ``WallGrid`` a navigator sees (``rfseek.agents.view``, without start or source)."""

    @property
    def walls(self) -> npt.NDArray[np.bool_]: ...

    @property
    def cell_m(self) -> float: ...

    def __hash__(self) -> int: ...


@functools.lru_cache(maxsize=16)
def free_cell_graph(plan: WallsGrid) -> sparse.csr_array:
    """(ny·nx, ny·nx) 8-connected graph of free cells, edge weights [m] (cached per plan)."""
    return _free_graph(np.asarray(plan.walls), plan.cell_m)


def _free_graph(walls: npt.NDArray[np.bool_], cell_m: float) -> sparse.csr_array:
    """8-connected graph of free cells; a diagonal edge needs both side cells free [m]."""
    ny, nx = walls.shape
    free = ~walls
    idx = np.arange(ny * nx).reshape(ny, nx)
    rows: list[npt.NDArray[np.int64]] = []
    cols: list[npt.NDArray[np.int64]] = []
    weights: list[npt.NDArray[np.float64]] = []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        ys = slice(0, ny - dy)
        xs = slice(max(0, -dx), nx - max(0, dx))
        ys2 = slice(dy, ny)
        xs2 = slice(max(0, dx), nx + min(0, dx))
        ok = free[ys, xs] & free[ys2, xs2]
        if dx != 0 and dy != 0:  # no corner cutting: both orthogonal neighbours free
            ok &= free[ys, xs2] & free[ys2, xs]
        a = idx[ys, xs][ok]
        b = idx[ys2, xs2][ok]
        w = np.full(a.shape[0], cell_m * math.hypot(dx, dy))
        rows += [a, b]
        cols += [b, a]
        weights += [w, w]
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    return sparse.csr_array((np.concatenate(weights), (r, c)), shape=(ny * nx, ny * nx))


GEODESIC_CACHE_BYTES = 256 * 2**20  # the geodesic fields one process keeps [bytes]


class _FieldCache:
    """A least-recently-used cache of read-only arrays bounded by their bytes (thread-safe):
    a count bound alone grows with the floor (4096 fields of the 240 × 150 office cells are
    1.2 GB). An array larger than the whole bound is returned, not kept."""

    def __init__(self, max_bytes: int) -> None:
        self.max_bytes = max_bytes
        self.nbytes = 0
        self._items: collections.OrderedDict[object, npt.NDArray[np.float64]] = (
            collections.OrderedDict()
        )
        self._lock = threading.Lock()

    def get(self, key: object) -> npt.NDArray[np.float64] | None:
        with self._lock:
            value = self._items.get(key)
            if value is not None:
                self._items.move_to_end(key)
            return value

    def put(self, key: object, value: npt.NDArray[np.float64]) -> None:
        with self._lock:
            if key in self._items or value.nbytes > self.max_bytes:
                return
            self._items[key] = value
            self.nbytes += value.nbytes
            while self.nbytes > self.max_bytes:
                _, old = self._items.popitem(last=False)
                self.nbytes -= old.nbytes

    def __len__(self) -> int:
        return len(self._items)


_GEODESIC_FIELDS = _FieldCache(GEODESIC_CACHE_BYTES)


def geodesic_field(plan: WallsGrid, target_cell: int) -> npt.NDArray[np.float64]:
    """(ny·nx,) shortest distance [m] through free cells to flat cell ``target_cell``
    (``free_cell_graph``'s distances, bit for bit: ``grid_dijkstra``).

    Cached, least recently used first out, at most ``GEODESIC_CACHE_BYTES`` per process.
    """
    dist = cached_field(plan, target_cell)
    if dist is None:
        edges, edge_m = free_cells(plan)
        dist = np.empty(edges.shape[0])
        grid_dijkstra(edges, plan.walls.shape[1], edge_m, int(target_cell), dist)
        dist = store_field(plan, target_cell, dist)
    return dist


def cached_field(plan: WallsGrid, target_cell: int) -> npt.NDArray[np.float64] | None:
    """The cached ``geodesic_field`` of ``plan`` to ``target_cell``, or None."""
    return _GEODESIC_FIELDS.get((plan, int(target_cell)))


def store_field(
    plan: WallsGrid, target_cell: int, dist: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Make ``dist`` read-only and cache it as ``plan``'s field to ``target_cell``."""
    dist.setflags(write=False)
    _GEODESIC_FIELDS.put((plan, int(target_cell)), dist)
    return dist


@functools.lru_cache(maxsize=16)
def free_cells(plan: WallsGrid) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float64]]:
    """``free_cell_graph`` for ``grid_dijkstra``: (ny·nx,) per cell the bits of its edges
    (bit k: to the neighbour ``GRID_STEPS[k]``) and the (2,) [orthogonal, diagonal] edge
    lengths [m] (the same products as the graph's)."""
    walls = np.asarray(plan.walls, dtype=np.bool_)
    ny, nx = walls.shape
    free = np.pad(~walls, 1, constant_values=False)  # a wall border: no edge leaves the grid
    grid = np.zeros((ny, nx), dtype=np.uint8)
    for k, (dy, dx) in enumerate(GRID_STEPS):
        ok = free[1:-1, 1:-1] & free[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx]
        if dx != 0 and dy != 0:  # no corner cutting: both orthogonal neighbours free
            ok &= free[1 + dy : 1 + dy + ny, 1:-1] & free[1:-1, 1 + dx : 1 + dx + nx]
        grid |= ok.astype(np.uint8) << k
    edges = grid.reshape(-1)
    edges.setflags(write=False)
    cell_m = plan.cell_m
    edge_m = np.array([cell_m * math.hypot(0, 1), cell_m * math.hypot(1, 1)])
    edge_m.setflags(write=False)
    return edges, edge_m


GRID_STEPS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))  # (dy, dx)
_STEP_DY = np.array([dy for dy, _ in GRID_STEPS])
_STEP_DX = np.array([dx for _, dx in GRID_STEPS])


@numba.njit(cache=True, nogil=True)
def dijkstra_scratch(n_cells: int, edge_m: npt.NDArray[np.float64]) -> npt.NDArray[np.int32]:
    """Scratch for ``grid_dijkstra_into`` on a grid of ``n_cells`` (reusable across calls):
    per cell its bucket, previous and next cell; then the bucket heads."""
    return np.empty(3 * n_cells + _n_buckets(n_cells, edge_m), dtype=np.int32)


@numba.njit(cache=True, nogil=True)
def _n_buckets(n_cells: int, edge_m: npt.NDArray[np.float64]) -> int:
    """Buckets of width min(edge_m) up to the longest possible path, n·max(edge_m), and
    a margin for rounding (a larger bucket index is clamped to the last)."""
    return int((n_cells + 1) * (max(edge_m[0], edge_m[1]) / min(edge_m[0], edge_m[1]))) + 8


@numba.njit(cache=True, nogil=True)
def grid_dijkstra(
    edges: npt.NDArray[np.uint8],
    nx: int,
    edge_m: npt.NDArray[np.float64],
    target: int,
    dist: npt.NDArray[np.float64],
) -> None:
    """``grid_dijkstra_into`` with scratch of its own."""
    grid_dijkstra_into(edges, nx, edge_m, target, dist, dijkstra_scratch(edges.shape[0], edge_m))


@numba.njit(cache=True, nogil=True)
def grid_dijkstra_into(
    edges: npt.NDArray[np.uint8],
    nx: int,
    edge_m: npt.NDArray[np.float64],
    target: int,
    dist: npt.NDArray[np.float64],
    scratch: npt.NDArray[np.int32],
) -> None:
    """Shortest distances [m] to flat cell ``target`` on the 8-connected free-cell grid
    (``free_cells``: each cell's edge bits; row length ``nx``) into ``dist`` (ny·nx,); +inf
    where unreachable; ``scratch`` from ``dijkstra_scratch``. The very values of SciPy's
    ``csgraph.dijkstra`` on ``free_cell_graph``: dist[v] = min over neighbours u of
    dist[u] + w(u, v), each sum rounded once, is a fixed point with a single solution for
    positive edge lengths (take the smallest cell where two solutions differ: its
    predecessor in the smaller one is smaller still, so both agree there, and then at the
    cell too), so any algorithm that stops only at that fixed point gives its bits, in any
    order of relaxations and ties (``tests/world/test_distance.py`` checks every cell).

    Here Dial's bucket queue: buckets of the shortest edge's width, scanned in order; a
    cell is queued in the bucket of its tentative distance (at least the one being
    scanned), moved when its distance falls, and queued again if it falls after it was
    scanned (rounding at a bucket's edge), so the loop ends only where no edge can lower
    any distance: the fixed point. No heap: each step is a few list links."""
    n = edges.shape[0]
    n_buckets = scratch.shape[0] - 3 * n
    bucket = scratch[:n]  # a cell's bucket; −1 not queued
    prev = scratch[n : 2 * n]  # the cell before it in its bucket's list (−1: the head)
    nxt = scratch[2 * n : 3 * n]
    head = scratch[3 * n :]
    for i in range(n):
        dist[i] = np.inf
        bucket[i] = -1
    offset = np.empty(8, dtype=np.int64)
    length = np.empty(8)
    for k in range(8):
        offset[k] = _STEP_DY[k] * nx + _STEP_DX[k]
        length[k] = edge_m[1] if _STEP_DY[k] != 0 and _STEP_DX[k] != 0 else edge_m[0]
    per_m = 1.0 / min(edge_m[0], edge_m[1])  # [1/m] buckets per metre
    dist[target] = 0.0
    head[0] = target
    bucket[target], prev[target], nxt[target] = 0, -1, -1
    top = 0  # the last bucket in use (those up to it are reset as they are reached)
    cur = 0
    while cur <= top:
        u = head[cur]
        if u < 0:
            cur += 1
            continue
        head[cur] = nxt[u]  # u off the front of its bucket
        if nxt[u] >= 0:
            prev[nxt[u]] = -1
        bucket[u] = -1
        du = dist[u]
        bits = edges[u]
        for k in range(8):
            if not (bits >> k) & 1:
                continue
            v = u + offset[k]
            alt = du + length[k]
            if alt < dist[v]:
                dist[v] = alt
                b = bucket[v]
                if b >= 0:  # out of its old bucket
                    if prev[v] >= 0:
                        nxt[prev[v]] = nxt[v]
                    else:
                        head[b] = nxt[v]
                    if nxt[v] >= 0:
                        prev[nxt[v]] = prev[v]
                b = min(max(int(alt * per_m), cur), n_buckets - 1)
                while top < b:  # buckets first used now start empty
                    top += 1
                    head[top] = -1
                first = head[b]
                nxt[v], prev[v], bucket[v] = first, -1, b
                if first >= 0:
                    prev[first] = v
                head[b] = v


_NEIGHBOURS = np.array([(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1)])  # (9, 2)


def field_at(
    field: npt.NDArray[np.float64],
    shape: tuple[int, int],
    cell_m: float,
    x_m: npt.NDArray[np.float64],
    y_m: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]:
    """A cell-centre distance field [m] read at points (x_m, y_m) [m], continuous in the point.

    min over the point's cell and its eight neighbours j of field[j] + |p − centre_j|: the
    point's distance through the nearest cell centres, so that moves shorter than a cell
    still change it.
    """
    ny, nx = shape
    ix = np.floor(np.asarray(x_m) / cell_m).astype(np.int64)
    iy = np.floor(np.asarray(y_m) / cell_m).astype(np.int64)
    jy = iy[:, None] + _NEIGHBOURS[None, :, 0]  # (k, 9)
    jx = ix[:, None] + _NEIGHBOURS[None, :, 1]
    inside = (jy >= 0) & (jy < ny) & (jx >= 0) & (jx < nx)
    flat = np.where(inside, jy * nx + jx, 0)
    base = np.where(inside, field[flat], np.inf)
    gap = np.hypot((jx + 0.5) * cell_m - x_m[:, None], (jy + 0.5) * cell_m - y_m[:, None])
    return np.asarray((base + gap).min(axis=1))


@numba.njit(cache=True, nogil=True)
def heading_flight(
    walls: npt.NDArray[np.bool_],
    cell_m: float,
    x_m: float,
    y_m: float,
    step_m: float,
    stop_rule: bool,
    stop_margin_m: float,
    a: int,
) -> tuple[bool, float]:
    """(feasible, metres flown) of heading ``a`` from (x_m, y_m) if flown as chosen: under
    ``redraw`` feasible iff the whole leg of ``step_m`` is free; under ``stop`` iff the UAV
    would move at least ``MIN_STEP_M`` before stopping ``stop_margin_m`` short of a wall."""
    ux, uy = HEADING_UX[a], HEADING_UY[a]
    if stop_rule:
        reach = free_distance(walls, cell_m, x_m, y_m, ux, uy, step_m + stop_margin_m)
        flown = max(0.0, min(step_m, reach - stop_margin_m))
        return flown >= MIN_STEP_M, flown
    blocked = segment_blocked(walls, cell_m, x_m, y_m, x_m + step_m * ux, y_m + step_m * uy)
    return not blocked, step_m


@numba.njit(cache=True, nogil=True)
def feasible_moves(
    walls: npt.NDArray[np.bool_],
    cell_m: float,
    x_m: float,
    y_m: float,
    step_m: float,
    stop_rule: bool,
    stop_margin_m: float,
    feasible: npt.NDArray[np.bool_],
    ex: npt.NDArray[np.float64],
    ey: npt.NDArray[np.float64],
) -> None:
    """``heading_moves`` into (8,) outputs: feasible, end x [m], end y [m] (the compiled
    navigator loops' form)."""
    for a in range(N_HEADINGS):
        ok, flown = heading_flight(walls, cell_m, x_m, y_m, step_m, stop_rule, stop_margin_m, a)
        feasible[a] = ok
        ex[a] = x_m + flown * HEADING_UX[a]
        ey[a] = y_m + flown * HEADING_UY[a]


def heading_moves(
    walls: npt.NDArray[np.bool_],
    cell_m: float,
    x_m: float,
    y_m: float,
    step_m: float,
    *,
    stop_rule: bool,
    stop_margin_m: float,
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Where each heading would take the UAV if flown as chosen.

    Returns (feasible (8,), end x (8,) [m], end y (8,) [m]), by ``heading_flight``: under
    the paper's ``redraw`` rule a heading is feasible iff its whole leg of ``step_m`` is free
    (else the kernel would re-draw it); under ``stop`` iff the UAV would move at least
    ``MIN_STEP_M`` before the wall.
    """
    feasible = np.zeros(N_HEADINGS, dtype=np.bool_)
    ex = np.empty(N_HEADINGS)
    ey = np.empty(N_HEADINGS)
    feasible_moves(
        np.asarray(walls, dtype=np.bool_), float(cell_m), float(x_m), float(y_m),
        float(step_m), bool(stop_rule), float(stop_margin_m), feasible, ex, ey,
    )  # fmt: skip
    return feasible, ex, ey
