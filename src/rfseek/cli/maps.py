"""``rfseek map``: list, draw and export floor plans."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich import box
from rich.console import Console
from rich.table import Table

from rfseek.errors import ConfigError
from rfseek.experiments.config import RunConfig
from rfseek.outputs import atomic_write_text, check_outputs
from rfseek.world import (
    FloorPlan,
    builtin_map,
    builtin_names,
    export_text,
    shortest_flight,
)

from ._app import app
from ._options import (
    EPISODE_OPTIONS,
    CellOpt,
    MapArg,
    SourceOpt,
    StartOpt,
    episode_options,
    load_plan,
)
from ._outputs import ForceOpt

# The channel options of the schema (``--pathloss``, ``--shadowing-db``, …) for ``map show``
# (not the receiver's sensitivity: the map shows the mean power, not what a receiver hears).
CHANNEL_OPTIONS = tuple(
    opt.path for opt in EPISODE_OPTIONS
    if opt.path.startswith("channel.") and opt.path != "channel.sensitivity_dbm"
)  # fmt: skip

map_app = typer.Typer(
    help="Floor plans: list the built-ins, draw one, export one as a text grid.\n\n"
    "Example: rfseek map show toy --out toy.png",
    no_args_is_help=True,
)
app.add_typer(map_app, name="map")

GoalOpt = Annotated[
    float, typer.Option("--goal-radius-m", help="Radius [m] of the oracle's goal disc.")
]


def _fmt_xy(p: tuple[float, float]) -> str:
    return f"{p[0]:g}, {p[1]:g}"


def plan_row(plan: FloorPlan, goal_radius_m: float) -> list[str]:
    """Cells of the ``map list`` table for one plan."""
    ny, nx = plan.shape
    oracle = shortest_flight(plan, goal_radius_m)
    return [
        plan.name,
        f"{plan.width_m:g}×{plan.height_m:g}",
        f"{nx}×{ny}",
        f"{plan.cell_m:g}",
        _fmt_xy(plan.start_m),
        _fmt_xy(plan.source_m),
        f"{oracle.length_m:.1f}",
    ]


@map_app.command("list")
def list_command(goal_radius_m: GoalOpt = 5.0) -> None:
    """List the built-in maps: size, cells, start, source and the oracle's path length.

    Example: rfseek map list
    """
    table = Table(
        title="Built-in maps (lengths in metres)",
        caption=f"oracle: length of the shortest flight to within {goal_radius_m:g} m of the "
        f"source; start, source: (x, y)",
        box=box.SIMPLE_HEAD,
        pad_edge=False,
    )
    for header in ("name", "size", "cells", "cell", "start", "source"):
        table.add_column(header, no_wrap=True)
    table.add_column("oracle", justify="right", no_wrap=True)
    for name in builtin_names():
        table.add_row(*plan_row(builtin_map(name), goal_radius_m))
    Console().print(table)


@map_app.command("show")
@episode_options(CHANNEL_OPTIONS)
def show_command(
    cfg: RunConfig,
    name_or_file: MapArg,
    out: Annotated[Path, typer.Option("--out", help="PNG file to write.")] = Path("map.png"),
    cell_m: CellOpt = None,
    start: StartOpt = None,
    source: SourceOpt = None,
    goal_radius_m: GoalOpt = 5.0,
    pdf: Annotated[bool, typer.Option("--pdf", help="Also write a PDF next to the PNG.")] = False,
    radio: Annotated[
        bool,
        typer.Option(
            "--radio", help="Draw the mean RSS over the floor (the channel options apply)."
        ),
    ] = False,
    csv: Annotated[
        Path | None,
        typer.Option("--csv", help="With --radio: one row per free cell (x_m, y_m, …)."),
    ] = None,
    shadowing_seed: Annotated[
        int | None,
        typer.Option(
            "--shadowing-seed", min=0, help="With --radio: draw one shadowing realisation."
        ),
    ] = None,
    force: ForceOpt = False,
) -> None:
    """Draw a map: walls, aisles, start, source, the oracle's path and a metre scale; or,
    with --radio, the mean received power over the floor with the walls drawn.

    Example: rfseek map show office-120x75 --out map.png
    """
    plan = load_plan(name_or_file, cell_m, start, source)
    if not radio and (csv is not None or shadowing_seed is not None):
        raise ConfigError("--csv and --shadowing-seed go with --radio; add --radio")
    check_outputs(
        [("--out", out), ("--pdf", out.with_suffix(".pdf") if pdf else None), ("--csv", csv)],
        force=force,
    )
    if radio:
        _show_radio(plan, cfg, out, pdf=pdf, csv=csv, shadowing_seed=shadowing_seed)
        return
    oracle = shortest_flight(plan, goal_radius_m)
    from rfseek.plots.maps import save_floorplan

    written = save_floorplan(plan, out, oracle, pdf=pdf)
    Console().print(
        f"{plan.name}: oracle path {oracle.length_m:.1f} m; wrote "
        + ", ".join(str(p) for p in written)
    )


def _show_radio(
    plan: FloorPlan,
    cfg: RunConfig,
    out: Path,
    *,
    pdf: bool,
    csv: Path | None,
    shadowing_seed: int | None,
) -> None:
    """The coverage figure (and CSV) of ``cfg``'s channel on ``plan``."""
    import numpy as np

    from rfseek.engine.site import Coverage, coverage
    from rfseek.plots.coverage import coverage_figure
    from rfseek.plots.style import save_figure

    channel = cfg.channel.build()
    rng = None if shadowing_seed is None else np.random.default_rng(shadowing_seed)
    cov = coverage(plan, channel, rng)
    draw = "" if rng is None else f", shadowing draw {shadowing_seed}"
    title = f"{plan.name}: mean RSS, {cfg.channel.pathloss}, P_tx {channel.p_tx_dbm:g} dBm{draw}"
    written = save_figure(coverage_figure(plan, cov, title=title), out, pdf=pdf)
    if csv is not None:
        lines = [",".join(Coverage.COLUMNS)]
        for k in range(cov.x_m.shape[0]):
            lines.append(
                f"{float(cov.x_m[k])!r},{float(cov.y_m[k])!r},{float(cov.pathloss_db[k])!r},"
                f"{int(cov.walls_crossed[k])},{'true' if cov.los[k] else 'false'},"
                f"{float(cov.shadowing_db[k])!r},{float(cov.mean_rss_dbm[k])!r}"
            )
        written.append(atomic_write_text(csv, "\n".join(lines) + "\n"))
    Console().print(
        f"{plan.name}: mean RSS {cov.mean_rss_dbm.min():.1f} … {cov.mean_rss_dbm.max():.1f} dBm, "
        f"LOS in {100 * cov.los.mean():.0f} % of the free cells; wrote "
        + ", ".join(str(p) for p in written)
    )


@map_app.command("export")
def export_command(
    name_or_file: MapArg,
    out: Annotated[Path, typer.Option("--out", help="Text grid file to write (.txt).")],
    cell_m: CellOpt = None,
    start: StartOpt = None,
    source: SourceOpt = None,
    force: ForceOpt = False,
) -> None:
    """Write a map as a text grid ('#' wall, '.' free, 'S' start, 'T' source, north first).

    Example: rfseek map export toy --out toy.txt
    """
    if out.suffix.lower() != ".txt":
        raise ConfigError(f"--out {out}: text grids are loaded by their .txt suffix; use one")
    check_outputs([("--out", out)], force=force)
    plan = load_plan(name_or_file, cell_m, start, source)
    atomic_write_text(out, export_text(plan))
    Console().print(f"{plan.name}: wrote {out}")
