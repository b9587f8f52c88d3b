"""The sweep configs shipped in configs/ (the README's calibration rounds) stay loadable."""

from __future__ import annotations

from pathlib import Path

import pytest

from rfseek.experiments.config import load_config

CONFIGS = sorted(
    p
    for p in (Path(__file__).parents[2] / "configs").glob("*.toml")
    if not p.name.startswith("tune-")  # tune configs: tests/experiments/test_tune.py
)


def test_shipped_configs_exist() -> None:
    assert CONFIGS, "configs/ holds the calibration sweeps quoted in the README"


@pytest.mark.parametrize("path", CONFIGS, ids=[p.name for p in CONFIGS])
def test_shipped_config_loads(path: Path) -> None:
    config = load_config(path)
    episodes = 1000 if path.name == "calibration-round5.toml" else 300  # round 5: confirmation
    assert config.episodes == episodes and len(config.navigators) >= 2
