"""Built-in floor plans: the paper's office floor, an atrium floor, and a toy for tests.

All are deterministic (no randomness). Their layouts are *assumed*: the paper's FIU EC
3rd floor drawing is not available, so ``office-120x75`` only keeps what the paper states
(120 m × 75 m, aisles only, UAV and source at opposite corners).

``office-rooms-120x75`` is the same floor with real rooms for the radio: the outline, the
aisle network, the start and the source of ``office-120x75`` (the source sits in the ring
aisle's north-east corner, not in a room), but each solid block between the aisles becomes
rooms with thin walls (``office_rooms_floor``).

How walls are counted on the straight line from the source (``rfseek.world.crossings``): a
*wall* is a maximal run of wall cells of one material along the line. So on
``office-120x75``, whose rooms are solid heavy blocks 15–37 m across, a block crossed is ONE
heavy wall however far the line runs inside it (six heavy walls from the source to the
start). That is the paper's world as the multi-wall models see it: few, thick walls and no
partitions; ``office-rooms-120x75`` gives the partitions, corridor walls and glass fronts
that a real office has (22 walls on the same line: see its docstring).

``load_map`` resolves a built-in name or a map file (the file loaders are in
``rfseek.world.io``).
"""

from __future__ import annotations

import difflib
import functools
import itertools
import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from scipy import ndimage

from rfseek.errors import ConfigError, MapError, check_positive

from .floorplan import FloorPlan
from .io import load_image, load_text, parse_text
from .materials import DOOR, FREE_CODE, GLASS, HEAVY, LIGHT

__all__ = [
    "atrium_floor",
    "builtin_map",
    "builtin_names",
    "load_map",
    "office_floor",
    "office_rooms_floor",
    "toy_floor",
]

Rect = tuple[float, float, float, float]  # (x0, y0, x1, y1) [m]


def office_floor(
    *,
    width_m: float = 120.0,
    height_m: float = 75.0,
    cell_m: float = 0.5,
    aisle_m: float = 3.0,
    wall_m: float = 0.5,
    ew_aisles_y_m: Sequence[float] = (25.0, 50.0),
    ns_aisles_x_m: Sequence[float] = (40.0, 80.0),
    ns_spurs_m: Sequence[tuple[float, float, float]] = (
        (20.0, 0.0, 25.0),
        (60.0, 25.0, 50.0),
        (100.0, 50.0, 75.0),
    ),
    name: str = "office-120x75",
) -> FloorPlan:
    """The paper preset's office floor: free space is aisles only. *Assumed layout.*

    - a solid outer wall ``wall_m`` thick (one cell by default) all round;
    - a perimeter ring aisle ``aisle_m`` wide just inside it;
    - full-length east-west aisles centred on ``ew_aisles_y_m`` [m] and full-height
      north-south aisles centred on ``ns_aisles_x_m`` [m], each ``aisle_m`` wide;
    - north-south spurs ``(x, y_from, y_to)`` [m] that join two east-west aisles (the ring
      counts as the aisles at y = 0 and y = ``height_m``) in one band only, so that the
      network is not a plain lattice: T-junctions as well as crossings;
    - everything else (the rooms between aisles) is wall.

    With the defaults: 3 m aisles on a 0.5 m grid, 4 × 4 aisle crossings plus three spurs,
    twelve room blocks and so twelve independent loops. The UAV starts at the south-west
    corner of the ring and the source sits at the north-east corner, each at the cell centre
    nearest the aisles' crossing point on the side away from the outer wall (0.25 m off the
    centre lines, since a 6-cell aisle has its centre line on a cell edge), so that both are
    cell centres and the text export round-trips exactly.
    """
    cell = check_positive("cell_m", cell_m, "m")
    a, w = aisle_m, wall_m
    half = a / 2.0
    rects: list[Rect] = [
        (w, w, width_m - w, w + a),  # south ring
        (w, height_m - w - a, width_m - w, height_m - w),  # north ring
        (w, w, w + a, height_m - w),  # west ring
        (width_m - w - a, w, width_m - w, height_m - w),  # east ring
    ]
    rects += [(w, y - half, width_m - w, y + half) for y in ew_aisles_y_m]
    rects += [(x - half, w, x + half, height_m - w) for x in ns_aisles_x_m]
    for x, y_from, y_to in ns_spurs_m:
        y0 = max(y_from - half, w)
        y1 = min(y_to + half, height_m - w)
        rects.append((x - half, y0, x + half, y1))
    walls = _carve(width_m, height_m, cell, rects)
    corner = w + half
    sx = (math.floor(corner / cell) + 0.5) * cell
    sy = (math.floor(corner / cell) + 0.5) * cell
    return FloorPlan(
        name=name,
        walls=walls,
        cell_m=cell,
        start_m=(sx, sy),
        source_m=(width_m - sx, height_m - sy),
    )


