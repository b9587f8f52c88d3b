"""The oracle's shortest flight: hand-computed corridors, the toy map, an exhaustive check."""

from __future__ import annotations

import heapq
import itertools
import math
import time

import numpy as np
import pytest

from rfseek.errors import ConfigError
from rfseek.world import (
    FloorPlan,
    OraclePath,
    builtin_map,
    builtin_names,
    parse_text,
    segment_blocked,
    shortest_flight,
)
from rfseek.world.maps import TOY_GRID
from rfseek.world.oracle import _shortest_flight

STRAIGHT = """\
; cell_m: 0.5
############################################
#..........................................#
#..........................................#
#.S......................................T.#
#..........................................#
#..........................................#
#..........................................#
############################################
"""

# 1 m cells: a 3 m corridor east along the south, then north up the east side. The inner
# corner of the L is the wall block's south-east corner at (8, 4) m.
L_CORRIDOR = """\
; cell_m: 1
############
########.T.#
########...#
########...#
########...#
########...#
########...#
########...#
#..........#
#S.........#
#..........#
############
"""


def assert_feasible(plan: FloorPlan, path: OraclePath, goal_radius_m: float) -> None:
    """Starts at the start, every leg flyable, ends on the goal disc, length = sum of legs."""
    points = path.waypoints_m
    assert points.shape[1] == 2 and len(points) >= 1
    assert tuple(points[0]) == plan.start_m
    for (x0, y0), (x1, y1) in itertools.pairwise(points):
        assert not segment_blocked(plan.walls, plan.cell_m, x0, y0, x1, y1)
    end = math.dist(points[-1], plan.source_m)
    assert end <= goal_radius_m + 1e-9
    legs = np.hypot(*np.diff(points, axis=0).T)
    assert path.length_m == pytest.approx(float(legs.sum()), abs=1e-9)


def test_shortest_flight_straight_corridor_is_distance_minus_radius() -> None:
    plan = parse_text(STRAIGHT)
    for radius in (0.0, 2.5, 5.0):
        path = shortest_flight(plan, radius)
        distance = math.dist(plan.start_m, plan.source_m)  # 19.5 m along one row
        assert path.length_m == pytest.approx(distance - radius, abs=1e-9)
        assert len(path.waypoints_m) == 2
        assert_feasible(plan, path, radius)


def test_shortest_flight_l_corridor_two_legs_round_inner_corner() -> None:
    plan = parse_text(L_CORRIDOR)
    assert plan.start_m == (1.5, 2.5) and plan.source_m == (9.5, 10.5)
    radius = 2.0
    path = shortest_flight(plan, radius)
    assert_feasible(plan, path, radius)
    # By hand: the path rounds the inner corner (8, 4) m at the centre of the free cell
    # diagonal to it, (8.5, 3.5) m: legs (7, 1) and (1, 7) m, the second cut by the radius.
    expected = math.hypot(7.0, 1.0) + math.hypot(1.0, 7.0) - radius
    assert path.length_m == pytest.approx(expected, abs=1e-9)
    assert np.allclose(path.waypoints_m[1], (8.5, 3.5))
    # and it is no shorter than grazing the corner itself (the unreachable infimum)
    grazing = math.dist(plan.start_m, (8.0, 4.0)) + math.dist((8.0, 4.0), plan.source_m) - radius
    assert grazing < path.length_m < grazing + math.sqrt(2) * plan.cell_m


def test_shortest_flight_toy_by_hand() -> None:
    plan = builtin_map("toy")
    path = shortest_flight(plan, 5.0)
    assert_feasible(plan, path, 5.0)
    # Round the block's north-west corner (3.5, 8.5) m at the cell centre (3.25, 8.75) m.
    bend = (3.25, 8.75)
    expected = math.dist(plan.start_m, bend) + math.dist(bend, plan.source_m) - 5.0
    assert path.length_m == pytest.approx(expected, abs=1e-9)
    # the way round the south-east corner, at (16.75, 3.25) m, is longer
    other = math.dist(plan.start_m, (16.75, 3.25)) + math.dist((16.75, 3.25), plan.source_m)
    assert path.length_m < other - 5.0


