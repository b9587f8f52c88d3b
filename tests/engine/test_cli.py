"""``rfseek run`` and ``rfseek bench`` through the real command line."""

from __future__ import annotations

import csv
from pathlib import Path

from typer.testing import CliRunner

from rfseek.cli._app import app
from rfseek.engine import RESULT_COLUMNS
from rfseek.errors import ConfigError, MapError

runner = CliRunner()


def test_run_command_writes_rows_and_summary(tmp_path: Path) -> None:
    out = tmp_path / "sub" / "results.csv"
    args = ["run", "--map", "toy", "--episodes", "6", "--seed", "3", "--window-s", "0.5"]
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "success rate" in result.output and "oracle" in result.output
    with out.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6 and tuple(rows[0]) == RESULT_COLUMNS
    assert [int(r["episode"]) for r in rows] == list(range(6))
    # Same seed, same rows.
    again = tmp_path / "again.csv"
    runner.invoke(app, [*args, "--out", str(again)])
    assert again.read_text() == out.read_text()


def test_run_command_refuses_bad_input(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    bad_speed = runner.invoke(app, ["run", "--map", "toy", "--speed-mps", "-1", "--out", str(out)])
    assert isinstance(bad_speed.exception, ConfigError)
    assert "speed_mps" in str(bad_speed.exception)
    bad_agent = runner.invoke(app, ["run", "--map", "toy", "--agent", "q-varyin"])
    assert isinstance(bad_agent.exception, ConfigError)
    assert "q-varying" in str(bad_agent.exception)
    missing = runner.invoke(app, ["run", "--map", str(tmp_path / "nope.txt")])
    assert isinstance(missing.exception, (MapError, ConfigError))
    assert not out.exists()


def test_bench_command_reports_throughput() -> None:
    result = runner.invoke(app, ["bench", "--episodes", "1", "--map", "toy"])
    assert result.exit_code == 0, result.output
    assert "RSS samples/s" in result.output and "machine" in result.output


def test_help_texts_keep_their_units() -> None:
    # Units such as [m/s] are plain text, not rich markup to be swallowed.
    result = runner.invoke(app, ["run", "--help"])
    assert result.exit_code == 0
    assert "[m/s]" in result.output and "[m]" in result.output
