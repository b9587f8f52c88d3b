"""Tiny sweeps on the toy map: seconds, not minutes."""

from __future__ import annotations

from typing import Any

import pytest

from rfseek.experiments import SweepConfig, validate_config


def tiny_dict(**changes: Any) -> dict[str, Any]:
    """A 2 × 2 × 2-cell sweep on the toy map, 6 episodes a cell, T_max = 300 s."""
    data: dict[str, Any] = {
        "name": "tiny",
        "episodes": 6,
        "seed": 11,
        "speeds_mps": [1.0, 2.0],
        "windows_s": [0.5, 1.0],
        "map": {"name": "toy"},
        "episode": {"t_max_s": 300.0},
        "navigators": [
            {"name": "q-varying"},
            {"name": "q-fixed", "label": "q-fixed-alpha1", "alpha": 1.0},
        ],
    }
    data.update(changes)
    return data


def tiny_config(**changes: Any) -> SweepConfig:
    return validate_config(tiny_dict(**changes))


@pytest.fixture
def tiny() -> SweepConfig:
    return tiny_config()
