"""``rfseek map list | show | export`` through Typer's test runner, and one error end to end."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from rfseek.cli import main
from rfseek.cli._app import app
from rfseek.errors import ConfigError, MapError
from rfseek.world import builtin_map, builtin_names, load_text, shortest_flight

runner = CliRunner()


def test_map_list_shows_every_builtin_with_oracle_length() -> None:
    result = runner.invoke(app, ["map", "list"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    for name in builtin_names():
        assert name in result.output
    assert "120×75" in result.output and "240×150" in result.output
    assert "2.25, 2.25" in result.output and "117.75, 72.75" in result.output
    assert f"{shortest_flight(builtin_map('office-120x75')).length_m:.1f}" in result.output


def test_map_show_writes_png_and_pdf(tmp_path: Path) -> None:
    out = tmp_path / "figs" / "toy.png"
    result = runner.invoke(app, ["map", "show", "toy", "--out", str(out), "--pdf"])
    assert result.exit_code == 0, result.output
    with Image.open(out) as img:
        assert img.format == "PNG" and img.width > 400 and img.height > 200
    assert out.with_suffix(".pdf").read_bytes().startswith(b"%PDF")


def test_map_show_reads_text_and_image_files(tmp_path: Path) -> None:
    grid = tmp_path / "floor.txt"
    grid.write_text("#######\n#S...T#\n#######\n")
    result = runner.invoke(
        app, ["map", "show", str(grid), "--out", str(tmp_path / "a.png"), "--cell-m", "1"]
    )
    assert result.exit_code == 0, result.output
    lum = np.full((3, 7), 255, dtype=np.uint8)
    lum[0, :] = lum[-1, :] = lum[:, 0] = lum[:, -1] = 0
    image = tmp_path / "floor.png"
    Image.fromarray(lum, mode="L").save(image)
    args = ["map", "show", str(image), "--out", str(tmp_path / "b.png"), "--cell-m", "1"]
    result = runner.invoke(app, [*args, "--start", "1.5,1.5", "--source", "5.5,1.5"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "b.png").is_file()
    result = runner.invoke(app, [*args, "--start", "1.5", "--source", "5.5,1.5"])
    assert isinstance(result.exception, ConfigError) and "--start" in str(result.exception)


def test_map_export_round_trips(tmp_path: Path) -> None:
    out = tmp_path / "office.txt"
    result = runner.invoke(app, ["map", "export", "office-120x75", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert load_text(out) == builtin_map("office-120x75")
    result = runner.invoke(app, ["map", "export", "toy", "--out", str(tmp_path / "toy.map")])
    assert isinstance(result.exception, ConfigError)


def test_map_show_bad_file_raises_map_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text("; cell_m: 0.5\n#####\n#S.T#\n#?###\n")
    result = runner.invoke(app, ["map", "show", str(bad), "--out", str(tmp_path / "x.png")])
    assert result.exit_code != 0
    assert isinstance(result.exception, MapError)
    assert str(bad) in str(result.exception) and "line 4, column 2" in str(result.exception)
    assert not (tmp_path / "x.png").exists()
    result = runner.invoke(app, ["map", "show", "offce-120x75"])
    assert isinstance(result.exception, ConfigError) and "office-120x75" in str(result.exception)


def test_map_bad_file_end_to_end_exits_2_with_message(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "ragged.txt"
    bad.write_text("; cell_m: 0.5\n#####\n#S.T#\n####\n")
    monkeypatch.setattr(
        sys, "argv", ["rfseek", "map", "show", str(bad), "--out", str(tmp_path / "x.png")]
    )
    monkeypatch.setenv("COLUMNS", "400")
    with pytest.raises(SystemExit) as info:
        main()
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "error:" in err and "line 4" in err and "same width" in err
    assert "Traceback" not in err