def office_rooms_floor(
    *,
    cell_m: float = 0.5,
    room_width_m: float = 8.0,
    door_m: float = 1.5,
    inner_door_m: float = 1.0,
    glass_rows: Sequence[int] = (1,),
    name: str = "office-rooms-120x75",
) -> FloorPlan:
    """``office-120x75`` with rooms in its blocks: walls the radio crosses. *Assumed layout.*

    The outline, aisles, start and source are ``office_floor()``'s (so the UAV flies the same
    aisles and the oracle the same way); each solid block between the aisles becomes:

    - a corridor wall one cell thick round the block, heavy (``#``: concrete or block-work,
      as corridor and core walls are), except in the blocks of the rows listed in
      ``glass_rows`` (0 = south, 1 = middle, 2 = north), whose north and south faces are glass
      fronts (``=``, with a heavy mullion where a partition meets them);
    - two rows of rooms back to back, split by a light partition (``+``, drywall) along the
      block's middle, each row cut into rooms about ``room_width_m`` wide by light partitions
      (one cell thick);
    - one open door ``door_m`` wide (≥ 1 m; 1.5 m = 3 cells by default) in the middle of each
      room's aisle-facing wall, so the UAV may enter every room, and a closed wooden door
      (``D``, ``inner_door_m`` wide) in each partition between neighbouring rooms of a row.

    Every room is a dead end off its aisle (no way through a block), so the aisle network is
    unchanged. With the defaults: 12 blocks, 76 rooms; from the source to the start the
    straight line crosses 12 heavy, 6 light, 2 glass walls and 2 closed doors (22 walls; 6
    heavy walls on ``office-120x75``).
    """
    base = office_floor(cell_m=cell_m)
    cell = base.cell_m
    ny, nx = base.shape
    materials = base.materials.copy()  # (ny, nx) uint8: every wall heavy
    door = max(2, round(door_m / cell))
    inner = max(1, round(inner_door_m / cell))
    labels, _ = ndimage.label(base.walls)
    blocks = [
        (rows.start, rows.stop, cols.start, cols.stop)
        for rows, cols in ndimage.find_objects(labels)
        if rows.start > 0 and cols.start > 0 and rows.stop < ny and cols.stop < nx
    ]
    row_starts = sorted({b[0] for b in blocks})
    for r0, r1, c0, c1 in sorted(blocks):
        interior_rows, interior_cols = slice(r0 + 1, r1 - 1), slice(c0 + 1, c1 - 1)
        materials[interior_rows, interior_cols] = FREE_CODE
        r_mid = (r0 + r1) // 2
        materials[r_mid, interior_cols] = LIGHT.code
        n_rooms = max(1, round((c1 - c0) * cell / room_width_m))
        edges = [c0 + round(k * (c1 - 1 - c0) / n_rooms) for k in range(n_rooms + 1)]
        if row_starts.index(r0) in glass_rows:
            materials[r0, interior_cols] = GLASS.code
            materials[r1 - 1, interior_cols] = GLASS.code
        for e in edges[1:-1]:
            materials[interior_rows, e] = LIGHT.code
            materials[r0, e] = materials[r1 - 1, e] = HEAVY.code
            for lo, hi in ((r0 + 1, r_mid), (r_mid + 1, r1 - 1)):  # the two rows of rooms
                d0 = (lo + hi) // 2 - inner // 2
                materials[d0 : d0 + inner, e] = DOOR.code
        for a, b in itertools.pairwise(edges):  # a room spans columns a+1..b-1
            d0 = (a + 1 + b) // 2 - door // 2
            materials[r0, d0 : d0 + door] = FREE_CODE  # onto the aisle south of the block
            materials[r1 - 1, d0 : d0 + door] = FREE_CODE  # onto the aisle north of it
    return FloorPlan.from_materials(name, materials, cell, base.start_m, base.source_m)


