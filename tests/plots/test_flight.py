"""``rfseek fly``: the flight figure, the animation and the epoch log."""

from __future__ import annotations

import csv
from pathlib import Path

from PIL import Image
from typer.testing import CliRunner

from rfseek.cli._app import app
from rfseek.cli.fly import FLIGHT_LOG_COLUMNS
from rfseek.errors import ConfigError

runner = CliRunner()


def test_fly_command_writes_figure_animation_and_log(tmp_path: Path) -> None:
    png, gif, log = tmp_path / "f.png", tmp_path / "f.gif", tmp_path / "f.csv"
    result = runner.invoke(
        app,
        ["fly", "--map", "toy", "--seed", "3", "--t-max-s", "120", "--out", str(png),
         "--animate", str(gif), "--log", str(log), "--pdf"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert png.stat().st_size > 10_000 and png.with_suffix(".pdf").exists()
    with Image.open(png) as im:
        assert im.size[0] > 1000
    with Image.open(gif) as im:
        assert 1 <= im.n_frames <= 60
    with log.open() as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == FLIGHT_LOG_COLUMNS
    epochs = len(rows) - 1
    assert f"({epochs} epochs" in result.output.replace("\n", " ")
    times = [float(r[1]) for r in rows[1:]]
    assert times == sorted(times) and times[-1] <= 120.0
    assert {int(r[FLIGHT_LOG_COLUMNS.index("state")]) for r in rows[1:]} <= set(range(1, 11))


def test_fly_command_refuses_bad_animation_suffix(tmp_path: Path) -> None:
    result = runner.invoke(app, ["fly", "--map", "toy", "--animate", str(tmp_path / "a.avi")])
    assert isinstance(result.exception, ConfigError)
    assert not (tmp_path / "a.avi").exists()


def test_fly_bayes_draws_its_posterior(tmp_path: Path) -> None:
    from rfseek.agents import make_agent
    from rfseek.engine import EpisodeSpec, run_one
    from rfseek.world import builtin_map

    spec = EpisodeSpec(plan=builtin_map("toy"), agent=make_agent("bayes"), t_max_s=120.0)
    _, trace = run_one(spec, 2)
    assert trace.belief is not None and trace.belief.shape[1] == 3
    assert abs(trace.belief[:, 2].sum() - 1.0) < 1e-9
    png = tmp_path / "bayes.png"
    result = runner.invoke(
        app, ["fly", "--map", "toy", "--agent", "bayes", "--seed", "2", "--t-max-s", "120",
              "--out", str(png)],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert png.stat().st_size > 10_000
