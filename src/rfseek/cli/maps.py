"""``rfseek map``: list, draw and export floor plans."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from rfseek.errors import ConfigError
from rfseek.world import (
    FloorPlan,
    builtin_map,
    builtin_names,
    load_map,
    save_text,
    shortest_flight,
)

from ._app import app

map_app = typer.Typer(
    help="Floor plans: list the built-ins, draw one, export one as a text grid.",
    no_args_is_help=True,
)
app.add_typer(map_app, name="map")

MapArg = Annotated[
    str, typer.Argument(help="Built-in map name, a .txt grid, or an image (dark = wall).")
]
CellOpt = Annotated[
    float | None,
    typer.Option(
        "--cell-m", help="Cell size [m]: overrides a .txt header; metres per pixel of an image."
    ),
]
StartOpt = Annotated[
    str | None, typer.Option("--start", help="Image maps: start 'x,y' [m] from the lower-left.")
]
SourceOpt = Annotated[
    str | None, typer.Option("--source", help="Image maps: source 'x,y' [m] from the lower-left.")
]
GoalOpt = Annotated[
    float, typer.Option("--goal-radius-m", help="Radius [m] of the oracle's goal disc.")
]


def _xy(option: str, value: str | None) -> tuple[float, float] | None:
    if value is None:
        return None
    parts = value.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return (float(parts[0]), float(parts[1]))
    except ValueError:
        raise ConfigError(
            f"{option} must be two numbers 'x,y' in metres, e.g. {option} 2.5,3.0; "
            f"got {value!r}"
        ) from None


def _load(
    name_or_file: str, cell_m: float | None, start: str | None, source: str | None
) -> FloorPlan:
    return load_map(
        name_or_file,
        cell_m=cell_m,
        start_m=_xy("--start", start),
        source_m=_xy("--source", source),
    )


def _fmt_xy(p: tuple[float, float]) -> str:
    return f"({p[0]:g}, {p[1]:g})"


def plan_row(plan: FloorPlan, goal_radius_m: float) -> list[str]:
    """Cells of the ``map list`` table for one plan."""
    ny, nx = plan.shape
    oracle = shortest_flight(plan, goal_radius_m)
    return [
        plan.name,
        f"{plan.width_m:g} × {plan.height_m:g}",
        f"{nx} × {ny}",
        f"{plan.cell_m:g}",
        f"{plan.free_fraction:.0%}",
        _fmt_xy(plan.start_m),
        _fmt_xy(plan.source_m),
        f"{oracle.length_m:.1f}",
    ]


@map_app.command("list")
def list_command(goal_radius_m: GoalOpt = 5.0) -> None:
    """List the built-in maps: size, cells, start, source and the oracle's path length."""
    table = Table(title=f"Built-in maps (oracle: shortest flight to within {goal_radius_m:g} m)")
    for header in ("name", "size [m]", "cells", "cell [m]", "free", "start [m]", "source [m]"):
        table.add_column(header)
    table.add_column("oracle [m]", justify="right")
    for name in builtin_names():
        table.add_row(*plan_row(builtin_map(name), goal_radius_m))
    Console().print(table)


@map_app.command("show")
def show_command(
    name_or_file: MapArg,
    out: Annotated[Path, typer.Option("--out", help="PNG file to write.")] = Path("map.png"),
    cell_m: CellOpt = None,
    start: StartOpt = None,
    source: SourceOpt = None,
    goal_radius_m: GoalOpt = 5.0,
    pdf: Annotated[bool, typer.Option("--pdf", help="Also write a PDF next to the PNG.")] = False,
) -> None:
    """Draw a map: walls, aisles, start, source, the oracle's path and a metre scale."""
    plan = _load(name_or_file, cell_m, start, source)
    oracle = shortest_flight(plan, goal_radius_m)
    from rfseek.plots.maps import save_floorplan

    written = save_floorplan(plan, out, oracle, pdf=pdf)
    Console().print(
        f"{plan.name}: oracle path {oracle.length_m:.1f} m; wrote "
        + ", ".join(str(p) for p in written)
    )


@map_app.command("export")
def export_command(
    name_or_file: MapArg,
    out: Annotated[Path, typer.Option("--out", help="Text grid file to write (.txt).")],
    cell_m: CellOpt = None,
    start: StartOpt = None,
    source: SourceOpt = None,
) -> None:
    """Write a map as a text grid ('#' wall, '.' free, 'S' start, 'T' source, north first)."""
    if out.suffix.lower() != ".txt":
        raise ConfigError(f"--out {out}: text grids are loaded by their .txt suffix; use one")
    plan = _load(name_or_file, cell_m, start, source)
    save_text(plan, out)
    Console().print(f"{plan.name}: wrote {out}")
