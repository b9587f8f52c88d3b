"""``rfseek export``: a stored result as Parquet or CSV, through the real entry point."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import pandas as pd
import pytest

import rfseek
from rfseek.experiments import run_sweep

from ..experiments.conftest import tiny_config
from ._main_runner import assert_one_line_error, run_main


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("export") / "sweep"
    cfg = tiny_config(episodes=5, speeds_mps=[1.0], windows_s=[0.5, 1.0],
                      episode={"t_max_s": 60.0})  # fmt: skip
    run_sweep(cfg, out, workers=1)
    return out


def test_export_parquet_keeps_every_row_and_dtype(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "t.parquet"
    outcome = run_main(["export", str(sweep), "--format", "parquet", "--out", str(out)])
    assert outcome.code == 0, outcome.text
    assert "20 rows" in outcome.out
    back = pd.read_parquet(out)
    frame = rfseek.load(sweep)
    pd.testing.assert_frame_equal(back, frame, check_dtype=False)  # str vs large_string
    for column in ("success", "censored", "episode", "time_s", "seed", "los_fading"):
        assert back[column].dtype == frame[column].dtype, column


def test_export_csv_is_spelled_as_the_cell_files(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "t.csv"
    outcome = run_main(["export", str(sweep), "--out", str(out)])  # format from the suffix
    assert outcome.code == 0, outcome.text
    text = out.read_text(encoding="utf-8")
    assert "\r" not in text
    rows = list(csv.DictReader(text.splitlines()))
    frame = rfseek.load(sweep)
    assert len(rows) == len(frame) and list(rows[0]) == list(frame.columns)
    assert {r["success"] for r in rows} == {"true", "false"}  # both occur in this sweep
    assert {r["los_fading"] for r in rows} == {"true"}
    assert {r["censored"] for r in rows} == {"true", "false"}
    cell = (sweep / "cells" / f"{rows[0]['cell_id']}.csv").read_text().splitlines()
    header = cell[0].split(",")
    first = next(csv.DictReader(cell))
    assert [rows[0][c] for c in header] == [first[c] for c in header]  # field for field
    assert rows[0]["radio_map"] == "" and rows[0]["ref_loss_db"] == "nan"


def test_export_summary_table(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "s.csv"
    outcome = run_main(["export", str(sweep), "--table", "summary", "--out", str(out)])
    assert outcome.code == 0, outcome.text
    table = pd.read_csv(out)
    assert len(table) == 4 and {"median_time_s", "success_rate", "cell_id"} <= set(table.columns)


def test_export_refuses_to_overwrite_without_force(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "t.csv"
    out.write_text("mine\n")
    line = assert_one_line_error(run_main(["export", str(sweep), "--out", str(out)]))
    assert "--force" in line and out.read_text() == "mine\n"
    assert run_main(["export", str(sweep), "--out", str(out), "--force"]).code == 0
    assert out.read_text().startswith("cell_id,")


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--format", "xml"], ["'parquet'", "'csv'"]),
        (["--table", "rows"], ["'episodes'", "'summary'"]),
    ],
)
def test_export_wrong_choice_is_one_line_listing_the_choices(
    sweep: Path, tmp_path: Path, args: list[str], words: list[str]
) -> None:
    out = tmp_path / "t.csv"
    line = assert_one_line_error(run_main(["export", str(sweep), *args, "--out", str(out)]))
    assert all(w in line for w in words) and "rfseek export --help" in line
    assert not out.exists()


def test_export_unknown_suffix_and_foreign_folder_are_one_line(sweep: Path, tmp_path: Path) -> None:
    line = assert_one_line_error(run_main(["export", str(sweep), "--out", str(tmp_path / "t")]))
    assert "--format" in line
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine\n")
    out = tmp_path / "a.csv"
    line = assert_one_line_error(run_main(["export", str(foreign), "--out", str(out)]))
    assert "not an rfseek result" in line and not out.exists()


@pytest.mark.parametrize(("module", "fmt"), [("pandas", "csv"), ("pyarrow", "parquet")])
def test_export_without_the_data_extra_names_it_and_writes_nothing(
    sweep: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, module: str, fmt: str
) -> None:
    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    out = tmp_path / f"t.{fmt}"
    line = assert_one_line_error(run_main(["export", str(sweep), "--out", str(out)]))
    assert "pip install 'rfseek[data]'" in line and module in line
    assert not out.exists()


def test_export_refuses_to_write_inside_the_result_it_reads(sweep: Path) -> None:
    before = sorted(p.name for p in sweep.iterdir())
    out = sweep / "table.csv"
    line = assert_one_line_error(run_main(["export", str(sweep), "--out", str(out)]))
    assert "inside the result" in line
    assert sorted(p.name for p in sweep.iterdir()) == before
