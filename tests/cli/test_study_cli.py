"""``rfseek study robustness`` and the ``--source-m`` door of run, fly and compare."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from typer.testing import CliRunner

from rfseek.cli._app import app
from rfseek.errors import ConfigError, OutputError
from rfseek.experiments.config import validate_config

runner = CliRunner()
STUDY = ["study", "robustness", "--agents", "gradient", "--sources", "mid-aisle", "--walls",
         "none,heavy", "--sigmas-db", "0", "--episodes", "2", "--t-max-s", "60"]  # fmt: skip
IN_WALL = "38.25,10.25"  # a heavy wall cell of office-rooms-120x75


def test_study_command_writes_table_figure_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "study"
    result = runner.invoke(app, [*STUDY, "--out", str(out)])
    assert result.exit_code == 0, result.output
    for name in ("study.json", "robustness.csv", "robustness.md", "robustness-gradient.png"):
        assert (out / name).stat().st_size > 0
    assert "| gradient |" in result.output
    assert "2 comparisons run, 0 already stored" in result.output
    again = runner.invoke(app, [*STUDY, "--out", str(out), "--resume"])
    assert again.exit_code == 0, again.output
    assert "0 comparisons run, 2 already stored" in again.output
    refused = runner.invoke(app, [*STUDY, "--out", str(out)])
    assert isinstance(refused.exception, ConfigError) and "--resume" in str(refused.exception)


def test_study_command_refuses_a_foreign_out(tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "data.csv").write_text("x\n")
    result = runner.invoke(app, [*STUDY, "--out", str(out)])
    assert isinstance(result.exception, OutputError) and "data.csv" in str(result.exception)
    assert [p.name for p in out.iterdir()] == ["data.csv"]


@pytest.mark.parametrize(
    ("where", "message"),
    [("200,3", "not strictly inside the map"), (IN_WALL, "a wall cell"), ("1,2,3", "two numbers")],
)
def test_source_m_refused_outside_the_floor_or_in_a_wall(where: str, message: str) -> None:
    result = runner.invoke(
        app, ["run", "--map", "office-rooms-120x75", "--source-m", where, "--episodes", "1"]
    )
    assert isinstance(result.exception, ConfigError), result.output
    assert message in str(result.exception) and "--source-m" in str(result.exception)


def test_source_m_refused_by_compare_before_anything_is_written(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    result = runner.invoke(
        app, ["compare", "--out", str(out), "--maps", "office-rooms-120x75", "--agents",
              "gradient", "--speeds-mps", "2", "--windows-s", "1", "--episodes", "1",
              "--source-m", IN_WALL],
    )  # fmt: skip
    assert isinstance(result.exception, ConfigError) and "--source-m" in str(result.exception)
    assert not out.exists() or not any(out.iterdir())


def test_source_m_moves_the_source_and_the_oracle_follows(tmp_path: Path) -> None:
    rows = {}
    for where in (None, "60.25,25.25"):
        out = tmp_path / f"r{where is None}.csv"
        extra = [] if where is None else ["--source-m", where]
        result = runner.invoke(
            app, ["run", "--map", "office-rooms-120x75", "--agent", "gradient", "--episodes",
                  "1", "--t-max-s", "60", "--out", str(out), *extra],
        )  # fmt: skip
        assert result.exit_code == 0, result.output
        with out.open() as fh:
            rows[where] = next(csv.DictReader(fh))
    # oracle: 167 m to the built-in corner source, 71 m to the moved one (v = 1 m/s)
    assert float(rows[None]["oracle_time_s"]) > 150.0
    assert 60.0 < float(rows["60.25,25.25"]["oracle_time_s"]) < 80.0


def test_source_m_in_a_config_and_the_old_flag_still_answer() -> None:
    config = validate_config(
        {"episodes": 1, "speeds_mps": [1.0], "windows_s": [1.0], "navigators": [{"name": "bayes"}],
         "map": {"name": "toy", "source_m": [2.5, 2.5]}}
    )  # fmt: skip
    assert config.map.source_m == [2.5, 2.5]
    result = runner.invoke(app, ["run", "--help"])
    assert "--source-m" in result.output and "--source " in result.output
