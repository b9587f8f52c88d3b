"""Test helpers (not a conftest): the example navigator package on the path, and installed
navigators made from a temporary ``*.dist-info`` folder, as pip would leave them."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from rfseek.agents.plugins import ENTRY_POINT_GROUP, refresh_plugins

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "my_navigator"  # the folder that holds the package my_navigator
EXAMPLE_SPEC = "my_navigator.agent:make"


def example_entry_points() -> dict[str, str]:
    """The ``rfseek.navigators`` entry points the example's pyproject.toml declares."""
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    return dict(project["entry-points"][ENTRY_POINT_GROUP])


def install_dist_info(
    site: Path, dist: str, entry_points: dict[str, str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A distribution ``dist`` with these navigators, found on ``sys.path`` from now on."""
    info = site / f"{dist.replace('-', '_')}-0.1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1.0\n")
    lines = [f"[{ENTRY_POINT_GROUP}]", *(f"{k} = {v}" for k, v in entry_points.items())]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")
    monkeypatch.syspath_prepend(str(site))
    refresh_plugins()


def install_example(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The example package importable and installed (its entry points); returns the site."""
    monkeypatch.syspath_prepend(str(EXAMPLE))
    site = tmp_path / "site"
    install_dist_info(site, "my-navigator", example_entry_points(), monkeypatch)
    return site
