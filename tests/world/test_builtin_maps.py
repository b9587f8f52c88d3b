"""Built-in floor plans: the paper's office, the atrium floor and the toy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from rfseek.errors import ConfigError
from rfseek.world import builtin_map, builtin_names
from rfseek.world.maps import atrium_floor, office_floor


def n_loops(walls: np.ndarray) -> int:
    """Independent loops of the free space: wall regions not joined to the outer wall.

    Free space is 4-connected, so its holes are the 8-connected wall components."""
    labels, n = ndimage.label(walls, structure=np.ones((3, 3)))
    outer = set(np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]])))
    return n - len(outer - {0})


def fits_square(free: np.ndarray, side_cells: int) -> np.ndarray:
    """Cells covered by some free side × side square."""
    square = np.ones((side_cells, side_cells), dtype=bool)
    return ndimage.binary_opening(free, structure=square)


def test_builtin_names_lists_paper_preset_first() -> None:
    names = builtin_names()
    assert names[0] == "office-120x75"
    assert {"office-120x75", "atrium-80x60", "toy"} <= set(names)


@pytest.mark.parametrize("name", builtin_names())
def test_builtin_map_is_valid_and_deterministic(name: str) -> None:
    plan = builtin_map(name)
    assert plan.name == name
    assert plan.cell_m <= 0.5
    assert plan.is_free(*plan.start_m) and plan.is_free(*plan.source_m)
    for x, y in (plan.start_m, plan.source_m):  # at cell centres, so exports round-trip
        assert (x / plan.cell_m) % 1 == 0.5 and (y / plan.cell_m) % 1 == 0.5
    assert plan.walls[0].all() and plan.walls[-1].all()  # a solid outer wall
    assert plan.walls[:, 0].all() and plan.walls[:, -1].all()
    assert builtin_map(name) is plan  # cached
    assert builtin_map.__wrapped__(name) == plan  # and generated the same each time


def test_office_is_120_by_75_m_of_3_m_aisles() -> None:
    plan = builtin_map("office-120x75")
    assert (plan.width_m, plan.height_m, plan.cell_m) == (120.0, 75.0, 0.5)
    assert plan.shape == (150, 240)
    free = ~plan.walls
    assert np.array_equal(fits_square(free, 6), free)  # every free cell in a 3 m × 3 m square
    assert not fits_square(free, 7).any()  # no 3.5 m square fits: aisles only, no rooms
    assert n_loops(plan.walls) >= 4  # several loops
    assert n_loops(plan.walls) == 12


def test_office_start_and_source_at_opposite_corners() -> None:
    plan = builtin_map("office-120x75")
    (sx, sy), (tx, ty) = plan.start_m, plan.source_m
    assert math.hypot(sx, sy) < 4.0  # near the lower-left corner
    assert math.hypot(plan.width_m - tx, plan.height_m - ty) < 4.0  # near the upper-right
    assert (sx, sy) == (2.25, 2.25) and (tx, ty) == (117.75, 72.75)


def test_office_floor_parameters_shape_the_layout() -> None:
    wide = office_floor(aisle_m=4.0, name="wide")
    assert fits_square(~wide.walls, 8).any() and not fits_square(~wide.walls, 9).any()
    plain = office_floor(ns_spurs_m=(), name="plain")
    assert n_loops(plain.walls) == 9
    with pytest.raises(ConfigError, match="whole number"):
        office_floor(cell_m=0.4)


def test_atrium_has_open_area_rooms_and_more_loops() -> None:
    plan = builtin_map("atrium-80x60")
    assert (plan.width_m, plan.height_m) == (80.0, 60.0)
    free = ~plan.walls
    assert fits_square(free, 24).any()  # a 12 m × 12 m free area: the atrium, between pillars
    assert fits_square(free, 18).sum() > 6 * 18 * 18  # rooms of 9 m and more
    assert n_loops(plan.walls) >= 3
    assert atrium_floor() == plan


def test_atrium_west_wing_corridor_is_a_dead_end() -> None:
    plan = builtin_map("atrium-80x60")
    assert plan.is_free(3.25, 30.0)  # the corridor's west end
    assert not plan.is_free(2.75, 30.0)  # and the wall beyond it


def test_toy_is_small_with_a_loop_and_a_dead_end() -> None:
    plan = builtin_map("toy")
    assert (plan.width_m, plan.height_m, plan.cell_m) == (20.0, 12.0, 0.5)
    assert plan.start_m == (1.75, 1.75) and plan.source_m == (17.75, 10.25)
    assert n_loops(plan.walls) == 1
    assert plan.is_free(10.0, 5.25) and not plan.is_free(10.0, 4.75)  # the dead end's end


def test_builtin_map_unknown_name_suggests_closest() -> None:
    with pytest.raises(ConfigError, match="did you mean 'atrium-80x60'") as info:
        builtin_map("atrium")
    assert "office-120x75" in str(info.value)
