"""Where each heading leads: the compiled ``heading_moves`` against the rule written out."""

from __future__ import annotations

import numpy as np
import pytest

from rfseek.world import builtin_map
from rfseek.world.distance import MIN_STEP_M, heading_moves
from rfseek.world.geometry import HEADING_UX, HEADING_UY, free_distance, segment_blocked


def _moves_written_out(
    walls: np.ndarray, cell_m: float, x: float, y: float, step_m: float, stop_rule: bool
) -> tuple[list[bool], list[float], list[float]]:
    """The obstacle rule per heading in plain Python (the implementation before the kernel)."""
    feasible, ex, ey = [], [], []
    for a in range(8):
        ux, uy = float(HEADING_UX[a]), float(HEADING_UY[a])
        if stop_rule:
            reach = free_distance(walls, cell_m, x, y, ux, uy, step_m + 0.05)
            flown = max(0.0, min(step_m, reach - 0.05))
            feasible.append(flown >= MIN_STEP_M)
        else:
            flown = step_m
            feasible.append(not segment_blocked(walls, cell_m, x, y, x + step_m * ux,
                                                y + step_m * uy))  # fmt: skip
        ex.append(x + flown * ux)
        ey.append(y + flown * uy)
    return feasible, ex, ey


@pytest.mark.parametrize("stop_rule", [False, True])
def test_heading_moves_matches_the_obstacle_rule_written_out(stop_rule: bool) -> None:
    plan = builtin_map("office-120x75")
    walls = np.ascontiguousarray(plan.walls)
    rng = np.random.default_rng(4)
    height_m, width_m = walls.shape[0] * plan.cell_m, walls.shape[1] * plan.cell_m
    n_feasible = n_blocked = 0
    for _ in range(400):
        x, y = float(rng.uniform(0.0, width_m)), float(rng.uniform(0.0, height_m))
        step_m = float(rng.uniform(0.2, 4.0))
        feasible, ex, ey = heading_moves(
            walls, plan.cell_m, x, y, step_m, stop_rule=stop_rule, stop_margin_m=0.05
        )
        want = _moves_written_out(walls, plan.cell_m, x, y, step_m, stop_rule)
        assert feasible.tolist() == want[0]
        assert ex.tolist() == want[1] and ey.tolist() == want[2]  # bit for bit
        n_feasible += int(feasible.sum())
        n_blocked += int((~feasible).sum())
    assert n_feasible > 100 and n_blocked > 100  # both branches exercised


def _scipy_field(plan: object, target: int) -> np.ndarray:
    """SciPy's Dijkstra on ``free_cell_graph`` (what ``geodesic_field`` returned before)."""
    from scipy.sparse import csgraph

    from rfseek.world.distance import free_cell_graph

    return np.asarray(csgraph.dijkstra(free_cell_graph(plan), directed=False, indices=target))


def _assert_same_bits(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape
    assert np.array_equal(a.view(np.int64), b.view(np.int64))  # every cell, bit for bit


@pytest.mark.parametrize("name", ["toy", "office-120x75", "office-rooms-120x75", "atrium-80x60"])
def test_grid_dijkstra_is_scipys_field_bit_for_bit_on_the_builtin_maps(name: str) -> None:
    from rfseek.world.distance import free_cells, grid_dijkstra

    plan = builtin_map(name)
    edges, edge_m = free_cells(plan)
    free = ~np.asarray(plan.walls).reshape(-1)
    nx = plan.walls.shape[1]
    rng = np.random.default_rng(15)
    cells = np.flatnonzero(free)
    targets = cells if cells.shape[0] <= 1000 else rng.choice(cells, 48, replace=False)
    targets = [*targets.tolist(), int(np.flatnonzero(~free)[0])]  # and a wall cell
    for target in targets:
        field = np.empty(free.shape[0])
        grid_dijkstra(edges, nx, edge_m, target, field)
        _assert_same_bits(field, _scipy_field(plan, target))


def test_grid_dijkstra_is_scipys_field_on_random_grids_and_cell_sizes() -> None:
    from rfseek.agents.view import WallGrid
    from rfseek.world.distance import free_cells, grid_dijkstra

    rng = np.random.default_rng(22)
    unreachable = 0
    for _ in range(12):
        ny, nx = (int(v) for v in rng.integers(3, 40, 2))
        walls = rng.random((ny, nx)) < rng.uniform(0.0, 0.45)
        plan = WallGrid(walls, float(rng.choice([0.1, 0.25, 0.3, 0.37, 0.5, 1.0, 1.3])))
        edges, edge_m = free_cells(plan)
        for target in rng.choice(ny * nx, min(ny * nx, 20), replace=False).tolist():
            field = np.empty(ny * nx)
            grid_dijkstra(edges, nx, edge_m, target, field)
            _assert_same_bits(field, _scipy_field(plan, target))
            unreachable += int(np.isinf(field).sum())
    assert unreachable > 0  # walls cut some cells off


def test_geodesic_field_is_grid_dijkstra_and_read_only() -> None:
    from rfseek.world.distance import geodesic_field

    plan = builtin_map("office-120x75")
    for target in (0, 12345, 20011):
        field = geodesic_field(plan, target)
        assert not field.flags.writeable
        _assert_same_bits(field, _scipy_field(plan, target))
