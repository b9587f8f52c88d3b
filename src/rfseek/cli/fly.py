"""``rfseek fly``: one episode, drawn (and optionally animated and logged)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from rfseek.engine import LOG_COLUMNS, EpisodeSpec, EpisodeTrace, run_one
from rfseek.errors import ConfigError
from rfseek.experiments.config import RunConfig
from rfseek.outputs import atomic_path, atomic_write_text, check_outputs
from rfseek.params import memory_budget_bytes

from . import _options as o
from ._app import app
from ._outputs import ForceOpt

FLIGHT_LOG_COLUMNS = ("epoch", *LOG_COLUMNS)


def write_flight_log(trace: EpisodeTrace, path: Path) -> None:
    """Every epoch as a CSV row (time, position, headings, re-draws, RSS, state, reward, α)."""
    integer = {"heading_chosen", "heading_flown", "redraws", "state"}
    buf = io.StringIO(newline="")
    writer = csv.writer(buf)
    writer.writerow(FLIGHT_LOG_COLUMNS)
    for k, row in enumerate(trace.log):
        cells: list[object] = [k]
        for name, value in zip(LOG_COLUMNS, row, strict=True):
            if name in integer:
                cells.append(int(value))
            elif math.isnan(value):
                cells.append("")
            else:
                cells.append(f"{value:.6g}")
        writer.writerow(cells)
    atomic_write_text(path, buf.getvalue())


def check_trace_memory(spec: EpisodeSpec) -> None:
    """Refuse a flight whose trace (every sample of every epoch up to T_max) cannot fit."""
    need = 8 * (spec.max_epochs + 1) * (spec.n_samples + len(LOG_COLUMNS))
    budget = memory_budget_bytes()
    if need > budget:
        raise ConfigError(
            f"--t-max-s {spec.t_max_s:g} at --sample-rate-hz {spec.channel.sample_rate_hz:g} "
            f"needs about {need / 2**30:.3g} GiB for the flight's trace, more than half this "
            f"machine's memory ({budget / 2**30:.3g} GiB); lower --t-max-s or the sample rate"
        )


@app.command("fly")
@o.episode_options([opt.path for opt in o.EPISODE_OPTIONS if opt.path != "episodes"])
def fly_command(
    cfg: RunConfig,
    out: o.OutOpt = Path("flight.png"),
    animate: Annotated[
        Path | None, typer.Option("--animate", help="Also write an animation (.gif or .mp4).")
    ] = None,
    log: Annotated[Path | None, typer.Option("--log", help="Write every epoch as CSV.")] = None,
    pdf: Annotated[bool, typer.Option("--pdf", help="Also write a PDF next to the PNG.")] = False,
    force: ForceOpt = False,
) -> None:
    """Fly one episode and draw it: path on the map, RSS trace, final Q-table.

    Example: rfseek fly --map toy --agent q-varying --seed 0 --out flight.png
    """
    if animate is not None and animate.suffix.lower() not in (".gif", ".mp4"):
        raise ConfigError(f"--animate must end in .gif or .mp4, got {animate.name!r}")
    spec: EpisodeSpec = cfg.build_spec()
    check_trace_memory(spec)
    seed = cfg.seed
    check_outputs(
        [("--out", out), ("--pdf", out.with_suffix(".pdf") if pdf else None),
         ("--animate", animate), ("--log", log)],
        force=force,
    )  # fmt: skip
    console = Console()
    outcome, trace = run_one(spec, seed)
    reached = outcome.success
    from rfseek.plots.flight import save_animation, save_flight

    written = save_flight(spec, trace, out, success=bool(reached), pdf=pdf)
    if animate is not None:
        with atomic_path(animate) as tmp:
            save_animation(spec, trace, tmp, success=bool(reached))
        written.append(animate)
    if log is not None:
        write_flight_log(trace, log)
        written.append(log)
    verdict = "[green]reached the source[/]" if reached else "[yellow]truncated at T_max[/]"
    console.print(
        f"{spec.agent_label} on {spec.plan.name}: {verdict} after {outcome.time_s:.1f} s "
        f"({outcome.epochs} epochs, {outcome.metres_flown:.0f} m flown, {outcome.redraws} "
        f"re-draws, final distance {outcome.final_distance_m:.1f} m; "
        f"oracle {spec.oracle_time_s:.1f} s)"
    )
    for path in written:
        console.print(f"wrote {path}")
