"""Where a team starts and where its sources are and go: starts, drawn sources, source tracks.

Pure records and functions on a floor plan (no radio, no navigator), for the team engine
(``rfseek.engine.team``, docs/model.md §10):

- ``spread_starts``: K starts spread from one entry point (``--starts entry``), deterministic:
  the entry point, then the centres of the free cells nearest to it (by distance, then row,
  then column), each in the entry point's free region.
- ``floor_starts``: K starts spread over the floor's free space (``--starts spread``),
  deterministic per plan: the entry point kept, the others placed by farthest-point sampling
  of the free cells by geodesic distance, then moved by geodesic Lloyd iterations to the
  middle of the free space each one is nearest to.
- ``load_starts``: K starts from a CSV file ``x_m,y_m`` (``--starts FILE``), one row per UAV.
- ``draw_source_cells``: further sources drawn uniformly over the free cell centres of the
  start's region, farther than a radius from every start.
- ``SourceTrack``: a source's position against time, piecewise linear between knots, held
  at the last knot after it (a still source is one knot).
- ``walk_track``: the random-waypoint walk (Johnson & Maltz 1996): a uniformly drawn free
  cell centre as the next waypoint, reached along the shortest any-angle path through free
  space (the oracle's Theta*, so never through a wall or across a corner) at a speed drawn
  uniformly per leg, then the next waypoint, until the time limit.
- ``load_source_path``: a scripted track from a CSV file ``t_s,x_m,y_m``, checked against the
  plan (inside, no knot in or touching a wall, no leg through a wall, times rising).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from rfseek.errors import ConfigError, MapError

from .distance import geodesic_field
from .floorplan import FloorPlan, free_components
from .geometry import point_free, segment_blocked
from .oracle import shortest_flight

__all__ = [
    "SourceTrack",
    "draw_source_cells",
    "floor_starts",
    "free_region_cells",
    "load_source_path",
    "load_starts",
    "spread_starts",
    "walk_track",
]

LLOYD_ROUNDS = 30  # most geodesic Lloyd rounds of ``floor_starts`` (they stop once none moves)


def _cell(plan: FloorPlan, p: tuple[float, float]) -> tuple[int, int]:
    return (math.floor(p[1] / plan.cell_m), math.floor(p[0] / plan.cell_m))


def free_region_cells(plan: FloorPlan) -> npt.NDArray[np.int64]:
    """(n, 2) [iy, ix] of the free cells in the start's free region (4-connected), row-major."""
    labels = free_components(plan.walls)
    region = labels == labels[_cell(plan, plan.start_m)]
    return np.argwhere(region & ~plan.walls)


def _centre(plan: FloorPlan, iy: int, ix: int) -> tuple[float, float]:
    return ((ix + 0.5) * plan.cell_m, (iy + 0.5) * plan.cell_m)


def spread_starts(
    plan: FloorPlan, n_uavs: int, given_m: tuple[tuple[float, float], ...] = ()
) -> tuple[tuple[float, float], ...]:
    """K starts: the ``given_m`` ones (checked), then free cell centres nearest the entry point.

    The entry point is the first given start, or the plan's start. A spread start never shares
    a floor cell with another start. Raises ``ConfigError`` for more starts than UAVs and
    ``MapError`` for a start outside the map, in or touching a wall, or cut off from the rest.
    """
    if n_uavs < 1:
        raise ConfigError(f"the team needs at least one UAV (--uavs >= 1), got {n_uavs}")
    if len(given_m) > n_uavs:
        raise ConfigError(
            f"{len(given_m)} starts given for {n_uavs} UAVs: give at most one start per UAV "
            f"(or raise --uavs)"
        )
    starts = [check_free_point(plan, "start", p) for p in given_m]
    entry = starts[0] if starts else plan.start_m
    if not starts:
        starts.append(entry)
    taken = {_cell(plan, p) for p in starts}
    if len(starts) < n_uavs:
        cells = free_region_cells(replace(plan, start_m=entry))
        centres = (cells[:, ::-1] + 0.5) * plan.cell_m  # (n, 2) [x, y]
        d = np.hypot(centres[:, 0] - entry[0], centres[:, 1] - entry[1])
        order = np.lexsort((cells[:, 1], cells[:, 0], d))
        for i in order:
            if len(starts) == n_uavs:
                break
            cell = (int(cells[i, 0]), int(cells[i, 1]))
            if cell not in taken:
                taken.add(cell)
                starts.append(_centre(plan, *cell))
        if len(starts) < n_uavs:
            raise ConfigError(
                f"only {len(starts)} free cells around the entry point {entry} m for "
                f"{n_uavs} UAVs: use fewer UAVs"
            )
    return tuple(starts)