def atrium_floor(*, cell_m: float = 0.5, name: str = "atrium-80x60") -> FloorPlan:
    """An 80 m × 60 m floor with an open atrium, rooms with doorways and dead ends. *Assumed.*

    A different shape from the office floor, so results are not tuned to one map:

    - a 30 m × 20 m atrium (x 25–55 m, y 20–40 m) with four 1 m pillars, opened to the
      corridors around it by four 4 m gaps in its 2 m thick surround;
    - 3 m corridors: south (y 15–18 m) and north (y 42–45 m) across the floor, west
      (x 20–23 m) and east (x 57–60 m) between them, making a ring round the atrium;
    - a row of 9.5 m rooms (0.5 m walls) south of the south corridor and north of the north
      corridor, each with a 1.5 m doorway onto the corridor;
    - west wing: a 2 m dead-end corridor (y 29–31 m) running west from the west corridor,
      with four rooms off it through 1.5 m doorways;
    - east wing: an L-shaped 2 m dead-end corridor from the east corridor, and an open-plan
      room (x 66–79 m) with desk partitions, entered through two doorways from the stub.

    The UAV starts in the south-west room and the source is in the north-east room.
    """
    cell = check_positive("cell_m", cell_m, "m")
    width_m, height_m = 80.0, 60.0
    rects: list[Rect] = [
        (25.0, 20.0, 55.0, 40.0),  # atrium
        (3.0, 15.0, 77.0, 18.0),  # south corridor
        (3.0, 42.0, 77.0, 45.0),  # north corridor
        (20.0, 15.0, 23.0, 45.0),  # west corridor
        (57.0, 15.0, 60.0, 45.0),  # east corridor
        (38.0, 18.0, 42.0, 20.0),  # atrium openings: south, north, west, east
        (38.0, 40.0, 42.0, 42.0),
        (23.0, 28.0, 25.0, 32.0),
        (55.0, 28.0, 57.0, 32.0),
        (3.0, 29.0, 20.0, 31.0),  # west wing dead-end corridor
        (60.0, 24.0, 64.0, 26.0),  # east wing L-shaped dead end: east, then north
        (62.0, 24.0, 64.0, 38.0),
        (66.0, 18.5, 79.0, 41.5),  # open-plan room
        (64.0, 27.0, 66.0, 28.5),  # its doorways from the stub
        (64.0, 34.0, 66.0, 35.5),
    ]
    for k in range(8):  # rooms south of the south corridor and north of the north one
        x0 = 1.0 + 10.0 * k
        x1 = min(x0 + 9.5, width_m - 1.0)
        rects.append((x0, 1.0, x1, 14.5))
        rects.append((x0 + 4.0, 14.5, x0 + 5.5, 15.0))  # doorway
        rects.append((x0, 45.5, x1, height_m - 1.0))
        rects.append((x0 + 4.0, 45.0, x0 + 5.5, 45.5))
    for x0 in (1.0, 10.5):  # west wing rooms, 9 m wide, two each side of its corridor
        rects.append((x0, 18.5, x0 + 9.0, 28.5))
        rects.append((x0 + 4.0, 28.5, x0 + 5.5, 29.0))
        rects.append((x0, 31.5, x0 + 9.0, 41.5))
        rects.append((x0 + 4.0, 31.0, x0 + 5.5, 31.5))
    walls = _carve(width_m, height_m, cell, rects)
    blocks: list[Rect] = [
        (32.0, 26.0, 33.0, 27.0),  # atrium pillars
        (47.0, 26.0, 48.0, 27.0),
        (32.0, 33.0, 33.0, 34.0),
        (47.0, 33.0, 48.0, 34.0),
    ]
    blocks += [(69.0, y, 77.0, y + 0.5) for y in (23.0, 29.0, 35.0)]  # desk partitions
    for x0, y0, x1, y1 in blocks:
        walls[_rows(y0, y1, cell), _cols(x0, x1, cell)] = True
    return FloorPlan(
        name=name,
        walls=walls,
        cell_m=cell,
        start_m=_snap((5.0, 7.5), cell),
        source_m=_snap((75.0, 52.5), cell),
    )


TOY_GRID = """\
; name: toy
; cell_m: 0.5
; 20 m x 12 m: a loop round a 13 m x 5 m block, a dead end into it from the north.
########################################
#......................................#
#......................................#
#..................................T...#
#......................................#
#......................................#
#......................................#
#......###########....###########......#
#......###########....###########......#
#......###########....###########......#
#......###########....###########......#
#......###########....###########......#
#......###########....###########......#
#......###########....###########......#
#......##########################......#
#......##########################......#
#......##########################......#
#......................................#
#......................................#
#......................................#
#..S...................................#
#......................................#
#......................................#
########################################
"""


def toy_floor() -> FloorPlan:
    """A 20 m × 12 m floor for tests: a loop of 3 m corridors and a 2 m dead end (0.5 m cells).

    Start (1.75, 1.75) m, source (17.75, 10.25) m; the block between them spans
    x 3.5–16.5 m, y 3.5–8.5 m, so the shortest way round is by its north-west corner.
    """
    return parse_text(TOY_GRID, source="rfseek.world.maps.TOY_GRID")


