"""``benchmarks/placements.py``: the held-out source placements of bayes-robust (issue 13)."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from rfseek.world import office_rooms_floor
from rfseek.world.maps import office_floor

PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "placements.py"


@pytest.fixture(scope="module")
def bench():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("placements_bench", PATH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_placements_are_seeded_room_cells_away_from_the_start(bench) -> None:  # type: ignore[no-untyped-def]
    rooms, base = office_rooms_floor(), office_floor()
    cells = bench.room_cells_m()
    ix = (cells[:, 0] / rooms.cell_m).astype(int)
    iy = (cells[:, 1] / rooms.cell_m).astype(int)
    assert not rooms.walls[iy, ix].any()  # free on the rooms floor
    assert base.walls[iy, ix].all()  # inside a block of office-120x75: a room, not an aisle
    sx, sy = rooms.start_m
    assert np.hypot(cells[:, 0] - sx, cells[:, 1] - sy).min() > bench.SUCCESS_RADIUS_M
    a, b = bench.placements(1, 10), bench.placements(1, 10)
    assert a == b and len(set(a)) == 10
    assert set(a) != set(bench.placements(2, 10))
    with pytest.raises(SystemExit, match="placements"):
        bench.placements(1, 0)


def test_pair_pools_episodes_and_tests_the_log_ratios(bench, tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    base = [[2.0, 3.0], [1.5, 2.5], [4.0, 4.0], [3.0, 1.0]]
    other = [[1.0, 2.0], [1.0, 1.0], [4.0, 4.0], [5.0, 5.0]]
    rows = []
    for k, (b, o) in enumerate(zip(base, other, strict=True)):
        for name, ratios in (("a", b), ("b", o)):
            for i, r in enumerate(ratios):  # one line per episode: pooled by pair
                rows.append({"variant": name, "source_m": [k, 0.0], "ratios": [r],
                             "success": [True], "first_episode": i})  # fmt: skip
    runs = tmp_path / "runs.jsonl"
    runs.write_text("".join(json.dumps(r) + "\n" for r in rows))
    bench.main(["pair", str(runs), "a", "b"])
    out = capsys.readouterr().out
    diff = [math.log(np.median(o) / np.median(b)) for b, o in zip(base, other, strict=True)]
    p = stats.wilcoxon([d for d in diff if d != 0.0]).pvalue
    assert "b better in 2, worse in 1, same in 1" in out
    assert f"p = {p:.3f}" in out
