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