def floor_starts(
    plan: FloorPlan, n_uavs: int, given_m: tuple[tuple[float, float], ...] = ()
) -> tuple[tuple[float, float], ...]:
    """K starts spread over the floor's free space (``--starts spread``, docs/model.md §10.1).

    The given starts (checked; default the plan's start, the entry point) stay where they are;
    the others are free cell centres of the entry point's region, chosen in two steps, both on
    the free-cell graph's geodesic distance (``world.distance``: the distance a UAV flies):

    1. farthest-point sampling: each next start the free cell farthest from every start so far
       (the first such cell in row-major order on a tie);
    2. Lloyd rounds: every free cell goes to its nearest start (the lowest index on a tie), and
       each placed start moves to the free cell of its own share nearest (straight-line) to
       the share's centroid; until no start moves, at most ``LLOYD_ROUNDS`` rounds.

    Step 1 alone puts starts in the far corners; step 2 centres each in the free space it
    covers, which shortens the flight from the nearest start to a victim anywhere on the floor.
    Deterministic: the same plan gives the same starts (in every mission, on every machine).
    Raises as ``spread_starts``.
    """
    spread_starts(plan, n_uavs, given_m)  # the same checks: K >= 1, no more starts than UAVs
    fixed = [check_free_point(plan, "start", p) for p in given_m] or [plan.start_m]
    entry = fixed[0]
    cells = free_region_cells(replace(plan, start_m=entry))  # (n, 2) [iy, ix]
    nx = plan.walls.shape[1]
    flat = cells[:, 0] * nx + cells[:, 1]
    centres = (cells[:, ::-1] + 0.5) * plan.cell_m  # (n, 2) [x, y] [m]
    taken = {_cell(plan, p) for p in fixed}
    free_cells = n_uavs - len(fixed)
    if free_cells > len(cells) - len(taken):
        raise ConfigError(
            f"only {len(cells)} free cells on {plan.name!r} for {n_uavs} UAVs: use fewer UAVs"
        )

    def field(cell: tuple[int, int]) -> npt.NDArray[np.float64]:
        return geodesic_field(plan, cell[0] * nx + cell[1])[flat]  # (n,) [m]

    fixed_cells = [_cell(plan, p) for p in fixed]
    nearest = np.min([field(c) for c in fixed_cells], axis=0)
    placed: list[tuple[int, int]] = []
    for _ in range(free_cells):
        i = int(np.argmax(nearest))
        placed.append((int(cells[i, 0]), int(cells[i, 1])))
        nearest = np.minimum(nearest, field(placed[-1]))
    for _ in range(LLOYD_ROUNDS if placed else 0):
        share = np.argmin([field(c) for c in fixed_cells + placed], axis=0)  # (n,)
        moved = []
        for k in range(len(placed)):
            mine = np.flatnonzero(share == len(fixed_cells) + k)
            d2 = ((centres[mine] - centres[mine].mean(axis=0)) ** 2).sum(axis=1)
            best = mine[int(np.argmin(d2))]
            moved.append((int(cells[best, 0]), int(cells[best, 1])))
        if moved == placed:
            break
        placed = moved
    return (*fixed, *(_centre(plan, *c) for c in placed))


