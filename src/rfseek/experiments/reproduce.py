"""``rfseek reproduce``: the paper's sweep, its figures and a report that judges its claims.

``reproduce`` runs the preset into a result folder (resuming whatever is stored there) and
then calls ``redraw``, which rebuilds every figure and ``report.md`` from the folder alone
(``config.toml`` and ``summary.csv``), without running an episode. Written into the folder:

- ``figures/fig2_rss.{png,pdf}``: RSS traces for the sweep's speeds (the paper's Fig. 2),
  regenerated from the stored channel settings and root seed;
- ``figures/fig4<letter>_<navigator>.{png,pdf}``: convergence time against T_S, one figure
  per navigator in config order (a: varying α, b: fixed α = 1, c: single state);
- ``report.md``: the settings (paper's or *assumed*), the table behind each figure, and the
  five claims of docs/model.md §6 with their verdicts and the numbers that decide them
  (laid out by ``templates/report.md.j2`` from ``report_view.build_view``'s records).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .config import SweepConfig, config_differences, loads_config
from .presets import preset
from .provenance import (
    PROVENANCE,
    NavigatorRow,
    SettingRow,
    manifest_line,
    navigator_rows,
    setting_rows,
)
from .report_render import render_markdown
from .report_view import (
    FIG2_DURATION_S,
    FIG2_FILE,
    FIG2_START_DISTANCE_M,
    FIGURES_DIR,
    LOW_SUCCESS,
    Fig4Target,
    build_view,
    cell_note,
    fig4_targets,
    ratio_text,
    time_text,
)
from .store import CONFIG_FILE, MANIFEST_FILE, CellSummary, atomic_write_text, read_summary
from .sweep import SweepMonitor, run_sweep
from .traces import floor_flight_traces, floor_has_site, straight_flight_traces

__all__ = [  # the report's pieces are re-exported from provenance and report_view
    "FIG2_DURATION_S",
    "FIG2_FILE",
    "FIG2_START_DISTANCE_M",
    "FIGURES_DIR",
    "LOW_SUCCESS",
    "PROVENANCE",
    "REPORT_FILE",
    "Fig4Target",
    "NavigatorRow",
    "SettingRow",
    "cell_note",
    "fig4_targets",
    "is_reproduction",
    "manifest_line",
    "mark_reproduction",
    "navigator_rows",
    "ratio_text",
    "redraw",
    "reproduce",
    "reproduce_config",
    "setting_rows",
    "time_text",
]

REPORT_FILE = "report.md"
REPORT_KEY, REPRODUCE_KIND = "report", "reproduce"  # the manifest's mark of a reproduction


def reproduce_config(
    preset_name: str = "paper", *, episodes: int | None = None, t_max_s: float | None = None
) -> SweepConfig:
    """The preset, with episodes per cell and T_max optionally overridden (checked)."""
    config = preset(preset_name)
    changes: dict[str, Any] = {}
    if episodes is not None:
        changes["episodes"] = episodes
    if t_max_s is not None:
        changes["episode.t_max_s"] = t_max_s
    return config.with_changes(changes) if changes else config


def reproduce(
    config: SweepConfig,
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    monitor: SweepMonitor | None = None,
    on_warning: Callable[[str], None] | None = None,
) -> list[Path]:
    """Run (or resume) the sweep into ``out``, then write the figures and the report.

    The folder is marked as a reproduction in its manifest (also when interrupted), so that
    ``rfseek plot`` redraws it with the claims. Damaged cell files are reported through
    ``on_warning`` and run again.
    """
    try:
        run_sweep(config, out, resume=True, workers=workers, monitor=monitor, on_warning=on_warning)
    except KeyboardInterrupt:
        mark_reproduction(out, config)
        raise
    mark_reproduction(out, config)
    return redraw(out)


def mark_reproduction(root: str | os.PathLike[str], config: SweepConfig) -> None:
    """Record ``"report": "reproduce"`` in the manifest of a folder that holds ``config``."""
    folder = Path(root)
    try:
        stored = loads_config((folder / CONFIG_FILE).read_bytes(), source=CONFIG_FILE)
        manifest = json.loads((folder / MANIFEST_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return  # the sweep never opened its store: nothing to mark
    if config_differences(stored, config) or not isinstance(manifest, dict):
        return
    if manifest.get(REPORT_KEY) != REPRODUCE_KIND:
        manifest[REPORT_KEY] = REPRODUCE_KIND
        atomic_write_text(folder / MANIFEST_FILE, json.dumps(manifest, indent=2) + "\n")


def is_reproduction(root: str | os.PathLike[str]) -> bool:
    """Whether ``reproduce`` made the folder: its manifest's mark, or an earlier ``report.md``."""
    folder = Path(root)
    try:
        manifest = json.loads((folder / MANIFEST_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        manifest = {}
    marked = isinstance(manifest, dict) and manifest.get(REPORT_KEY) == REPRODUCE_KIND
    return marked or (folder / REPORT_FILE).is_file()


def redraw(root: str | os.PathLike[str]) -> list[Path]:
    """Re-make every figure and ``report.md`` from a sweep folder, without running episodes."""
    folder = Path(root)
    config = loads_config((folder / CONFIG_FILE).read_bytes(), source=str(folder / CONFIG_FILE))
    rows = read_summary(folder)
    written = _fig2(config, folder / FIGURES_DIR / FIG2_FILE)
    for target in fig4_targets(config, rows, folder):
        mine = [r for r in rows if r.navigator == target.label]
        written.extend(_fig4(config, mine, target.letter, target.png))
    report = folder / REPORT_FILE
    view = build_view(folder, config, rows, reproduction=True)
    atomic_write_text(report, render_markdown(view))
    written.append(report)
    return written


def _fig2(config: SweepConfig, path: Path) -> list[Path]:
    from rfseek.plots.rss import rss_trace_figure
    from rfseek.plots.style import save_figure

    from .config_schema import _load_plan

    channel = config.channel.build()
    plan = _load_plan(config.map)
    n_samples = max(1, round(FIG2_DURATION_S * channel.sample_rate_hz))
    if floor_has_site(plan, channel):  # the preset's building: its walls, shadowing, LOS mixture
        panels = floor_flight_traces(
            plan, channel, config.speeds_mps, seed=config.seed,
            start_distance_m=FIG2_START_DISTANCE_M, n_samples=n_samples,
        )  # fmt: skip
        title = (
            f"Fig. 2 — RSS along a straight line toward the source on {plan.name} from "
            f"{FIG2_START_DISTANCE_M:g} m ({config.channel.pathloss}, walls, shadowing)"
        )
    else:
        panels = straight_flight_traces(
            channel, config.speeds_mps, seed=config.seed,
            start_distance_m=FIG2_START_DISTANCE_M, n_samples=n_samples,
        )  # fmt: skip
        title = (
            f"Fig. 2 — RSS along a straight flight toward the source from "
            f"{FIG2_START_DISTANCE_M:g} m ({config.channel.pathloss}, {config.channel.domain} "
            f"{config.channel.generator} fading)"
        )
    fig = rss_trace_figure(panels, p_tx_dbm=config.channel.p_tx_dbm, title=title)
    return save_figure(fig, path, pdf=True)


def _fig4(config: SweepConfig, rows: Sequence[CellSummary], letter: str, path: Path) -> list[Path]:
    from rfseek.plots.experiments import convergence_figure
    from rfseek.plots.style import save_figure

    title = f"Fig. 4{letter} — {rows[0].navigator} on {config.map.name}"
    fig = convergence_figure(
        rows, t_max_s=config.episode.t_max_s, title=title, low_success=LOW_SUCCESS
    )
    return save_figure(fig, path, pdf=True)
