"""``rfseek compare``: every navigator over speeds, windows and maps, against the oracle.

The face only: options → ``CompareConfig`` → ``rfseek.experiments.compare.run_compare``
(a stored, resumable experiment; the folder's contents are listed there) → the figure and
the printed table. The best window is docs/model.md §5.5 (``experiments/best.py``).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape

from rfseek.agents import agent_names
from rfseek.errors import ConfigError, WriteError
from rfseek.experiments.compare import DEFAULT_AGENTS, CompareConfig
from rfseek.experiments.config import RunConfig, validate_run

from . import _options as o
from ._app import app
from ._team import is_team, run_team_compare, team_config
from .sweep import _Bar, _progress, _resume_hint

__all__ = ["check_compare_options", "parse_list"]


def parse_list(option: str, text: str, *, number: bool) -> list[str]:
    """Split a comma-separated option; numbers must be finite and > 0."""
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise ConfigError(f"{option} needs at least one value, got {text!r}")
    if number:
        for item in items:
            try:
                value = float(item)
            except ValueError:
                raise ConfigError(f"{option}: {item!r} is not a number") from None
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"{option}: {item!r} must be a finite number > 0")
    if len(set(items)) != len(items):
        raise ConfigError(f"{option}: repeated values in {text!r}")
    return items


_COMPARE_FLAGS = {
    "navigator.name": "--agents", "speed_mps": "--speeds-mps", "window_s": "--windows-s",
    "episodes": "--episodes", "seed": "--seed", "episode.success": "--success",
    "episode.t_max_s": "--t-max-s",
}  # fmt: skip


def check_compare_options(
    agents: Sequence[str],
    speeds_mps: Sequence[float],
    windows_s: Sequence[float],
    *,
    episodes: int,
    seed: int,
    success: str,
    t_max_s: float,
    workers: int | None,
) -> None:
    """Validate every cell's parameters by the one schema (``RunConfig``) before any runs."""
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}; or leave it out (all cores)")
    for name in agents:
        for v in speeds_mps:
            for w in windows_s:
                validate_run(
                    {"navigator": {"name": name}, "speed_mps": v, "window_s": w,
                     "episodes": episodes, "seed": seed,
                     "episode": {"success": success, "t_max_s": t_max_s}},
                    names=_COMPARE_FLAGS,
                )  # fmt: skip


# The channel options of the schema (``--pathloss``, ``--shadowing-db``, …) for compare.
CHANNEL_OPTIONS = tuple(opt.path for opt in o.EPISODE_OPTIONS if opt.path.startswith("channel."))


def _typed(ctx: typer.Context, param: str) -> bool:
    """Whether option ``param`` was given (not left at its default)."""
    source = ctx.get_parameter_source(param)
    return source is not None and source.name not in ("DEFAULT", "DEFAULT_MAP")


