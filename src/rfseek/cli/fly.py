"""``rfseek fly``: one episode, drawn (and optionally animated and logged)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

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
from ._team import is_team, team_config, team_spec

if TYPE_CHECKING:
    from rfseek.engine.team import TeamSpec, TeamTrace
    from rfseek.params import TeamConfig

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
    uavs: o.UavsOpt = 1,
    sources: o.SourcesOpt = 1,
    source_motion: o.SourceMotionOpt = "still",
    source_path: o.SourcePathOpt = None,
    readings: o.ReadingsOpt = "per-source",
    starts: o.StartsOpt = "entry",
) -> None:
    """Fly one episode and draw it: path on the map, RSS trace, final Q-table.

    With --uavs/--sources/--source-motion (docs/model.md §10): one team mission, every UAV's
    track and every source (a walking source's path) in one picture; --log then has one row
    per epoch and UAV.

    Example: rfseek fly --map toy --agent q-varying --seed 0 --out flight.png

    Example: rfseek fly --map toy --agent bayes --uavs 3 --sources 2 --out team.png
    """
    if animate is not None and animate.suffix.lower() not in (".gif", ".mp4"):
        raise ConfigError(f"--animate must end in .gif or .mp4, got {animate.name!r}")
    spec: EpisodeSpec = cfg.build_spec()
    check_trace_memory(spec)
    team = team_config(uavs, sources, source_motion, source_path, readings, starts)
    if is_team(team):
        _fly_team(spec, team, cfg.seed, out, animate, log, pdf, force)
        return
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


TEAM_LOG_COLUMNS = ("epoch", "time_s", "uav", "x_m", "y_m", "reading_dbm")


def write_team_log(trace: TeamTrace, path: Path) -> None:
    """One CSV row per epoch and UAV: time, position, each reading (per source, or the sum),
    then each source's position."""
    k_uavs, r = trace.rss_avg_dbm.shape[1], trace.rss_avg_dbm.shape[2]
    m_src = trace.source_m.shape[1]
    readings = [f"rss{j + 1}_dbm" for j in range(r)] if r > 1 else ["rss_dbm"]
    where = [f"source{j + 1}_{c}" for j in range(m_src) for c in ("x_m", "y_m")]
    buf = io.StringIO(newline="")
    writer = csv.writer(buf)
    writer.writerow(["epoch", "time_s", "uav", "x_m", "y_m", *readings, *where])
    for e in range(trace.rss_avg_dbm.shape[0]):
        src = [f"{v:.6g}" for p in trace.source_m[e + 1] for v in p]
        for k in range(k_uavs):
            x, y = trace.uav_m[e + 1, k]
            rss = [f"{v:.6g}" for v in trace.rss_avg_dbm[e, k]]
            writer.writerow([e, f"{trace.time_s[e + 1]:.6g}", k + 1, f"{x:.6g}", f"{y:.6g}",
                             *rss, *src])  # fmt: skip
    atomic_write_text(path, buf.getvalue())


def _check_team_memory(team: TeamSpec) -> None:
    """Refuse a mission whose trace (every sample of every UAV and source) cannot fit."""
    spec = team.episode
    need = 8 * (spec.max_epochs + 1) * team.n_uavs * team.n_sources * (spec.n_samples + 4)
    budget = memory_budget_bytes()
    if need > budget:
        raise ConfigError(
            f"a mission of {team.n_uavs} UAVs and {team.n_sources} sources to --t-max-s "
            f"{spec.t_max_s:g} needs about {need / 2**30:.3g} GiB for its trace, more than half "
            f"this machine's memory ({budget / 2**30:.3g} GiB); lower --t-max-s, the sample "
            "rate, --uavs or --sources"
        )


def _fly_team(
    spec: EpisodeSpec, team_cfg: TeamConfig, seed: int, out: Path, animate: Path | None,
    log: Path | None, pdf: bool, force: bool,
) -> None:  # fmt: skip
    """``rfseek fly`` with a team: one mission drawn (docs/model.md §10)."""
    from rfseek.engine.team import run_mission

    team = team_spec(spec, team_cfg)
    _check_team_memory(team)
    check_outputs(
        [("--out", out), ("--pdf", out.with_suffix(".pdf") if pdf else None),
         ("--animate", animate), ("--log", log)],
        force=force,
    )  # fmt: skip
    console = Console()
    outcome, trace = run_mission(team, seed, trace=True)
    assert trace is not None
    from rfseek.plots.flight import save_team_animation, save_team_flight

    ok, oracle = bool(outcome.success), outcome.oracle_time_s
    written = save_team_flight(team, trace, out, success=ok, oracle_time_s=oracle, pdf=pdf)
    if animate is not None:
        with atomic_path(animate) as tmp:
            save_team_animation(team, trace, tmp, success=ok, oracle_time_s=oracle)
        written.append(animate)
    if log is not None:
        write_team_log(trace, log)
        written.append(log)
    verdict = "[green]found every source[/]" if ok else "[yellow]truncated at T_max[/]"
    found = ", ".join(
        f"{j + 1}: {t:.0f} s by UAV {b + 1}" if b >= 0 else f"{j + 1}: not found"
        for j, (t, b) in enumerate(zip(outcome.found_time_s, outcome.found_by, strict=True))
    )
    console.print(
        f"{team.label} × {team.n_uavs} UAVs on {spec.plan.name}: {verdict} after "
        f"{outcome.time_s:.1f} s ({outcome.epochs} epochs, {outcome.metres_flown.sum():.0f} m "
        f"flown in all; sources {found}; team oracle {oracle:.1f} s)"
    )
    for path in written:
        console.print(f"wrote {path}")
