"""``rfseek rss-trace``: RSS against time for several UAV speeds (the paper's Fig. 2).

Geometry: the source stands at the origin; the UAV starts ``--start-distance-m`` (100 m) west of
it, at (−D, 0), and flies east, straight toward it, at each speed for ``--duration-s`` (20 s),
sampling at ``--sample-rate-hz`` (100 Hz, f_rss): n = max(1, round(duration·f_rss)) samples
at t_j = j/f_rss, j = 0 … n − 1. With the defaults even the fastest UAV (4 m/s, 80 m) ends
20 m short of the source. Each speed gets its own fading realisation, drawn from one child of
``numpy.random.SeedSequence(seed).spawn(n_speeds)``.
"""

from __future__ import annotations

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
    out: Annotated[Path, typer.Option("--out", help="PNG to write.")] = Path("rss_trace.png"),
    pdf: Annotated[bool, typer.Option("--pdf", help="Also write a PDF next to the PNG.")] = False,
    csv: Annotated[
        Path | None, typer.Option("--csv", help="Also write the samples as CSV.")
    ] = None,
    force: ForceOpt = False,
) -> None:
    """Draw RSS against time for UAVs flying straight toward the source at several speeds.

    Example: rfseek rss-trace --speeds-mps 1,2,4 --out rss.png --csv rss.csv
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
    )
    n_samples = max(1, round(duration_s * sample_rate_hz))
    if n_samples > 10**7:
        raise ConfigError(
            f"--duration-s × --sample-rate-hz gives {n_samples} samples per speed; keep it <= 1e7"
        )
    check_outputs(
        [("--out", out), ("--pdf", out.with_suffix(".pdf") if pdf else None), ("--csv", csv)],
        force=force,
    )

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


def _fading_label(fading: Fading) -> str:
    kind = "Rayleigh" if fading.k_factor == 0.0 else f"Rician K = {fading.k_factor:g}"
    how = f"XZB N = {fading.n_sinusoids}" if fading.generator == "sos" else "iid"
    return f"{kind} ({how}, {fading.domain})"


def _write_csv(path: Path, panels: list[SpeedTrace]) -> None:
    """One row a sample, columns ``CSV_COLUMNS``."""
    rows = [
        np.column_stack(
            [
                np.full(p.trace.times_s.shape, p.speed_mps),
                p.trace.times_s,
                p.trace.x_m,
                p.trace.y_m,
                p.trace.distance_m,
                p.trace.pathloss_db,
                p.trace.fading_db,
                p.trace.rss_dbm,
            ]
        )
        for p in panels
    ]
    with atomic_path(path) as tmp:
        np.savetxt(
            tmp, np.vstack(rows), fmt="%.10g", delimiter=",", header=",".join(CSV_COLUMNS),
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
