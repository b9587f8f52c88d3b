"""What a navigator may know of its episode: the view the engine hands it, never the spec.

A Python navigator is built from a ``NavigatorView``, not from the ``EpisodeSpec``: the floor
plan's walls and cell size (a ``WallGrid``, which carries no start or source), its start, the
channel *model* it may assume (path loss, transmit power, fading statistics, sample rate,
averaging), the flight parameters and the obstacle rule. The source position and the oracle
are not in it, so a navigator cannot read them (tests/agents/test_view.py walks every
attribute). The engine builds the view (``EpisodeSpec.navigator_view``).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from rfseek.errors import ConfigError, check_choice, check_positive
from rfseek.radio import Channel

__all__ = ["NavigatorView", "WallGrid"]

OBSTACLE_RULES = ("redraw", "stop")


@dataclass(frozen=True, eq=False)
class WallGrid:
    """A floor plan's walls without its start and source; hashable by content.

    Attributes:
        walls: bool, shape (ny, nx), True = wall, row 0 south (as ``FloorPlan.walls``);
            stored as a read-only C-contiguous copy.
        cell_m: cell side [m].

    Two grids are equal when their cell size and wall contents are equal, so the distance
    fields cached on a grid (``rfseek.world.distance``) are shared by every episode on a map.
    """

    walls: npt.NDArray[np.bool_]
    cell_m: float
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        cell_m = check_positive("cell_m", self.cell_m, "m")
        walls = np.array(self.walls, dtype=np.bool_, order="C", copy=True)
        if walls.ndim != 2 or walls.size == 0:
            raise ConfigError(f"walls must be a non-empty 2-D grid (ny, nx), got {walls.shape}")
        walls.setflags(write=False)
        object.__setattr__(self, "walls", walls)
        object.__setattr__(self, "cell_m", cell_m)
        digest = hashlib.blake2b(walls.tobytes(), digest_size=8)
        digest.update(repr((walls.shape, cell_m)).encode())
        object.__setattr__(self, "_hash", int.from_bytes(digest.digest(), "little"))

    @property
    def shape(self) -> tuple[int, int]:
        """(ny, nx) cells."""
        ny, nx = self.walls.shape
        return int(ny), int(nx)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, WallGrid):
            return NotImplemented
        return (
            self._hash == other._hash
            and self.cell_m == other.cell_m
            and np.array_equal(self.walls, other.walls)
        )

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True)
class NavigatorView:
    """One episode as a Python navigator may see it (no source position, no oracle).

    Attributes:
        grid: the floor plan's walls and cell size.
        start_m: the UAV's start (x, y) [m].
        channel: the channel model the navigator may assume (path loss, P_tx, fading
            statistics, sample rate f_rss, averaging); not the fading realisation.
        speed_mps: UAV speed v [m/s].
        window_s: averaging window T_S = one decision epoch [s].
        n_samples: RSS samples per window.
        obstacle_rule: ``redraw`` or ``stop`` (see ``EpisodeSpec``).
        stop_margin_m: how far short of a wall the UAV stops [m].
        t_max_s: flight-time limit T_max [s].
        success_radius_m: r_v [m] where the episode ends on a sample within r_v of the
            source (the radius rule): a flight that goes on has found nothing within r_v of
            its samples, as a searcher knows where it has looked; None under the paper's
            rule (s = 1 ends it), where passing near the source tells nothing.
    """

    grid: WallGrid
    start_m: tuple[float, float]
    channel: Channel
    speed_mps: float
    window_s: float
    n_samples: int
    obstacle_rule: str
    stop_margin_m: float
    t_max_s: float
    success_radius_m: float | None = None

    def __post_init__(self) -> None:
        check_positive("speed_mps", self.speed_mps, "m/s")
        check_positive("window_s", self.window_s, "s")
        check_positive("t_max_s", self.t_max_s, "s")
        if self.success_radius_m is not None:
            check_positive("success_radius_m", self.success_radius_m, "m")
        check_choice("obstacle_rule", self.obstacle_rule, OBSTACLE_RULES)
        if isinstance(self.n_samples, bool) or int(self.n_samples) != self.n_samples:
            raise ConfigError(f"n_samples must be an integer >= 1, got {self.n_samples!r}")
        check_positive("n_samples", self.n_samples)
        x, y = (float(v) for v in self.start_m)
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ConfigError(f"start_m must be finite (x, y) [m], got {self.start_m!r}")
        object.__setattr__(self, "start_m", (x, y))

    @property
    def walls(self) -> npt.NDArray[np.bool_]:
        """(ny, nx) read-only wall grid, True = wall, row 0 south."""
        return self.grid.walls

    @property
    def cell_m(self) -> float:
        """Cell side [m]."""
        return self.grid.cell_m

    @property
    def step_m(self) -> float:
        """Length of one full epoch's flight v·T_S [m]."""
        return self.speed_mps * self.window_s

    @property
    def stop_rule(self) -> bool:
        """True under the ``stop`` obstacle rule."""
        return self.obstacle_rule == "stop"
