"""Built-in sweeps: the paper's Fig. 4 (docs/model.md §6), a quick one of the same shape, and the
calibration study of the assumed learner parameters (``rfseek.experiments.calibration``)."""

from __future__ import annotations

import difflib
from collections.abc import Callable

from rfseek.errors import ConfigError

from .calibration import CALIBRATION_EPISODES, CALIBRATION_WINDOWS_S, calibration_navigators
from .config import SweepConfig, validate_config

__all__ = [
    "PAPER_EPISODES",
    "PAPER_SPEEDS_MPS",
    "PAPER_WINDOWS_S",
    "QUICK_EPISODES",
    "calibration_preset",
    "paper_preset",
    "preset",
    "preset_names",
    "quick_preset",
    "realistic_preset",
]

PAPER_SPEEDS_MPS = (1.0, 2.0, 4.0)  # [m/s] *assumed* (docs/model.md §6)
PAPER_WINDOWS_S = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0)  # [s] *assumed* (docs/model.md §6)
PAPER_EPISODES = 1000  # per point, the paper's
QUICK_EPISODES = 100  # per point: the quick sweep takes 30–60 s on 2 cores

# Fig. 4a, 4b, 4c in that order (docs/model.md §6).
PAPER_NAVIGATORS: tuple[dict[str, object], ...] = (
    {"name": "q-varying", "label": "q-varying"},
    {"name": "q-fixed", "label": "q-fixed-alpha1", "learning_rate": "fixed", "alpha": 1.0},
    {"name": "single-state", "label": "single-state"},
)


def paper_preset() -> SweepConfig:
    """The paper preset: Fig. 4a–c, 3 speeds × 7 windows × 1000 episodes on office-120x75."""
    return validate_config(
        {
            "name": "paper",
            "episodes": PAPER_EPISODES,
            "seed": 0,
            "speeds_mps": list(PAPER_SPEEDS_MPS),
            "windows_s": list(PAPER_WINDOWS_S),
            "map": {"name": "office-120x75"},
            "navigators": [dict(n) for n in PAPER_NAVIGATORS],
        },
        source="preset paper",
    )


def quick_preset() -> SweepConfig:
    """The paper preset with few episodes per cell: the same grid, in about a minute."""
    return paper_preset().with_changes({"name": "quick", "episodes": QUICK_EPISODES})


def realistic_preset() -> SweepConfig:
    """The paper's sweep in a real building: Fig. 4a–c re-judged (docs/model.md §9.8).

    - ``office-rooms-120x75``: the paper's outline and aisles, its blocks made real rooms
      (heavy corridor walls, light partitions, glass fronts, doors).
    - ``3gpp-38.901-inh``: 3GPP TR 38.901 InH-Office (Table 7.4.1-1), LOS decided by the map
      (no wall on the straight line), NLOS = max(PL_LOS, PL'_NLOS). Chosen over the
      multi-wall models because their Σ k·L over the straight line counts every partition of
      a floor of rooms (22 walls between start and source): −190 dBm and below at the far
      aisles, where measurements sit at the InH NLOS level; InH-Office is fitted to office
      measurements of exactly such floors, walls included.
    - Shadowing per condition from the standard (Table 7.5-6): σ = 3 dB (LOS) / 8.03 dB
      (NLOS), d_corr = 10 m / 6 m, correlated over the floor; Rician K = 7 dB in LOS,
      Rayleigh in NLOS.
    - Success is physical: a sample within r_v = 5 m of the victim (the radius rule), since
      under walls and shadowing "P̄ above −40 dBm" no longer means "near the source".
    - No receiver sensitivity (``--sensitivity-dbm`` adds one, docs/model.md §3.3, §9.8:
      only ``bayes-robust`` treats lost samples as censored so far, and every realistic table
      is measured without one, so the preset keeps none).
    Speeds, windows, navigators and episodes are the paper preset's (*assumed* there).
    """
    return paper_preset().with_changes(
        {
            "name": "realistic",
            "map": {"name": "office-rooms-120x75"},
            "channel": {"pathloss": "3gpp-38.901-inh"},
            "episode": {"success": "radius"},
        }
    )


def calibration_preset() -> SweepConfig:
    """13 settings × 3 speeds × 2 windows × 300 episodes on the paper preset's world."""
    return validate_config(
        {
            "name": "calibration",
            "episodes": CALIBRATION_EPISODES,
            "seed": 0,
            "speeds_mps": list(PAPER_SPEEDS_MPS),
            "windows_s": list(CALIBRATION_WINDOWS_S),
            "map": {"name": "office-120x75"},
            "navigators": calibration_navigators(),
        },
        source="preset calibration",
    )


_PRESETS: dict[str, Callable[[], SweepConfig]] = {
    "paper": paper_preset,
    "quick": quick_preset,
    "realistic": realistic_preset,
    "calibration": calibration_preset,
}


def preset_names() -> tuple[str, ...]:
    """Names of the built-in sweeps."""
    return tuple(_PRESETS)


def preset(name: str) -> SweepConfig:
    """A built-in sweep by name."""
    if name not in _PRESETS:
        close = difflib.get_close_matches(name, _PRESETS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(f"unknown preset {name!r}{hint} (choose from {', '.join(_PRESETS)})")
    return _PRESETS[name]()
