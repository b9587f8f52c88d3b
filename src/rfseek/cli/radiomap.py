"""``rfseek radiomap``: build a ray-traced radio map of a floor plan, draw one."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from rfseek.errors import ConfigError
from rfseek.radio.radiomap import load_radio_map, save_npz, validate_for_plan

from ._app import app
from ._options import MapArg, SourceOpt, StartOpt, load_plan

radiomap_app = typer.Typer(
    help="Radio maps (mean path gain over a floor): ray-trace one with Sionna RT, draw one."
    "\n\nExample: rfseek radiomap build office-120x75 --out map.npz --cell-m 1",
    no_args_is_help=True,
)
app.add_typer(radiomap_app, name="radiomap")

PlanCellOpt = Annotated[
    float | None,
    typer.Option("--plan-cell-m", help="Cell size [m] of the floor plan (as map --cell-m)."),
]


@radiomap_app.command("build")
def build_command(
    plan_name: MapArg,
    out: Annotated[Path, typer.Option("--out", help="Radio map file to write (.npz).")],
    cell_m: Annotated[
        float | None, typer.Option("--cell-m", help="Cell size of the map [m] (default: plan's).")
    ] = None,
    samples: Annotated[int, typer.Option("--samples", help="Rays shot from the source.")] = (
        1_000_000
    ),
    max_depth: Annotated[
        int, typer.Option("--max-depth", help="Most interactions per ray (a wall box costs 2).")
    ] = 64,
    height_m: Annotated[
        float, typer.Option("--height-m", help="Height of the measurement plane (UAV) [m].")
    ] = 1.5,
    tx_height_m: Annotated[
        float, typer.Option("--tx-height-m", help="Height of the source [m].")
    ] = 1.0,
    wall_height_m: Annotated[
        float, typer.Option("--wall-height-m", help="Wall (floor-to-ceiling) height [m].")
    ] = 3.0,
    carrier_hz: Annotated[float, typer.Option("--carrier-hz", help="Carrier [Hz].")] = 2.4e9,
    slabs: Annotated[
        bool, typer.Option("--slabs/--no-slabs", help="Trace a concrete floor and ceiling.")
    ] = True,
    fill_uncovered: Annotated[
        bool,
        typer.Option(
            "--fill-uncovered",
            help="Give cells no ray reached the map's lowest path gain (else refused).",
        ),
    ] = False,
    seed: Annotated[int, typer.Option("--seed", help="Ray-sampling seed.")] = 42,
    plan_cell_m: PlanCellOpt = None,
    start: StartOpt = None,
    source: SourceOpt = None,
) -> None:
    """Ray-trace the mean path gain over a floor plan (Sionna RT, extra rfseek[rt]).

    Example: rfseek radiomap build toy --out toy.npz --cell-m 1
    """
    if out.suffix.lower() != ".npz":
        raise ConfigError(f"--out {out}: radio maps are written as .npz; use that suffix")
    plan = load_plan(plan_name, plan_cell_m, start, source)
    from rfseek.radio.raytrace import build_radio_map

    t0 = time.perf_counter()
    radio_map = build_radio_map(
        plan,
        cell_m=cell_m,
        carrier_hz=carrier_hz,
        samples=samples,
        max_depth=max_depth,
        wall_height_m=wall_height_m,
        tx_height_m=tx_height_m,
        rx_height_m=height_m,
        slabs=slabs,
        fill_uncovered=fill_uncovered,
        seed=seed,
    )
    elapsed_s = time.perf_counter() - t0
    validate_for_plan(radio_map, plan)
    save_npz(radio_map, out)
    ny, nx = radio_map.shape
    filled = radio_map.params["filled_cells"]
    Console().print(
        f"{plan.name}: {nx} × {ny} cells of {radio_map.cell_m:g} m, "
        f"{radio_map.params['n_boxes']} wall boxes, traced in {elapsed_s:.1f} s"
        + (f", {filled} cells without a ray filled" if filled else "")
        + f"; wrote {out}"
    )


@radiomap_app.command("show")
def show_command(
    map_file: Annotated[Path, typer.Argument(help="Radio map (.npz, or a .csv survey).")],
    out: Annotated[Path, typer.Option("--out", help="PNG file to write.")] = Path("radiomap.png"),
    plan_name: Annotated[
        str | None, typer.Option("--map", help="Floor plan whose walls to draw (and check).")
    ] = None,
    plan_cell_m: PlanCellOpt = None,
    p_tx_dbm: Annotated[
        float | None, typer.Option("--p-tx-dbm", help="Survey CSV: transmit power [dBm].")
    ] = None,
    pdf: Annotated[bool, typer.Option("--pdf", help="Also write a PDF next to the PNG.")] = False,
) -> None:
    """Draw a radio map as a heat map of mean path gain [dB] (walls drawn with --map).

    Example: rfseek radiomap show toy.npz --map toy --out radiomap.png
    """
    plan = None if plan_name is None else load_plan(plan_name, plan_cell_m, None, None)
    options: dict[str, object] = {}
    if map_file.suffix.lower() == ".csv":
        options = {"p_tx_dbm": p_tx_dbm, "plan": plan}
        if plan is None:
            raise ConfigError("a survey .csv is gridded over a floor plan: give --map PLAN")
    radio_map = load_radio_map(map_file, **options)
    if plan is not None:
        validate_for_plan(radio_map, plan)
    from rfseek.plots.radiomap import save_radio_map

    written = save_radio_map(radio_map, out, plan, pdf=pdf)
    Console().print(f"{radio_map!r}; wrote " + ", ".join(str(p) for p in written))
