"""Experiments: sweep configs and presets, the result store, sweeps, and the paper's figures."""

from .config import (
    Cell,
    SweepConfig,
    build_cells,
    cell_id,
    cell_stream,
    config_differences,
    dumps_config,
    load_config,
    loads_config,
    validate_config,
)
from .presets import paper_preset, preset, preset_names, quick_preset
from .store import CellSummary, SweepStore, read_summary
from .sweep import SweepOutcome, run_sweep

__all__ = [
    "Cell",
    "CellSummary",
    "SweepConfig",
    "SweepOutcome",
    "SweepStore",
    "build_cells",
    "cell_id",
    "cell_stream",
    "config_differences",
    "dumps_config",
    "load_config",
    "loads_config",
    "paper_preset",
    "preset",
    "preset_names",
    "quick_preset",
    "read_summary",
    "run_sweep",
    "validate_config",
]