_BUILTINS: dict[str, Callable[[], FloorPlan]] = {
    "office-120x75": office_floor,
    "atrium-80x60": atrium_floor,
    "toy": toy_floor,
    "office-rooms-120x75": office_rooms_floor,
}


def builtin_names() -> tuple[str, ...]:
    """Names of the built-in floor plans, the paper preset first."""
    return tuple(_BUILTINS)


@functools.cache
def builtin_map(name: str) -> FloorPlan:
    """The built-in floor plan ``name``; ConfigError naming the built-ins if there is none."""
    try:
        make = _BUILTINS[name]
    except KeyError:
        close = difflib.get_close_matches(str(name), _BUILTINS, n=1, cutoff=0.4)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(
            f"unknown map {name!r}{hint} Built-in maps: {', '.join(_BUILTINS)}; or give a "
            f"path to a .txt grid or an image"
        ) from None
    return make()


def load_map(
    name_or_path: str | os.PathLike[str],
    cell_m: float | None = None,
    *,
    start_m: tuple[float, float] | None = None,
    source_m: tuple[float, float] | None = None,
) -> FloorPlan:
    """A built-in map by name, a text grid (``.txt``) or an image file.

    ``cell_m`` [m]: for a text grid it overrides the ``; cell_m:`` header; for an image it is
    the metres per pixel (required), and ``start_m``/``source_m`` (x, y) [m] are required.
    Built-in maps and text grids take ``source_m`` (moves their source; it must lie in a free
    cell connected to the start), not ``start_m``; built-in maps no ``cell_m``.
    """
    text = os.fspath(name_or_path)
    if isinstance(name_or_path, str) and text in builtin_names():
        if cell_m is not None or start_m is not None:
            raise ConfigError(
                f"built-in map {text!r} has its own cell size and start; drop cell_m/start, "
                f"or export it (rfseek map export) and edit the file"
            )
        return _with_source(builtin_map(text), source_m)
    path = Path(text)
    if path.suffix.lower() == ".txt":
        if start_m is not None:
            raise ConfigError(
                f"{path}: a text grid marks its start and source with 'S' and 'T'; drop "
                f"start (the source may be moved, with source_m)"
            )
        return _with_source(load_text(path, cell_m), source_m)
    if path.is_file():
        if cell_m is None or start_m is None or source_m is None:
            raise MapError(
                f"{path}: an image map needs the metres per pixel (--cell-m), the start "
                f"(--start X,Y) and the source (--source X,Y) in metres"
            )
        return load_image(path, cell_m, start_m, source_m)
    if path.suffix or os.sep in text or (os.altsep and os.altsep in text):
        raise MapError(f"{path}: no such file; check the path")
    return builtin_map(text)  # raises ConfigError naming the built-ins


def _with_source(plan: FloorPlan, source_m: tuple[float, float] | None) -> FloorPlan:
    """``plan`` with its source moved to ``source_m`` [m] (checked as every plan's source)."""
    if source_m is None:
        return plan
    return FloorPlan.from_materials(plan.name, plan.materials, plan.cell_m, plan.start_m, source_m)


def _carve(width_m: float, height_m: float, cell_m: float, rects: Sequence[Rect]) -> np.ndarray:
    """All-wall grid (ny, nx) with the given rectangles [m] made free (edges on cell lines)."""
    nx = _cells(width_m, cell_m)
    ny = _cells(height_m, cell_m)
    walls = np.ones((ny, nx), dtype=np.bool_)
    for x0, y0, x1, y1 in rects:
        walls[_rows(y0, y1, cell_m), _cols(x0, x1, cell_m)] = False
    return walls


def _cells(length_m: float, cell_m: float) -> int:
    n = length_m / cell_m
    k = round(n)
    if abs(n - k) > 1e-9 * max(1.0, n):
        raise ConfigError(
            f"{length_m:g} m is not a whole number of {cell_m:g} m cells; pick a cell size "
            f"that divides the layout's dimensions"
        )
    return int(k)


def _rows(y0: float, y1: float, cell_m: float) -> slice:
    return slice(_cells(y0, cell_m), _cells(y1, cell_m))


def _cols(x0: float, x1: float, cell_m: float) -> slice:
    return slice(_cells(x0, cell_m), _cells(x1, cell_m))


def _snap(p: tuple[float, float], cell_m: float) -> tuple[float, float]:
    """Centre of the cell containing p [m]."""
    return ((math.floor(p[0] / cell_m) + 0.5) * cell_m, (math.floor(p[1] / cell_m) + 0.5) * cell_m)