def load_starts(path: Path, plan: FloorPlan, n_uavs: int) -> tuple[tuple[float, float], ...]:
    """K starts from a CSV file with the header ``x_m,y_m``, one row per UAV (``--starts FILE``).

    Every start inside the plan, clear of walls and in the plan's start region; exactly K rows.
    Raises ``ConfigError`` or ``MapError`` naming the file, the row and the fix.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(
            f"--starts {path}: cannot read it ({exc.strerror}); give entry, spread or a CSV "
            "file x_m,y_m"
        ) from None
    rows = list(csv.reader(line for line in text.splitlines() if line.strip()))
    if not rows or [c.strip() for c in rows[0]] != ["x_m", "y_m"]:
        raise ConfigError(
            f"--starts {path}: the first line must be the header 'x_m,y_m' (a UAV's start [m] "
            "per row)"
        )
    starts: list[tuple[float, float]] = []
    for k, row in enumerate(rows[1:], start=2):
        try:
            if len(row) != 2:
                raise ValueError
            x, y = (float(c) for c in row)
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError
        except ValueError:
            raise ConfigError(
                f"--starts {path}, line {k}: expected two finite numbers x_m,y_m, got "
                f"{','.join(row)!r}"
            ) from None
        check_free_point(plan, f"--starts {path}, line {k}: the start", (x, y))
        starts.append((x, y))
    if len(starts) != n_uavs:
        raise ConfigError(
            f"--starts {path}: {len(starts)} starts for --uavs {n_uavs}: give exactly one row "
            "x_m,y_m per UAV"
        )
    return tuple(starts)


def check_free_point(plan: FloorPlan, label: str, p: tuple[float, float]) -> tuple[float, float]:
    """``p`` as floats if it lies inside the plan, touches no wall and is in the start's region."""
    x, y = float(p[0]), float(p[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(f"{label} must be finite (x, y) [m], got {p!r}")
    if not (0.0 < x < plan.width_m and 0.0 < y < plan.height_m):
        raise MapError(
            f"{label} ({x:g}, {y:g}) m is not strictly inside the map (0, {plan.width_m:g}) × "
            f"(0, {plan.height_m:g}) m: move it inside"
        )
    if not point_free(plan.walls, plan.cell_m, x, y):
        raise MapError(
            f"{label} ({x:g}, {y:g}) m is in or touching a wall cell on {plan.name!r}: move it "
            "into a free cell, clear of wall edges (a free cell's centre always works)"
        )
    labels = free_components(plan.walls)
    if labels[_cell(plan, (x, y))] != labels[_cell(plan, plan.start_m)]:
        raise MapError(
            f"{label} ({x:g}, {y:g}) m is not connected to the start through free space on "
            f"{plan.name!r}: move it into the start's region"
        )
    return (x, y)


def draw_source_cells(
    plan: FloorPlan,
    n: int,
    starts_m: tuple[tuple[float, float], ...],
    clear_m: float,
    rng: np.random.Generator,
) -> tuple[tuple[float, float], ...]:
    """``n`` source positions drawn uniformly (with replacement) over the free cell centres of
    the start's region that lie farther than ``clear_m`` [m] from every start."""
    if n == 0:
        return ()
    cells = free_region_cells(plan)
    centres = (cells[:, ::-1] + 0.5) * plan.cell_m
    far = np.ones(len(cells), dtype=np.bool_)
    for sx, sy in starts_m:
        far &= np.hypot(centres[:, 0] - sx, centres[:, 1] - sy) > clear_m
    pool = centres[far]
    if len(pool) == 0:
        raise ConfigError(
            f"no free cell of {plan.name!r} lies farther than {clear_m:g} m from every start: "
            "a drawn source would be found at once; use a larger map or a smaller radius"
        )
    picks = rng.integers(0, len(pool), size=n)
    return tuple((float(pool[i, 0]), float(pool[i, 1])) for i in picks)


@dataclass(frozen=True, eq=False)
class SourceTrack:
    """A source's position against time: knots (t, x, y), linear between, held after the last.

    Attributes:
        t_s: (n,) knot times [s], rising, t_s[0] = 0.
        x_m, y_m: (n,) knot positions [m].
    """

    t_s: npt.NDArray[np.float64]
    x_m: npt.NDArray[np.float64]
    y_m: npt.NDArray[np.float64]

    def __post_init__(self) -> None:
        for name in ("t_s", "x_m", "y_m"):
            a = np.array(getattr(self, name), dtype=np.float64)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if not (self.t_s.ndim == 1 and self.t_s.shape == self.x_m.shape == self.y_m.shape):
            raise ConfigError("a source track needs equally long 1-D t_s, x_m, y_m")
        if len(self.t_s) < 1 or self.t_s[0] != 0.0 or np.any(np.diff(self.t_s) <= 0.0):
            raise ConfigError("a source track's times must start at 0 s and rise strictly")

    @classmethod
    def still(cls, p: tuple[float, float]) -> SourceTrack:
        """A source that does not move."""
        return cls(np.zeros(1), np.array([p[0]]), np.array([p[1]]))

    @property
    def moving(self) -> bool:
        """True if the track has more than one knot."""
        return len(self.t_s) > 1

    def at(self, t_s: float) -> tuple[float, float]:
        """Position (x, y) [m] at time ``t_s`` [s]."""
        if not self.moving:
            return (float(self.x_m[0]), float(self.y_m[0]))
        return (
            float(np.interp(t_s, self.t_s, self.x_m)),
            float(np.interp(t_s, self.t_s, self.y_m)),
        )

    @property
    def max_speed_mps(self) -> float:
        """The fastest leg's speed [m/s] (0 for a still source)."""
        if not self.moving:
            return 0.0
        return float(np.max(np.hypot(np.diff(self.x_m), np.diff(self.y_m)) / np.diff(self.t_s)))


def walk_track(
    plan: FloorPlan,
    start_m: tuple[float, float],
    speed_range_mps: tuple[float, float],
    t_end_s: float,
    rng: np.random.Generator,
) -> SourceTrack:
    """A random-waypoint walk from ``start_m`` until ``t_end_s`` [s] (see the module doc)."""
    lo, hi = speed_range_mps
    if not (lo > 0.0 and hi >= lo and math.isfinite(hi)):
        raise ConfigError(
            f"walking speed range must satisfy 0 < low <= high [m/s], got ({lo:g}, {hi:g})"
        )
    cells = free_region_cells(replace(plan, start_m=start_m))
    t, here = 0.0, (float(start_m[0]), float(start_m[1]))
    ts, xs, ys = [0.0], [here[0]], [here[1]]
    while t < t_end_s:
        iy, ix = cells[int(rng.integers(0, len(cells)))]
        goal = _centre(plan, int(iy), int(ix))
        speed = float(rng.uniform(lo, hi))
        if math.dist(goal, here) < 1e-9:
            continue
        leg_plan = replace(plan, start_m=here, source_m=goal)
        path = shortest_flight(leg_plan, goal_radius_m=0.0).waypoints_m
        for px, py in path[1:]:
            d = math.hypot(px - xs[-1], py - ys[-1])
            if d < 1e-9:
                continue
            t += d / speed
            ts.append(t)
            xs.append(float(px))
            ys.append(float(py))
        here = (xs[-1], ys[-1])
    return SourceTrack(np.array(ts), np.array(xs), np.array(ys))


def load_source_path(path: Path, plan: FloorPlan) -> SourceTrack:
    """A scripted source track from a CSV file with the header ``t_s,x_m,y_m``.

    Times in seconds from 0, rising; every knot inside the plan and clear of walls, every leg
    free of walls (the touching rule of ``world.geometry``); the first knot in the start's
    region. Raises ``ConfigError`` naming the file, the row and the fix.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"--source-path {path}: cannot read it ({exc.strerror})") from None
    rows = list(csv.reader(line for line in text.splitlines() if line.strip()))
    if not rows or [c.strip() for c in rows[0]] != ["t_s", "x_m", "y_m"]:
        raise ConfigError(
            f"--source-path {path}: the first line must be the header 't_s,x_m,y_m' "
            "(time [s], position [m])"
        )
    data: list[tuple[float, float, float]] = []
    for k, row in enumerate(rows[1:], start=2):
        try:
            if len(row) != 3:
                raise ValueError
            t, x, y = (float(c) for c in row)
            if not all(math.isfinite(v) for v in (t, x, y)):
                raise ValueError
        except ValueError:
            raise ConfigError(
                f"--source-path {path}, line {k}: expected three finite numbers t_s,x_m,y_m, "
                f"got {','.join(row)!r}"
            ) from None
        data.append((t, x, y))
    if not data:
        raise ConfigError(f"--source-path {path}: no rows after the header; give at least one")
    ts = np.array([d[0] for d in data])
    if ts[0] != 0.0 or np.any(np.diff(ts) <= 0.0):
        raise ConfigError(
            f"--source-path {path}: t_s must start at 0 and rise strictly from row to row"
        )
    for k, (_, x, y) in enumerate(data, start=2):
        try:
            check_free_point(plan, f"--source-path {path}, line {k}: the point", (x, y))
        except MapError as exc:
            raise ConfigError(str(exc)) from None
    for k in range(1, len(data)):
        (_, x0, y0), (_, x1, y1) = data[k - 1], data[k]
        if segment_blocked(plan.walls, plan.cell_m, x0, y0, x1, y1):
            raise ConfigError(
                f"--source-path {path}, lines {k + 1}–{k + 2}: the leg from ({x0:g}, {y0:g}) "
                f"to ({x1:g}, {y1:g}) m crosses or touches a wall; add a knot to walk round it"
            )
    return SourceTrack(ts, np.array([d[1] for d in data]), np.array([d[2] for d in data]))
