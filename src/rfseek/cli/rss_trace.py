"""``rfseek rss-trace``: RSS against time for several UAV speeds (the paper's Fig. 2).

Geometry: the source stands at the origin; the UAV starts ``--start-distance-m`` (100 m) west of
it, at (−D, 0), and flies east, straight toward it, at each speed for ``--duration-s`` (20 s),
sampling at ``--sample-rate-hz`` (100 Hz, f_rss): n = max(1, round(duration·f_rss)) samples
at t_j = j/f_rss, j = 0 … n − 1. With the defaults even the fastest UAV (4 m/s, 80 m) ends
20 m short of the source. Each speed gets its own fading realisation, drawn from one child of
``numpy.random.SeedSequence(seed).spawn(n_speeds)``.

On a floor (``--plan PLAN`` or ``--preset NAME``) the trace runs on the plan, with the
channel's walls, LOS/NLOS fading and one shadowing realisation per speed
(``experiments.traces.floor_flight_traces``): from ``--start-m`` (default: the free point
``--start-distance-m`` from the source on the line toward the plan's start, or the plan's
start if nearer) straight toward the source (``--source-m`` moves it). The line goes through
walls: it is a radio probe, not a flight. The figure marks where it enters a wall, shades
NLOS and plots the walls left to the source; the CSV gains ``walls_crossed``, ``los`` and
``shadowing_db``. ``--sensitivity-dbm`` marks the samples a receiver would lose (CSV column
``received``), with or without a floor. Without ``--plan``/``--preset`` the command is the
free-space trace above.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from rfseek.errors import ConfigError, check_choice, check_positive
from rfseek.experiments.config import validate_run
from rfseek.experiments.traces import straight_flight_traces
from rfseek.outputs import atomic_path, check_outputs

from . import _options as o
from ._app import app
from ._outputs import ForceOpt

if TYPE_CHECKING:
    from rfseek.plots.rss import SpeedTrace
    from rfseek.radio import Fading
    from rfseek.world import FloorPlan

CSV_COLUMNS = (
    "speed_mps",
    "time_s",
    "x_m",
    "y_m",
    "distance_m",
    "pathloss_db",
    "fading_db",
    "rss_dbm",
)
FLOOR_CSV_COLUMNS = ("walls_crossed", "los", "shadowing_db")  # on a floor (--plan, --preset)
RECEIVED_CSV_COLUMN = "received"  # with --sensitivity-dbm
# Options that only mean something on a floor: refused without --plan or --preset.
FLOOR_ONLY = ("--source-m", "--start-m", "--shadowing-db", "--shadowing-corr-m", "--los-rule")
DEFAULT_SPEEDS_MPS = (1.0, 2.0, 4.0)
TRACE_GENERATORS = o.TRACE_GENERATORS


def parse_speeds(speeds_mps: str | None, speed_mps: list[float] | None) -> list[float]:
    """The speeds [m/s] from ``--speeds-mps 1,2,4`` or repeated ``--speed-mps`` (not both)."""
    if speeds_mps is not None and speed_mps:
        raise ConfigError(
            "give the speeds either as --speeds-mps 1,2,4 or as --speed-mps, not both"
        )
    if speeds_mps is not None:
        try:
            values = [float(s) for s in speeds_mps.split(",") if s.strip()]
        except ValueError:
            raise ConfigError(
                f"--speeds-mps must be numbers separated by commas, e.g. 1,2,4; got {speeds_mps!r}"
            ) from None
    elif speed_mps:
        values = [float(v) for v in speed_mps]
    else:
        values = list(DEFAULT_SPEEDS_MPS)
    if not values:
        raise ConfigError("--speeds-mps needs at least one speed, e.g. 1,2,4")
    return [check_positive("speed (--speeds-mps/--speed-mps)", v, "m/s") for v in values]


@app.command("rss-trace")
def rss_trace(
    speeds_mps: Annotated[
        str | None,
        typer.Option("--speeds-mps", help="UAV speeds [m/s], comma-separated. [default: 1,2,4]"),
    ] = None,
    speed_mps: Annotated[
        list[float] | None,
        typer.Option("--speed-mps", help="One UAV speed [m/s]; repeat for several."),
    ] = None,
    duration_s: Annotated[float, typer.Option("--duration-s", help="Flight time [s].")] = 20.0,
    sample_rate_hz: Annotated[
        float, typer.Option("--sample-rate-hz", help=o.help_for("channel.sample_rate_hz"))
    ] = 100.0,
    start_distance_m: Annotated[
        float,
        typer.Option("--start-distance-m", help="Start distance from the source [m]."),
    ] = 100.0,
    generator: o.TraceGeneratorOpt = "sos",
    domain: o.DomainOpt = "spatial",
    n_sinusoids: Annotated[
        int, typer.Option("--n-sinusoids", help=o.help_for("channel.n_sinusoids"))
    ] = 32,
    k_factor: Annotated[
        float, typer.Option("--k-factor", help=o.help_for("channel.k_factor"))
    ] = 0.0,
    pathloss: o.PathlossOpt = "3gpp-36.814",
    p_tx_dbm: Annotated[
        float, typer.Option("--p-tx-dbm", help=o.help_for("channel.p_tx_dbm"))
    ] = 0.0,
    carrier_hz: Annotated[
        float, typer.Option("--carrier-hz", help=o.help_for("channel.carrier_hz"))
    ] = 2.4e9,
    seed: Annotated[
        int, typer.Option("--seed", help=o.help_for("seed") + " of the fading draws")
    ] = 0,
    sensitivity_dbm: Annotated[
        float | None,
        typer.Option("--sensitivity-dbm", help=o.help_for("channel.sensitivity_dbm")),
    ] = None,
    plan: Annotated[
        str | None,
        typer.Option(
            "--plan",
            help="Trace on this floor plan (a built-in map or a .txt/.png file), with its "
            "walls, LOS/NLOS and shadowing. The line runs straight through walls: a radio "
            "trace, not a flight.",
        ),
    ] = None,
    preset: Annotated[
        str | None,
        typer.Option(
            "--preset",
            help="Trace on a preset's map with its channel (paper, quick, realistic, "
            "calibration); options given beside it override it.",
        ),
    ] = None,
    source_m: Annotated[
        str | None, typer.Option("--source-m", help=o.help_for("map.source_m"))
    ] = None,
    start_m: Annotated[
        str | None,
        typer.Option(
            "--start-m",
            help="On a floor: start 'x,y' [m] of the line (default: the free point "
            "--start-distance-m from the source on the line toward the plan's start, or the "
            "plan's start if nearer).",
        ),
    ] = None,
    shadowing_db: Annotated[
        float | None, typer.Option("--shadowing-db", help=o.help_for("channel.shadowing_db"))
    ] = None,
    shadowing_corr_m: Annotated[
        float | None,
        typer.Option("--shadowing-corr-m", help=o.help_for("channel.shadowing_corr_m")),
    ] = None,
    los_rule: Annotated[
        str | None, typer.Option("--los-rule", help=o.help_for("channel.los_rule"))
    ] = None,
    out: Annotated[Path, typer.Option("--out", help="PNG to write.")] = Path("rss_trace.png"),
    pdf: Annotated[bool, typer.Option("--pdf", help="Also write a PDF next to the PNG.")] = False,
    csv: Annotated[
        Path | None, typer.Option("--csv", help="Also write the samples as CSV.")
    ] = None,
    force: ForceOpt = False,
    *,
    ctx: typer.Context,
) -> None:
    """Draw RSS against time for UAVs flying straight toward the source at several speeds.

    Example: rfseek rss-trace --plan office-rooms-120x75 --out trace.png
    """
    from rfseek.radio import Channel, Fading, PathLoss

    speeds = parse_speeds(speeds_mps, speed_mps)
    check_positive("--duration-s", duration_s, "s")
    check_positive("--start-distance-m", start_distance_m, "m")
    check_choice("--generator", generator, TRACE_GENERATORS)
    channel_options = {
        "sample_rate_hz": sample_rate_hz, "domain": domain, "n_sinusoids": n_sinusoids,
        "k_factor": k_factor, "pathloss": pathloss, "p_tx_dbm": p_tx_dbm,
        "carrier_hz": carrier_hz, "generator": generator,
    }  # fmt: skip
    floor_options = {
        "shadowing_db": shadowing_db, "shadowing_corr_m": shadowing_corr_m,
        "los_rule": los_rule,
    }  # fmt: skip
    if plan is not None or preset is not None:
        typed = {
            k for k in channel_options
            if ctx.get_parameter_source(k).name not in ("DEFAULT", "DEFAULT_MAP")  # type: ignore[union-attr]
        }  # fmt: skip
        chosen = {k: v for k, v in channel_options.items() if preset is None or k in typed}
        _floor_trace(
            typed_options=chosen,
            floor_options=floor_options, sensitivity_dbm=sensitivity_dbm, plan_name=plan,
            preset=preset, source_m=source_m, start_m=start_m, seed=seed, speeds=speeds,
            duration_s=duration_s, start_distance_m=start_distance_m, out=out, pdf=pdf, csv=csv,
            force=force,
        )  # fmt: skip
        return
    given = [
        flag for flag, value in zip(
            FLOOR_ONLY, (source_m, start_m, shadowing_db, shadowing_corr_m, los_rule),
            strict=True,
        ) if value is not None
    ]  # fmt: skip
    if given:
        raise ConfigError(
            f"{', '.join(given)} {'needs' if len(given) == 1 else 'need'} a floor: add "
            "--plan PLAN (e.g. --plan office-rooms-120x75) or --preset NAME"
        )
    if sensitivity_dbm is not None:
        channel_options["sensitivity_dbm"] = sensitivity_dbm
    paths = ["seed", *(f"channel.{k}" for k in channel_options)]
    validate_run(
        {"seed": seed, "channel": channel_options}, names=o.flag_names(paths), windowed=False
    )
    for v in speeds:  # the schema's speed bound, as for run and sweep
        validate_run({"speed_mps": v}, names={"speed_mps": "--speeds-mps/--speed-mps"})
    fading = Fading(
        generator=generator,
        domain=domain,
        n_sinusoids=n_sinusoids,
        k_factor=k_factor,
        carrier_hz=carrier_hz,
    )
    channel = Channel(
        p_tx_dbm=p_tx_dbm,
        pathloss=PathLoss(model=pathloss, carrier_hz=carrier_hz),
        fading=fading,
        sample_rate_hz=sample_rate_hz,
        sensitivity_dbm=sensitivity_dbm,
    )
    n_samples = _n_samples(duration_s, sample_rate_hz)
    _check_outputs(out, pdf, csv, force)

    from rfseek.plots.rss import rss_trace_figure
    from rfseek.plots.style import save_figure

    panels = straight_flight_traces(
        channel, speeds, seed=seed, start_distance_m=start_distance_m, n_samples=n_samples
    )

    title = (
        f"RSS along a straight flight toward the source, starting {start_distance_m:g} m away\n"
        f"{pathloss} path loss, {_fading_label(fading)}, f_rss = {sample_rate_hz:g} Hz"
    )
    fig = rss_trace_figure(panels, p_tx_dbm=p_tx_dbm, title=title)
    written = save_figure(fig, out, pdf=pdf)
    if csv is not None:
        _write_csv(csv, panels)
        written.append(csv)
    _print_summary(panels, written)


def _n_samples(duration_s: float, sample_rate_hz: float) -> int:
    n_samples = max(1, round(duration_s * sample_rate_hz))
    if n_samples > 10**7:
        raise ConfigError(
            f"--duration-s × --sample-rate-hz gives {n_samples} samples per speed; keep it <= 1e7"
        )
    return n_samples


def _check_outputs(out: Path, pdf: bool, csv: Path | None, force: bool) -> None:
    check_outputs(
        [("--out", out), ("--pdf", out.with_suffix(".pdf") if pdf else None), ("--csv", csv)],
        force=force,
    )


def _floor_trace(
    *,
    typed_options: Mapping[str, object],
    floor_options: Mapping[str, object],
    sensitivity_dbm: float | None,
    plan_name: str | None,
    preset: str | None,
    source_m: str | None,
    start_m: str | None,
    seed: int,
    speeds: list[float],
    duration_s: float,
    start_distance_m: float,
    out: Path,
    pdf: bool,
    csv: Path | None,
    force: bool,
) -> None:
    """The trace on a floor: the plan (or the preset's map), the channel (the preset's, then
    the options typed), a line from the start toward the source through the walls."""
    from rfseek.engine.site import build_site
    from rfseek.experiments.config_schema import _load_plan
    from rfseek.experiments.traces import floor_flight_traces, trace_start
    from rfseek.plots.rss import rss_trace_figure
    from rfseek.plots.style import save_figure

    world = o.preset_world(preset) if preset is not None else {"map": {}, "channel": {}}
    channel_data: dict[str, object] = {**world["channel"], **typed_options}
    channel_data.update({k: v for k, v in floor_options.items() if v is not None})
    if sensitivity_dbm is not None:
        channel_data["sensitivity_dbm"] = sensitivity_dbm
    map_data: dict[str, object] = dict(world["map"])
    if plan_name is not None:
        map_data = {"name": plan_name}
    source = o.parse_xy("--source-m", source_m)
    if source is not None:
        map_data["source_m"] = list(source)
    paths = ["seed", "map.source_m", *(f"channel.{k}" for k in channel_data)]
    names = {**o.flag_names(paths), "map.name": "--plan"}
    cfg = validate_run(
        {"seed": seed, "map": map_data, "channel": channel_data}, names=names, windowed=False
    )
    for v in speeds:  # the schema's speed bound, as for run and sweep
        validate_run({"speed_mps": v}, names={"speed_mps": "--speeds-mps/--speed-mps"})
    try:
        floor = _load_plan(cfg.map)
    except ConfigError as exc:  # name the option typed, not the config key
        if plan_name is None:
            raise
        raise ConfigError(str(exc).replace("map.name = ", "--plan ", 1)) from None
    channel = cfg.channel.build()
    start = o.parse_xy("--start-m", start_m)
    if start is None:
        start = trace_start(floor, start_distance_m)
    else:
        _check_start(floor, start)
    n_samples = _n_samples(duration_s, channel.sample_rate_hz)
    build_site(floor, channel)  # the channel's own refusals (a radio map's), before writing
    _check_outputs(out, pdf, csv, force)
    panels = floor_flight_traces(
        floor, channel, speeds, seed=seed, start_distance_m=start_distance_m,
        n_samples=n_samples, start_m=start,
    )  # fmt: skip
    ch = cfg.channel
    sigma = (
        "the model's shadowing" if ch.shadowing_db is None
        else f"shadowing σ = {ch.shadowing_db:g} dB"
    )  # fmt: skip
    title = (
        f"RSS along a straight line toward the source on {floor.name}, through its walls, "
        f"from ({start[0]:.1f}, {start[1]:.1f}) m\n{ch.pathloss} path loss, "
        f"{_fading_label(channel.fading)}, {sigma}, f_rss = {channel.sample_rate_hz:g} Hz"
    )
    fig = rss_trace_figure(panels, p_tx_dbm=channel.p_tx_dbm, title=title)
    written = save_figure(fig, out, pdf=pdf)
    if csv is not None:
        _write_csv(csv, panels)
        written.append(csv)
    _print_summary(panels, written)


def _check_start(plan: FloorPlan, start: tuple[float, float]) -> None:
    """A line's start must lie on the floor, and not on the source."""
    x, y = start
    if not (0.0 <= x <= plan.width_m and 0.0 <= y <= plan.height_m):
        raise ConfigError(
            f"--start-m {x:g},{y:g}: outside the floor {plan.name} "
            f"({plan.width_m:g} m × {plan.height_m:g} m); give a point on it"
        )
    if (x, y) == tuple(plan.source_m):
        raise ConfigError(f"--start-m {x:g},{y:g}: that is the source; start the line away from it")


