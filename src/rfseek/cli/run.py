"""``rfseek run``: a batch of episodes of one navigator, rows to CSV, a summary on screen.

The CSV is written as a sweep's cell file (``experiments/store.py``: booleans ``true`` /
``false``, floats that read back exactly); its parameters go to ``<out>.json`` beside it
(the ``RunConfig``), so ``rfseek.load(out)`` gives the cell's parameters as columns.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn
from rich.table import Table

from rfseek.engine import BatchResult, Summary, run_batch, summarize
from rfseek.errors import ConfigError
from rfseek.experiments.config import RunConfig
from rfseek.experiments.load import RUN_SIDECAR_KIND, run_sidecar
from rfseek.experiments.store import _csv_text as csv_text
from rfseek.outputs import atomic_write_text, check_outputs

from . import _options as o
from ._app import app
from ._outputs import ForceOpt
from ._team import (
    is_team,
    median_ci_text,
    team_config,
    team_spec,
    team_summary,
    team_table,
    write_team_parameters,
    write_team_rows,
)

if TYPE_CHECKING:
    from rfseek.engine import EpisodeSpec
    from rfseek.params import TeamConfig


def write_rows(result: BatchResult, path: Path) -> None:
    """Write per-episode rows as CSV, atomically, spelled as a cell file (``csv_text``)."""
    atomic_write_text(path, csv_text(result.columns, result.rows()))


def write_parameters(cfg: RunConfig, path: Path) -> None:
    """Write the run's parameters (its ``RunConfig``) as JSON, atomically."""
    from rfseek._version import __version__

    data = {"kind": RUN_SIDECAR_KIND, "rfseek": __version__, "config": cfg.model_dump(mode="json")}
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")


def summary_table(summary: Summary, title: str) -> Table:
    """A rich table of one cell's summary."""

    def fmt(v: float, unit: str = " s") -> str:
        return "> T_max" if v == float("inf") else f"{v:.1f}{unit}"

    table = Table(title=title, show_header=False)
    table.add_row(
        "success rate",
        f"{summary.success_rate:.1%} ({summary.successes}/{summary.n}; 95 % CI "
        f"{summary.success_ci_low:.1%}–{summary.success_ci_high:.1%})",
    )
    table.add_row(
        "mean time (successes)",
        f"{fmt(summary.mean_time_s)} (95 % CI {fmt(summary.mean_time_ci_low_s)}–"
        f"{fmt(summary.mean_time_ci_high_s)})",
    )
    table.add_row(
        "median time (all)",
        f"{fmt(summary.median_time_s)} "
        f"({median_ci_text(summary.median_time_ci_low_s, summary.median_time_ci_high_s)})",
    )
    table.add_row("oracle time", fmt(summary.oracle_time_s))
    table.add_row("mean ratio to oracle", f"{summary.mean_ratio:.2f}×")
    table.add_row("mean metres flown", fmt(summary.mean_metres_flown, " m"))
    return table


@app.command("run")
@o.episode_options()
def run_command(
    cfg: RunConfig,
    out: o.OutOpt = Path("results.csv"),
    workers: Annotated[
        int | None, typer.Option("--workers", help="Threads (default: all cores).")
    ] = None,
    force: ForceOpt = False,
    uavs: o.UavsOpt = 1,
    sources: o.SourcesOpt = 1,
    source_motion: o.SourceMotionOpt = "still",
    source_path: o.SourcePathOpt = None,
    readings: o.ReadingsOpt = "per-source",
    starts: o.StartsOpt = "entry",
) -> None:
    """Run a batch of episodes and write one CSV row per episode.

    With --uavs/--sources/--source-motion (docs/model.md §10): a batch of team missions, one
    CSV row per mission (each source's found time, each UAV's metres, the team oracle).

    Example: rfseek run --map toy --agent bayes --episodes 100 --out runs.csv

    Example: rfseek run --map office-120x75 --agent bayes --uavs 4 --sources 3 --out team.csv
    """
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}; or leave it out (all cores)")
    spec = cfg.build_spec()
    team = team_config(uavs, sources, source_motion, source_path, readings, starts)
    if is_team(team):
        _run_team(cfg, spec, team, out, workers, force)
        return
    check_outputs([("--out", out), ("--out", run_sidecar(out))], force=force)
    episodes, seed, agent = cfg.episodes, cfg.seed, cfg.navigator.name
    speed_mps, window_s = cfg.speed_mps, cfg.window_s
    console = Console()
    with Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    ) as bar:
        task = bar.add_task(f"{agent} on {spec.plan.name}", total=episodes)
        result = run_batch(
            spec, episodes, seed, workers=workers, progress=lambda k: bar.advance(task, k)
        )
    write_rows(result, out)
    write_parameters(cfg, run_sidecar(out))
    title = (
        f"{agent} · {spec.plan.name} · v = {speed_mps:g} m/s · T_S = {window_s:g} s · "
        f"{episodes} episodes"
    )
    console.print(summary_table(summarize(result), title))
    console.print(f"rows written to {out}, parameters to {run_sidecar(out)}")


def _bar(console: Console) -> Progress:
    return Progress(
        "[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
        TimeRemainingColumn(), console=console, transient=True,
    )  # fmt: skip


def _run_team(
    cfg: RunConfig, spec: EpisodeSpec, team: TeamConfig, out: Path, workers: int | None,
    force: bool,
) -> None:  # fmt: skip
    """``rfseek run`` with a team: missions instead of episodes (docs/model.md §10)."""
    from rfseek.engine.team import run_team_batch

    cell = team_spec(spec, team)  # every check before anything is written
    check_outputs([("--out", out), ("--out", run_sidecar(out))], force=force)
    console = Console()
    with _bar(console) as bar:
        task = bar.add_task(f"{cfg.navigator.name} team on {spec.plan.name}", total=cfg.episodes)
        result = run_team_batch(
            cell, cfg.episodes, cfg.seed, workers=workers, progress=lambda k: bar.advance(task, k)
        )
    write_team_rows(result, out)
    write_team_parameters(cfg.model_dump(mode="json"), team, run_sidecar(out))
    title = (
        f"{cfg.navigator.name} × {team.uavs} UAVs · {team.sources} sources "
        f"({team.source_motion}, {team.readings}) · {spec.plan.name} · v = {cfg.speed_mps:g} "
        f"m/s · T_S = {cfg.window_s:g} s · {cfg.episodes} missions"
    )
    console.print(team_table(team_summary(result), title))
    console.print(f"rows written to {out}, parameters to {run_sidecar(out)}")
