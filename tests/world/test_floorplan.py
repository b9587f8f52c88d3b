"""FloorPlan: validation, immutability, equality, derived sizes."""

from __future__ import annotations

import dataclasses
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

from rfseek.errors import ConfigError, MapError
from rfseek.world import MAX_CELLS, FloorPlan


def corridor(nx: int = 10, ny: int = 4) -> np.ndarray:
    """Walls all round a free interior, (ny, nx)."""
    walls = np.ones((ny, nx), dtype=np.bool_)
    walls[1:-1, 1:-1] = False
    return walls


def make(**changes: object) -> FloorPlan:
    fields: dict[str, object] = {
        "name": "corridor",
        "walls": corridor(),
        "cell_m": 0.5,
        "start_m": (0.75, 0.75),
        "source_m": (4.25, 1.25),
    }
    fields.update(changes)
    return FloorPlan(**fields)  # type: ignore[arg-type]


def test_floorplan_sizes_and_shape() -> None:
    plan = make()
    assert plan.shape == (4, 10)
    assert plan.width_m == 5.0
    assert plan.height_m == 2.0
    assert plan.free_fraction == pytest.approx(16 / 40)
    assert plan.cell_centre_m(1, 2) == (1.25, 0.75)


def test_floorplan_walls_are_a_read_only_copy() -> None:
    walls = corridor()
    plan = make(walls=walls)
    walls[1, 1] = True  # the caller's array is not the plan's
    assert not plan.walls[1, 1]
    with pytest.raises(ValueError):
        plan.walls[1, 1] = True
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.cell_m = 1.0  # type: ignore[misc]


def test_floorplan_coerces_types() -> None:
    plan = make(walls=corridor().astype(int), cell_m=1, start_m=[1.5, 1.5], source_m=(8, 2))
    assert plan.walls.dtype == np.bool_
    assert plan.cell_m == 1.0 and isinstance(plan.cell_m, float)
    assert plan.start_m == (1.5, 1.5)
    assert plan.source_m == (8.0, 2.0)


def test_floorplan_is_free_uses_touching_rule() -> None:
    plan = make()
    assert plan.is_free(0.75, 0.75)
    assert not plan.is_free(0.25, 0.75)  # inside the west wall
    assert not plan.is_free(0.5, 0.75)  # on its face
    assert not plan.is_free(-1.0, 0.75)  # off the map


def test_floorplan_equality_and_hash_compare_contents() -> None:
    a, b = make(), make(walls=corridor().copy())
    assert a == b and hash(a) == hash(b)
    assert len({a, b}) == 1
    assert a != make(name="other")
    assert a != make(source_m=(4.25, 0.75))
    walls = corridor()
    walls[2, 5] = True
    assert a != make(walls=walls)
    assert a != "corridor"


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"start_m": (0.25, 0.75)}, ["start", "in a wall"]),
        ({"source_m": (0.5, 1.25)}, ["source", "touching"]),  # on the west wall's face
        ({"start_m": (0.5, 0.5)}, ["start", "touching"]),  # on a wall corner
        ({"source_m": (4.5, 1.25)}, ["source", "in a wall"]),  # on the east wall's face
        ({"start_m": (6.0, 1.0)}, ["start", "not strictly inside"]),
        ({"source_m": (0.0, 1.0)}, ["source", "not strictly inside"]),
    ],
)
def test_floorplan_rejects_start_or_source_off_free_space(
    changes: dict[str, object], words: list[str]
) -> None:
    with pytest.raises(MapError) as info:
        make(**changes)
    for word in words:
        assert word in str(info.value)
    assert "'corridor'" in str(info.value)


def test_floorplan_rejects_disconnected_start() -> None:
    walls = corridor()
    walls[:, 3] = True  # a wall across: the start's region is 2 × 2 cells
    with pytest.raises(MapError, match="not connected") as info:
        make(walls=walls)
    assert "the start looks enclosed" in str(info.value)


def test_floorplan_diagonal_gap_does_not_connect() -> None:
    walls = np.ones((4, 4), dtype=np.bool_)
    walls[1, 1] = walls[2, 2] = False  # free cells meeting only at a corner
    with pytest.raises(MapError, match="not connected"):
        FloorPlan("gap", walls, 1.0, (1.5, 1.5), (2.5, 2.5))
    walls[1, 2] = False  # open an edge-sharing passage
    assert FloorPlan("gap", walls, 1.0, (1.5, 1.5), (2.5, 2.5)).shape == (4, 4)


@pytest.mark.parametrize("cell_m", [0.0, -0.5, float("nan"), float("inf")])
def test_floorplan_rejects_bad_cell_size(cell_m: float) -> None:
    with pytest.raises(ConfigError, match="cell_m"):
        make(cell_m=cell_m)


def test_floorplan_rejects_bad_grids_and_points() -> None:
    with pytest.raises(MapError, match="2-D"):
        make(walls=np.zeros(10, dtype=bool))
    with pytest.raises(MapError, match="2-D"):
        make(walls=np.zeros((0, 4), dtype=bool))
    with pytest.raises(ConfigError, match="pair"):
        make(start_m=(1.0,))
    with pytest.raises(ConfigError, match="finite"):
        make(start_m=(float("nan"), 1.0))
    with pytest.raises(ConfigError, match="name"):
        make(name="two\nlines")


def test_floorplan_rejects_more_than_max_cells() -> None:
    walls = np.zeros((2, MAX_CELLS // 2 + 1), dtype=np.bool_)
    with pytest.raises(MapError, match=str(MAX_CELLS)):
        make(walls=walls)


def test_floorplan_pickles_and_hashes_the_same_in_every_process() -> None:
    plan = make()
    back = pickle.loads(pickle.dumps(plan))
    assert back == plan and hash(back) == hash(plan)
    assert not back.walls.flags.writeable
    code = (
        "import numpy as np; from rfseek.world import FloorPlan\n"
        "w = np.ones((4, 10), bool); w[1:-1, 1:-1] = False\n"
        "print(hash(FloorPlan('corridor', w, 0.5, (0.75, 0.75), (4.25, 1.25))))"
    )
    # str hashes are salted per process (this one's and the child's differ); the plan's is not
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert int(out.stdout) == hash(plan)
