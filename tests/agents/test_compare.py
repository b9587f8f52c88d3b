"""``rfseek compare``: every navigator against the oracle, through the real command line."""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from rfseek.cli._app import app
from rfseek.cli.compare import CompareCell, best_windows, compare_markdown, parse_list
from rfseek.engine import Summary
from rfseek.errors import ConfigError

runner = CliRunner()


def test_compare_command_writes_table_and_figure(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    args = ["compare", "--out", str(out), "--maps", "toy", "--agents",
            "bayes,gradient,q-varying", "--speeds-mps", "1,2", "--windows-s", "1",
            "--episodes", "3", "--t-max-s", "150"]  # fmt: skip
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    for name in ("compare.csv", "compare.md", "compare.png", "compare.pdf"):
        assert (out / name).stat().st_size > 0
    with (out / "compare.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3 * 2
    assert {r["agent"] for r in rows} == {"bayes", "gradient", "q-varying"}
    assert {"success_rate", "mean_ratio", "mean_metres_flown", "oracle_time_s", "wall_s"} <= set(
        rows[0]
    )
    assert "| toy | bayes | 1 | 1 |" in result.output
    assert (out / "compare.md").read_text().count("| toy |") == 6
    # Same seed, same table.
    again = runner.invoke(app, [*args[:2], str(tmp_path / "again"), *args[3:]])
    assert again.exit_code == 0
    with (tmp_path / "again" / "compare.csv").open() as fh:
        rows_again = list(csv.DictReader(fh))
    for a, b in zip(rows, rows_again, strict=True):
        assert float(a.pop("wall_s")) > 0.0
        b.pop("wall_s")
        assert a == b


def test_compare_command_refuses_bad_input(tmp_path: Path) -> None:
    bad_agent = runner.invoke(app, ["compare", "--out", str(tmp_path), "--agents", "bayse"])
    assert isinstance(bad_agent.exception, ConfigError)
    assert "bayes" in str(bad_agent.exception)
    bad_speed = runner.invoke(app, ["compare", "--out", str(tmp_path), "--speeds-mps", "1,x"])
    assert isinstance(bad_speed.exception, ConfigError)
    with pytest.raises(ConfigError, match="repeated"):
        parse_list("--maps", "toy,toy", number=False)
    with pytest.raises(ConfigError, match="> 0"):
        parse_list("--windows-s", "1,-2", number=True)


def _summary(median_s: float, success: float, mean_ratio: float) -> Summary:
    nan = math.nan
    return Summary(
        n=10, successes=round(10 * success), success_rate=success, success_ci_low=nan,
        success_ci_high=nan, mean_time_s=nan, mean_time_ci_low_s=nan, mean_time_ci_high_s=nan,
        median_time_s=median_s, median_time_ci_low_s=nan, median_time_ci_high_s=nan,
        oracle_time_s=10.0, mean_ratio=mean_ratio, median_ratio=nan, mean_metres_flown=1.0,
        mean_redraws=0.0,
    )  # fmt: skip


def test_best_window_is_the_smallest_censored_median() -> None:
    cell = CompareCell("m", "a", 1.0, 1.0, _summary(30.0, 1.0, 3.0))
    cells = [
        cell,
        dataclasses.replace(cell, window_s=2.0, summary=_summary(20.0, 0.9, 2.2)),
        # Fast when it succeeds, but most episodes fail: never the best.
        dataclasses.replace(cell, window_s=4.0, summary=_summary(math.inf, 0.2, 1.1)),
        dataclasses.replace(cell, speed_mps=2.0, summary=_summary(math.inf, 0.0, math.nan)),
    ]
    best = best_windows(cells)
    assert [(c.speed_mps, c.window_s) for c in best] == [(1.0, 2.0), (2.0, 1.0)]
    assert best[0].censored_median_ratio == 2.0
    table = compare_markdown(cells)
    assert "4 s: > T_max (20%)" in table and "| m | a | 2 | 1 | 0% (0/10) | > T_max | – |" in table


def test_run_compare_same_cells_on_processes_and_in_process() -> None:
    from rfseek.cli.compare import run_compare

    kwargs = {"episodes": 3, "seed": 4, "t_max_s": 120.0}
    args = (["toy"], ["gradient", "bayes", "q-varying"], [1.0], [0.5, 1.0])
    parallel = run_compare(*args, workers=2, **kwargs)  # type: ignore[arg-type]
    serial = run_compare(*args, workers=1, **kwargs)  # type: ignore[arg-type]
    assert [(c.agent, c.window_s) for c in parallel] == [(c.agent, c.window_s) for c in serial]
    for a, b in zip(parallel, serial, strict=True):
        np.testing.assert_equal(a.summary.as_dict(), b.summary.as_dict())  # NaN == NaN here