def visibility_graph_length(plan: FloorPlan, goal_radius_m: float) -> float:
    """Exhaustive: Dijkstra over every free cell centre, any two in sight joined, ending on
    the goal disc by a straight leg at the source or a leg to a cell centre inside it."""
    walls, cell = plan.walls, plan.cell_m
    iy, ix = np.nonzero(~walls)
    nodes = [plan.start_m] + [
        ((j + 0.5) * cell, (i + 0.5) * cell) for i, j in zip(iy, ix, strict=True)
    ]
    tx, ty = plan.source_m
    r = goal_radius_m
    inside = [math.hypot(x - tx, y - ty) <= r for x, y in nodes]
    dist = [math.inf] * len(nodes)
    dist[0] = 0.0
    done = [False] * len(nodes)
    heap = [(0.0, 0)]
    best = math.inf
    while heap:
        d, a = heapq.heappop(heap)
        if done[a] or d >= best:
            continue
        done[a] = True
        ax, ay = nodes[a]
        da = math.hypot(ax - tx, ay - ty)
        ex, ey = tx + (ax - tx) * r / da, ty + (ay - ty) * r / da
        if not segment_blocked(walls, cell, ax, ay, ex, ey):
            best = min(best, d + da - r)
        for b, (bx, by) in enumerate(nodes):
            if done[b] or segment_blocked(walls, cell, ax, ay, bx, by):
                continue
            leg = math.hypot(bx - ax, by - ay)
            if inside[b]:  # enter the disc on the way to b
                fx, fy = ax - tx, ay - ty
                ux, uy = (bx - ax) / leg, (by - ay) / leg
                proj = fx * ux + fy * uy
                t = -proj - math.sqrt(max(proj * proj - (fx * fx + fy * fy - r * r), 0.0))
                best = min(best, d + t)
            elif d + leg < dist[b]:
                dist[b] = d + leg
                heapq.heappush(heap, (d + leg, b))
    return best


def test_shortest_flight_matches_exhaustive_visibility_graph() -> None:
    maze = parse_text(
        """\
; cell_m: 0.5
####################
#S.....#...........#
#.####.#.#######.#.#
#.#....#.#.....#.#.#
#.#.####.#.###.#.#.#
#.#......#.#T..#.#.#
#.########.#####.#.#
#..........#.......#
####################
"""
    )
    for plan, radius in ((builtin_map("toy"), 5.0), (maze, 0.0), (maze, 1.0), (maze, 2.0)):
        exact = visibility_graph_length(plan, radius)
        path = shortest_flight(plan, radius)
        assert_feasible(plan, path, radius)
        # Theta* is near-optimal; it can even beat this graph, whose last leg only aims at
        # the source or at a cell centre, where the oracle's string pulling need not.
        assert path.length_m <= exact * 1.005 + 1e-9, (plan.name, radius)
    # By hand: one-cell corridors, so along cell centres: down 3 m, east 4.5 m, up 2 m,
    # east 2 m, down 1 m, west 1 m to the source.
    assert shortest_flight(maze, 0.0).length_m == pytest.approx(13.5, abs=1e-9)


@pytest.mark.parametrize("name", builtin_names())
def test_shortest_flight_builtins_are_feasible(name: str) -> None:
    plan = builtin_map(name)
    path = shortest_flight(plan)
    assert_feasible(plan, path, 5.0)
    assert path.length_m >= math.dist(plan.start_m, plan.source_m) - 5.0
    assert not path.waypoints_m.flags.writeable


def test_shortest_flight_office_length_and_speed() -> None:
    plan = builtin_map("office-120x75")
    shortest_flight(plan)  # compiled and cached
    t0 = time.perf_counter()
    path = _shortest_flight.__wrapped__(plan, 5.0)  # uncached
    assert time.perf_counter() - t0 < 2.0
    (sx, sy), (tx, ty) = plan.start_m, plan.source_m
    assert math.dist(plan.start_m, plan.source_m) - 5.0 < path.length_m
    assert path.length_m < abs(tx - sx) + abs(ty - sy) - 5.0  # beats flying the aisles' L


def test_shortest_flight_start_inside_goal_disc_is_empty() -> None:
    plan = builtin_map("toy")
    path = shortest_flight(plan, 20.0)
    assert path.length_m == 0.0
    assert path.waypoints_m.tolist() == [list(plan.start_m)]
    assert path.time_s(2.0) == 0.0


def test_shortest_flight_zero_radius_ends_at_source() -> None:
    plan = builtin_map("toy")
    path = shortest_flight(plan, 0.0)
    assert_feasible(plan, path, 0.0)
    assert np.allclose(path.waypoints_m[-1], plan.source_m)
    assert path.length_m > shortest_flight(plan, 5.0).length_m


def test_shortest_flight_cached_per_plan_and_radius() -> None:
    plan = builtin_map("toy")
    same = parse_text(TOY_GRID)
    assert same == plan and same is not plan
    assert shortest_flight(same) is shortest_flight(plan)
    assert shortest_flight(plan, 4.0) is not shortest_flight(plan, 5.0)


def test_oracle_time_s_is_length_over_speed() -> None:
    path = shortest_flight(builtin_map("toy"))
    assert path.time_s(2.0) == pytest.approx(path.length_m / 2.0)
    with pytest.raises(ConfigError, match="speed_mps"):
        path.time_s(0.0)


def test_shortest_flight_rejects_bad_radius() -> None:
    with pytest.raises(ConfigError, match="goal_radius_m"):
        shortest_flight(builtin_map("toy"), -1.0)
    with pytest.raises(ConfigError, match="goal_radius_m"):
        shortest_flight(builtin_map("toy"), math.nan)