@app.command("compare")
@o.episode_options((*CHANNEL_OPTIONS, "map.source_m"))
def compare_command(
    cfg: RunConfig,
    ctx: typer.Context,
    out: Annotated[Path, typer.Option("--out", help="Comparison folder (created if needed).")],
    episodes: Annotated[int, typer.Option("--episodes", help="Episodes per cell.")] = 10,
    maps: Annotated[
        str, typer.Option("--maps", help="Comma-separated built-in map names or map files.")
    ] = "office-120x75,atrium-80x60",
    speeds_mps: Annotated[
        str, typer.Option("--speeds-mps", help="Comma-separated speeds v [m/s].")
    ] = "1,2,4",
    windows_s: Annotated[
        str,
        typer.Option(
            "--windows-s", help="Comma-separated windows T_S [s] (paper: 0.25,0.5,1,1.5,2,3,4)."
        ),
    ] = "0.5,1,2",
    agents: Annotated[
        str,
        typer.Option(
            "--agents",
            help=f"Comma-separated navigators: {', '.join(agent_names())}, or your own as "
            "package.module:factory (docs/model.md §4.10).",
        ),
    ] = ",".join(DEFAULT_AGENTS),
    seed: Annotated[
        int, typer.Option("--seed", help=o.help_for("seed") + " (shared by all cells)")
    ] = 0,
    success: o.SuccessOpt = "state",
    t_max_s: Annotated[
        float, typer.Option("--t-max-s", help=o.help_for("episode.t_max_s"))
    ] = 3600.0,
    workers: Annotated[
        int | None, typer.Option("--workers", help="Threads per cell (default: all cores).")
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue a comparison: skip the stored cells.")
    ] = False,
    preset: o.PresetOpt = None,
    uavs: o.UavsOpt = 1,
    sources: o.SourcesOpt = 1,
    source_motion: o.SourceMotionOpt = "still",
    source_path: o.SourcePathOpt = None,
    readings: o.ReadingsOpt = "per-source",
    starts: o.StartsOpt = "entry",
) -> None:
    """Compare navigators: time over the oracle's, success and metres flown; table and figure.

    With --uavs/--sources/--source-motion (docs/model.md §10): every navigator as a team of
    independent copies, missions against the team oracle; DIR holds team-compare.csv and .md
    and every mission's row (no figure, no --resume).

    Example: rfseek compare --out runs/cmp --maps toy --agents bayes,gradient
    """
    from rfseek.experiments.compare import check_compare_folder, kept_cells, run_compare
    from rfseek.experiments.sweep import Terminated

    channel = cfg.channel.model_dump(exclude_defaults=True)
    if preset is not None:
        world = o.preset_world(preset)
        typed = {
            opt.path.split(".", 1)[1]: getattr(cfg.channel, opt.path.split(".", 1)[1])
            for opt in o.EPISODE_OPTIONS
            if opt.path in CHANNEL_OPTIONS and _typed(ctx, opt.param)
        }
        channel = {**world["channel"], **typed}
        if not _typed(ctx, "maps"):
            maps = world["map"]["name"]
        if not _typed(ctx, "success"):
            success = world["episode"].get("success", success)
        if not _typed(ctx, "t_max_s"):
            t_max_s = world["episode"].get("t_max_s", t_max_s)
    map_list = parse_list("--maps", maps, number=False)
    agent_list = parse_list("--agents", agents, number=False)
    speeds = [float(v) for v in parse_list("--speeds-mps", speeds_mps, number=True)]
    windows = [float(w) for w in parse_list("--windows-s", windows_s, number=True)]
    check_compare_options(agent_list, speeds, windows, episodes=episodes, seed=seed,
                          success=success, t_max_s=t_max_s, workers=workers)  # fmt: skip
    config = CompareConfig(
        maps=tuple(map_list), navigators=tuple(agent_list), speeds_mps=tuple(speeds),
        windows_s=tuple(windows), episodes=episodes, seed=seed, success=success,
        t_max_s=t_max_s, channel=channel,
        source_m=None if cfg.map.source_m is None else (cfg.map.source_m[0], cfg.map.source_m[1]),
    )  # fmt: skip
    team = team_config(uavs, sources, source_motion, source_path, readings, starts)
    if is_team(team):
        run_team_compare(config, team, out, resume=resume, workers=workers)
        return
    check_compare_folder(out, config, resume=resume)  # before the first cell runs
    console = Console()
    with _progress(console) as progress:
        try:
            outcome = run_compare(
                config, out, resume=resume, workers=workers, monitor=_Bar(progress)
            )
        except KeyboardInterrupt as exc:
            progress.stop()
            code = Terminated.exit_code if isinstance(exc, Terminated) else 130
            what = "terminated" if isinstance(exc, Terminated) else "interrupted"
            console.print(
                f"[bold yellow]{what}:[/] {kept_cells(config, out)} finished cells kept in "
                f"{escape(str(out))}; resume with:\n  "
                f"{escape(_resume_hint(sys.argv[1:], True))}"
            )
            raise typer.Exit(code) from None
        except WriteError as exc:
            progress.stop()
            raise WriteError(
                f"{exc}; {kept_cells(config, out)} finished cells kept in {out}; make room, "
                f"then resume with: {_resume_hint(sys.argv[1:], True)}"
            ) from None
    from rfseek.experiments.compare import best_windows
    from rfseek.plots.compare import compare_figure
    from rfseek.plots.style import save_figure

    written = save_figure(
        compare_figure(best_windows(outcome.cells)), out / "compare.png", pdf=True
    )
    typer.echo((out / "compare.md").read_text(encoding="utf-8"))
    console.print(
        f"{outcome.ran} cells run, {outcome.skipped} already stored; written: "
        f"{escape(str(out / 'compare.csv'))}, {escape(str(out / 'compare.md'))}, "
        + ", ".join(escape(str(p)) for p in written)
    )
