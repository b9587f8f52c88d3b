"""Small floor plans for engine tests, built directly from arrays."""

from __future__ import annotations

import numpy as np
import pytest

from rfseek.world import FloorPlan


def box_plan(
    width_cells: int = 80,
    height_cells: int = 80,
    cell_m: float = 0.5,
    start: tuple[float, float] = (5.0, 5.0),
    source: tuple[float, float] = (35.0, 35.0),
) -> FloorPlan:
    """An open square room with a one-cell outer wall."""
    walls = np.zeros((height_cells, width_cells), dtype=bool)
    walls[0, :] = walls[-1, :] = walls[:, 0] = walls[:, -1] = True
    return FloorPlan(name="box", walls=walls, cell_m=cell_m, start_m=start, source_m=source)


def corridor_plan() -> FloorPlan:
    """A 3 m wide east-west corridor, 40 m long, with a one-cell outer wall."""
    walls = np.ones((8, 82), dtype=bool)
    walls[1:7, 1:81] = False
    return FloorPlan(
        name="corridor", walls=walls, cell_m=0.5, start_m=(1.75, 2.0), source_m=(39.0, 2.0)
    )


@pytest.fixture
def open_box() -> FloorPlan:
    return box_plan()


@pytest.fixture
def corridor() -> FloorPlan:
    return corridor_plan()
