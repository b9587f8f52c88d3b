"""The text grid format: parsing, refusals that name line and column, export round trips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rfseek.errors import ConfigError, MapError
from rfseek.world import (
    MAX_CELLS,
    FloorPlan,
    builtin_map,
    builtin_names,
    export_text,
    load_map,
    load_text,
    parse_text,
    save_text,
)

SMALL = """\
; name: small
; cell_m: 0.5
#######
#..T..#
#.###.#
#S....#
#######
"""


def test_parse_text_first_line_is_north() -> None:
    plan = parse_text(SMALL)
    assert plan.name == "small"
    assert plan.shape == (5, 7)
    assert plan.cell_m == 0.5
    assert plan.start_m == (0.75, 0.75)  # 'S' on the second line from the bottom
    assert plan.source_m == (1.75, 1.75)
    assert not plan.walls[1, 1]  # the start's cell, row 1 from the south
    assert plan.walls[2, 2] and plan.walls[2, 4] and not plan.walls[2, 5]


def test_parse_text_cell_size_argument_overrides_header() -> None:
    plan = parse_text(SMALL, cell_m=2.0)
    assert plan.cell_m == 2.0
    assert plan.start_m == (3.0, 3.0)
    assert plan.width_m == 14.0


def test_parse_text_comments_blank_lines_and_trailing_spaces() -> None:
    text = "\n; a comment: with a colon\n;cell_m:1\n\n#####  \n#S.T#\n#####\n\n; done\n\n"
    plan = parse_text(text, source="x.txt")
    assert plan.cell_m == 1.0
    assert plan.name == "x"  # the file name, for want of a header
    assert plan.start_m == (1.5, 1.5) and plan.source_m == (3.5, 1.5)


def error(text: str, **kwargs: object) -> str:
    with pytest.raises(MapError) as info:
        parse_text(text, source="floor.txt", **kwargs)  # type: ignore[arg-type]
    message = str(info.value)
    assert message.startswith("floor.txt")
    return message


def test_parse_text_rejects_ragged_rows() -> None:
    message = error("; cell_m: 1\n#####\n#S.T#\n####\n")
    assert "line 4" in message and "4 characters" in message and "same width" in message


def test_parse_text_rejects_unknown_character() -> None:
    message = error("; cell_m: 1\n#####\n#S.T#\n##x##\n")
    assert "line 4, column 3" in message and "'x'" in message and "'#' for a wall" in message


@pytest.mark.parametrize(
    ("grid", "words"),
    [
        ("#####\n#..T#\n#####\n", ["no start", "'S'"]),
        ("#####\n#S..#\n#####\n", ["no source", "'T'"]),
        ("#####\n#SST#\n#####\n", ["2 start cells", "line 3, column 2", "line 3, column 3"]),
        ("#####\n#STT#\n#####\n", ["2 source cells", "keep exactly one"]),
    ],
)
def test_parse_text_rejects_missing_or_repeated_markers(grid: str, words: list[str]) -> None:
    message = error("; cell_m: 1\n" + grid)
    for word in words:
        assert word in message


def test_parse_text_rejects_empty_map() -> None:
    assert "empty map" in error("")
    assert "empty map" in error("; cell_m: 0.5\n\n; only comments\n")


def test_parse_text_rejects_missing_cell_size() -> None:
    message = error("#####\n#S.T#\n#####\n")
    assert "; cell_m: 0.5" in message and "--cell-m" in message


@pytest.mark.parametrize("value", ["zero", "0", "-1", "nan", "inf"])
def test_parse_text_rejects_bad_cell_size(value: str) -> None:
    message = error(f"; cell_m: {value}\n#####\n#S.T#\n#####\n")
    assert "line 1" in message and "> 0" in message


def test_parse_text_rejects_header_typos_and_repeats() -> None:
    assert "did you mean 'cell_m'" in error("; cellm: 1\n#####\n#S.T#\n#####\n")
    assert "given again" in error("; cell_m: 1\n; cell_m: 2\n#####\n#S.T#\n#####\n")
    assert "no value" in error("; name:\n; cell_m: 1\n#####\n#S.T#\n#####\n")


def test_parse_text_rejects_gap_inside_grid() -> None:
    message = error("; cell_m: 1\n#####\n#S.T#\n\n#####\n")
    assert "line 4" in message and "one block" in message


def test_parse_text_rejects_disconnected_start_naming_it() -> None:
    text = "; cell_m: 1\n#######\n#S#...#\n###.T.#\n#######\n"
    message = error(text)
    assert "line 3, column 2" in message and "line 4, column 5" in message
    assert "start looks walled in" in message and "open a passage" in message


def test_parse_text_diagonal_gap_is_not_a_passage() -> None:
    assert "not connected" in error("; cell_m: 1\n####\n#S##\n##T#\n####\n")


def test_parse_text_rejects_too_many_cells() -> None:
    width = 2000
    rows = MAX_CELLS // width + 1
    text = "; cell_m: 1\n" + ("#" * width + "\n") * rows
    message = error(text)
    assert str(MAX_CELLS) in message and "coarser" in message


def test_load_text_missing_and_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(MapError, match="no such file"):
        load_text(tmp_path / "nope.txt")
    bad = tmp_path / "bad.txt"
    bad.write_bytes(b"\xff\xfe#S.T#")
    with pytest.raises(MapError, match="UTF-8"):
        load_text(bad)


def test_load_text_names_the_file_in_errors(tmp_path: Path) -> None:
    path = tmp_path / "ragged.txt"
    path.write_text("; cell_m: 1\n#####\n#S.T#\n###\n")
    with pytest.raises(MapError) as info:
        load_text(path)
    assert str(info.value).startswith(str(path)) and "line 4" in str(info.value)


@pytest.mark.parametrize("name", builtin_names())
def test_export_text_round_trips_builtins(name: str, tmp_path: Path) -> None:
    plan = builtin_map(name)
    assert parse_text(export_text(plan)) == plan
    path = save_text(plan, tmp_path / "sub" / f"{name}.txt")
    loaded = load_text(path)
    assert loaded == plan
    assert loaded.name == plan.name and loaded.start_m == plan.start_m
    assert np.array_equal(loaded.walls, plan.walls)


def test_export_text_snaps_start_and_source_to_cell_centres() -> None:
    plan = parse_text(SMALL)
    off_centre = FloorPlan(plan.name, plan.walls, plan.cell_m, (0.6, 0.9), (1.9, 1.6))
    back = parse_text(export_text(off_centre))
    assert back.start_m == (0.75, 0.75) and back.source_m == (1.75, 1.75)
    assert back == plan


def test_export_text_refuses_start_and_source_in_one_cell() -> None:
    plan = parse_text(SMALL)
    shared = FloorPlan("shared", plan.walls, plan.cell_m, (0.6, 0.6), (0.9, 0.9))
    with pytest.raises(MapError, match="share cell"):
        export_text(shared)


def test_export_text_first_grid_line_is_north() -> None:
    lines = [ln for ln in export_text(parse_text(SMALL)).splitlines() if not ln.startswith(";")]
    assert lines == SMALL.splitlines()[2:]


def test_load_map_dispatches_names_and_text_files(tmp_path: Path) -> None:
    assert load_map("toy") is builtin_map("toy")
    path = tmp_path / "small.txt"
    path.write_text(SMALL)
    assert load_map(path) == parse_text(SMALL)
    assert load_map(str(path), cell_m=1.0).cell_m == 1.0


def test_load_map_refusals(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="did you mean 'office-120x75'") as info:
        load_map("office")
    assert "atrium-80x60" in str(info.value) and "toy" in str(info.value)
    with pytest.raises(MapError, match="no such file"):
        load_map(tmp_path / "missing.txt")
    with pytest.raises(MapError, match="no such file"):
        load_map(str(tmp_path / "plan.png"))
    with pytest.raises(ConfigError, match="own cell size"):
        load_map("toy", cell_m=0.25)
    (tmp_path / "s.txt").write_text(SMALL)
    with pytest.raises(ConfigError, match="'S' and 'T'"):
        load_map(tmp_path / "s.txt", start_m=(1.0, 1.0))
