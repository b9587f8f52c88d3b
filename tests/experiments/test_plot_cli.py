"""``rfseek plot DIR``: a finished sweep's figures and reports, redrawn from its tables alone."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import tomli_w
from typer.testing import CliRunner

from rfseek.cli._app import app
from rfseek.errors import ConfigError
from rfseek.experiments import SweepStore
from rfseek.experiments.reproduce import reproduce

from .conftest import tiny_config, tiny_dict

runner = CliRunner()
SWEEP_FIGURES = ("convergence_q-varying", "convergence_q-fixed-alpha1")


def _stamps(folder: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in sorted((folder / "cells").glob("*.csv"))}


@pytest.fixture(scope="module")
def swept(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny sweep run by ``rfseek sweep``, which writes its figures and report.html too."""
    root = tmp_path_factory.mktemp("plot")
    cfg = root / "tiny.toml"
    cfg.write_text(tomli_w.dumps(tiny_dict(episodes=3)))
    out = root / "sweep"
    result = runner.invoke(app, ["sweep", str(cfg), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "report.html" in result.output
    return out


def test_plot_cli_redraws_a_sweep_without_running_an_episode(swept: Path) -> None:
    for stem in SWEEP_FIGURES:
        assert (swept / "figures" / f"{stem}.png").is_file()
    assert (swept / "report.html").is_file() and not (swept / "report.md").exists()
    stamps, summary = _stamps(swept), (swept / "summary.csv").read_bytes()
    assert len(stamps) == 8
    shutil.rmtree(swept / "figures")
    (swept / "report.html").unlink()
    (swept / "summary.csv").unlink()  # rebuilt from the stored cells, identically
    result = runner.invoke(app, ["plot", str(swept)])
    assert result.exit_code == 0, result.output
    for stem in SWEEP_FIGURES:
        for suffix in (".png", ".pdf"):
            path = swept / "figures" / f"{stem}{suffix}"
            assert path.is_file() and path.stat().st_size > 1000, path
    assert (swept / "report.html").stat().st_size > 10_000
    assert "report.html" in result.output
    assert _stamps(swept) == stamps  # no cell was rerun
    assert (swept / "summary.csv").read_bytes() == summary


def test_plot_cli_redraws_a_reproduction_with_its_markdown_report(tmp_path: Path) -> None:
    out = tmp_path / "repro"
    first = reproduce(tiny_config(episodes=2), out)
    stamps = _stamps(out)
    for path in [*first, out / "report.md"]:
        path.unlink(missing_ok=True)
    result = runner.invoke(app, ["plot", str(out)])
    assert result.exit_code == 0, result.output
    assert all(p.is_file() for p in first)
    for name in ("fig2_rss.png", "fig4a_q-varying.pdf", "fig4b_q-fixed-alpha1.png"):
        assert (out / "figures" / name).is_file()
    page = (out / "report.html").read_text(encoding="utf-8")
    assert page.count('<tr class="claim"') == 5 and "### Claim" in (out / "report.md").read_text()
    assert _stamps(out) == stamps


def test_plot_cli_refuses_a_folder_that_is_not_a_finished_sweep(tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    result = runner.invoke(app, ["plot", str(empty)])
    assert isinstance(result.exception, ConfigError)
    assert str(empty) in str(result.exception) and "not a sweep folder" in str(result.exception)
    assert "rfseek sweep" in str(result.exception)
    missing = runner.invoke(app, ["plot", str(tmp_path / "nowhere")])
    assert isinstance(missing.exception, ConfigError) and "no such folder" in str(missing.exception)
    started = tmp_path / "started"
    SweepStore.open(started, tiny_config(), resume=False)  # config, manifest, no cells
    result = runner.invoke(app, ["plot", str(started)])
    assert isinstance(result.exception, ConfigError)
    assert "no finished cells" in str(result.exception) and "--resume" in str(result.exception)
    assert not (started / "report.html").exists() and not (started / "figures").exists()
