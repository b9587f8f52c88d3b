"""``rfseek rss-trace --plan``/``--preset``: the radio along a line on a floor, through walls."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from rfseek.cli.rss_trace import CSV_COLUMNS, FLOOR_CSV_COLUMNS
from rfseek.world import builtin_map
from rfseek.world.geometry import point_free

from ._main_runner import assert_one_line_error, run_main

TOY = builtin_map("toy")  # start (1.75, 1.75), source (17.75, 10.25), a block between them


def _trace(tmp_path: Path, *args: str) -> tuple[list[str], dict[str, np.ndarray]]:
    table = tmp_path / "t.csv"
    outcome = run_main(["rss-trace", "--out", str(tmp_path / "t.png"), "--csv", str(table), *args])
    assert outcome.code == 0, outcome.text
    with table.open() as f:
        header = next(csv.reader(f))
    rows = np.loadtxt(table, delimiter=",", skiprows=1, ndmin=2)
    return header, {name: rows[:, k] for k, name in enumerate(header)}


def test_rss_trace_plan_csv_has_walls_los_and_shadowing(tmp_path: Path) -> None:
    header, c = _trace(
        tmp_path, "--plan", "toy", "--pathloss", "cost231-multiwall", "--shadowing-db", "4",
        "--speed-mps", "2", "--duration-s", "7.5", "--start-distance-m", "17",
        "--sensitivity-dbm", "-70",
    )  # fmt: skip
    assert tuple(header) == (*CSV_COLUMNS, *FLOOR_CSV_COLUMNS, "received")
    walls, los = c["walls_crossed"], c["los"]
    # The line from near the start crosses the block: walls first, then line of sight.
    assert walls[0] >= 1 and walls[-1] == 0
    np.testing.assert_array_equal(los == 1, walls == 0)
    assert np.all(np.diff(c["distance_m"]) < 0)  # straight toward the source
    # One shadowing realisation, σ = 4 dB: not zero, of the right size, spatially smooth.
    shadow = c["shadowing_db"]
    assert 0.5 < np.max(np.abs(shadow)) < 20.0
    assert np.max(np.abs(np.diff(shadow))) < 0.5  # 2 cm apart on a field of metres
    np.testing.assert_array_equal(c["received"] == 1, c["rss_dbm"] >= -70.0)
    assert 0 < c["received"].sum() < c["received"].size
    np.testing.assert_allclose(
        c["rss_dbm"], -c["pathloss_db"] + c["fading_db"], atol=1e-6
    )  # P_tx = 0 dBm


def test_rss_trace_plan_start_and_source_options_place_the_line(tmp_path: Path) -> None:
    _, c = _trace(
        tmp_path, "--plan", "toy", "--start-m", "2,10", "--source-m", "17.75,2.25",
        "--speed-mps", "1", "--duration-s", "2",
    )  # fmt: skip
    assert (c["x_m"][0], c["y_m"][0]) == (2.0, 10.0)
    d0 = math.hypot(17.75 - 2.0, 2.25 - 10.0)
    assert c["distance_m"][0] == pytest.approx(d0)
    np.testing.assert_allclose(c["distance_m"], d0 - c["time_s"], atol=1e-7)


def test_rss_trace_plan_default_start_is_a_free_point_on_the_line(tmp_path: Path) -> None:
    # 6 m from the source toward the start lies inside the toy's block: the start moves on
    # along the line to the first free point beyond it.
    _, c = _trace(tmp_path, "--plan", "toy", "--start-distance-m", "6", "--duration-s", "1")
    x0, y0 = c["x_m"][0], c["y_m"][0]
    assert point_free(TOY.walls, TOY.cell_m, x0, y0)
    assert c["distance_m"][0] > 6.0
    sx, sy = TOY.source_m
    u = np.subtract(TOY.start_m, TOY.source_m)
    u /= math.hypot(*u)
    # On the line (the CSV keeps 10 significant digits).
    assert (x0 - sx) * u[1] - (y0 - sy) * u[0] == pytest.approx(0.0, abs=1e-7)


def test_rss_trace_preset_flies_its_world_and_options_override_it(tmp_path: Path) -> None:
    header, c = _trace(
        tmp_path, "--preset", "realistic", "--shadowing-db", "0", "--speed-mps", "4",
        "--duration-s", "2", "--sensitivity-dbm", "-95",
    )  # fmt: skip
    # A receiver (−95 dBm) beside the preset marks the samples it would lose.
    assert tuple(header) == (*CSV_COLUMNS, *FLOOR_CSV_COLUMNS, "received")
    np.testing.assert_array_equal(c["received"] == 1, c["rss_dbm"] >= -95.0)
    np.testing.assert_array_equal(c["shadowing_db"], 0.0)
    assert np.all(c["walls_crossed"] > 0)  # 100 m from the corner source, behind rooms


def test_rss_trace_sensitivity_without_plan_marks_lost_samples(tmp_path: Path) -> None:
    header, c = _trace(tmp_path, "--sensitivity-dbm", "-90", "--duration-s", "3")
    assert tuple(header) == (*CSV_COLUMNS, "received")
    np.testing.assert_array_equal(c["received"] == 1, c["rss_dbm"] >= -90.0)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--shadowing-db", "3"], ["--shadowing-db", "needs a floor", "--plan"]),
        (["--start-m", "1,1", "--los-rule", "geometric"], ["--start-m, --los-rule", "need"]),
        (["--plan", "toy", "--sensitivity-dbm", "nan"], ["--sensitivity-dbm", "finite"]),
        (["--sensitivity-dbm", "5"], ["--sensitivity-dbm", "out of range", "dBm"]),
        (["--plan", "toy", "--start-m", "30,1"], ["--start-m 30,1", "outside the floor"]),
        (["--plan", "toy", "--shadowing-db", "-1"], ["--shadowing-db", "out of range"]),
        (["--plan", "toy", "--los-rule", "probability"], ["3gpp-38.901-inh"]),
        (["--plan", "nowhere-map"], ["--plan", "nowhere-map"]),
        (["--plan", "toy", "--source-m", "5,6"], ["--source-m"]),
    ],
)
def test_rss_trace_floor_bad_input_is_one_line_and_writes_nothing(
    tmp_path: Path, args: list[str], words: list[str]
) -> None:
    out = tmp_path / "t.png"
    line = assert_one_line_error(run_main(["rss-trace", "--out", str(out), *args]))
    for word in words:
        assert word in line, line
    assert not out.exists()


def test_rss_trace_help_says_the_line_goes_through_walls() -> None:
    outcome = run_main(["rss-trace", "--help"])
    text = " ".join(outcome.out.split())
    assert "straight through walls" in text and "not a flight" in text
    assert "Example: rfseek rss-trace --plan" in text
    flags = ("--plan", "--preset", "--source-m", "--start-m", "--pathloss", "--shadowing-db",
             "--shadowing-corr-m", "--los-rule", "--sensitivity-dbm")  # fmt: skip
    for flag in flags:
        assert flag in text