def _fading_label(fading: Fading) -> str:
    kind = "Rayleigh" if fading.k_factor == 0.0 else f"Rician K = {fading.k_factor:g}"
    how = f"XZB N = {fading.n_sinusoids}" if fading.generator == "sos" else "iid"
    return f"{kind} ({how}, {fading.domain})"


def csv_columns(panels: list[SpeedTrace]) -> tuple[str, ...]:
    """The CSV's columns: ``CSV_COLUMNS``, then ``FLOOR_CSV_COLUMNS`` on a floor, then
    ``received`` (1/0) with a receiver sensitivity."""
    columns: tuple[str, ...] = CSV_COLUMNS
    if panels and panels[0].walls_crossed is not None:
        columns += FLOOR_CSV_COLUMNS
    if panels and panels[0].sensitivity_dbm is not None:
        columns += (RECEIVED_CSV_COLUMN,)
    return columns


def _write_csv(path: Path, panels: list[SpeedTrace]) -> None:
    """One row a sample, columns ``csv_columns(panels)``."""
    columns = csv_columns(panels)
    rows = []
    for p in panels:
        cols = [
            np.full(p.trace.times_s.shape, p.speed_mps),
            p.trace.times_s,
            p.trace.x_m,
            p.trace.y_m,
            p.trace.distance_m,
            p.trace.pathloss_db,
            p.trace.fading_db,
            p.trace.rss_dbm,
        ]
        if p.walls_crossed is not None and p.los is not None and p.shadowing_db is not None:
            cols += [p.walls_crossed, p.los.astype(np.int64), p.shadowing_db]
        if RECEIVED_CSV_COLUMN in columns:
            cols.append(p.received.astype(np.int64))
        rows.append(np.column_stack(cols))
    with atomic_path(path) as tmp:
        np.savetxt(
            tmp, np.vstack(rows), fmt="%.10g", delimiter=",", header=",".join(columns),
            comments="",
        )  # fmt: skip


def _print_summary(panels: list[SpeedTrace], written: list[Path]) -> None:
    table = Table(title="RSS traces (fading = 10·log10|h|²)", title_justify="left")
    for col in ("v [m/s]", "f_d [Hz]", "samples", "min fading [dB]", "max [dB]"):
        table.add_column(escape(col), justify="right", no_wrap=True)
    table.add_column("deepest fade at", justify="left", no_wrap=True)
    for p in panels:
        tr = p.trace
        k = int(np.argmin(tr.fading_db))
        table.add_row(
            f"{p.speed_mps:g}",
            f"{p.doppler_hz:.1f}",
            f"{tr.times_s.size}",
            f"{tr.fading_db[k]:.1f}",
            f"{tr.fading_db.max():.1f}",
            f"{tr.times_s[k]:.2f} s, {tr.distance_m[k]:.1f} m",
        )
    console = Console()
    console.print(table)
    for path in written:
        console.print(f"wrote {escape(str(path))}")
