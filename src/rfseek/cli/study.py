"""``rfseek study robustness``: every navigator against shadowing, wall loss and source place.

The face only: options → ``StudyConfig`` → ``rfseek.experiments.robustness.run_study`` (a
grid of stored, resumable comparisons; the folder is described there) → one figure per
navigator family and the printed table.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape

from rfseek.errors import ConfigError
from rfseek.experiments.robustness import DEFAULT_SOURCES, SIGMAS_DB, SOURCES, WALL_LOSSES_DB

from ._app import app
from .compare import parse_list
from .sweep import _resume_hint

__all__: list[str] = []

study_app = typer.Typer(
    help="Studies: grids of stored comparisons (robustness) and team missions (team).\n\n"
    "Example: rfseek study robustness --out out/robustness --episodes 10"
)
app.add_typer(study_app, name="study")

_SpeedOpt = Annotated[float, typer.Option("--speed-mps", help="UAV speed v [m/s].")]
_WindowOpt = Annotated[float, typer.Option("--window-s", help="Averaging window T_S [s].")]
_TmaxOpt = Annotated[float, typer.Option("--t-max-s", help="Flight-time limit T_max [s].")]
_SeedOpt = Annotated[int, typer.Option("--seed", help="Root seed (shared by all cells).")]

_SOURCES_HELP = "; ".join(f"{s.name} ({s.x_m:g}, {s.y_m:g}) m" for s in SOURCES.values())
# bayes-robust(-nomap) cost about 6 and 20 s an episode per column: add them with --resume.
_STUDY_AGENTS = (
    "q-varying", "q-fixed", "single-state", "random-walk", "texplore", "texplore-table1",
    "gradient", "bayes", "bayes-ptx", "bayes-nomap",
)  # fmt: skip


@study_app.command("robustness")
def robustness_command(
    out: Annotated[Path, typer.Option("--out", help="Study folder (created if needed).")],
    agents: Annotated[
        str,
        typer.Option(
            "--agents",
            help="Comma-separated navigators to run, built-in, installed or "
            "package.module:factory (default: all built-in ones but bayes-robust and "
            "bayes-robust-nomap, the slow ones; add them with --resume).",
        ),
    ] = ",".join(_STUDY_AGENTS),
    sources: Annotated[
        str, typer.Option("--sources", help=f"Comma-separated source placements: {_SOURCES_HELP}.")
    ] = ",".join(DEFAULT_SOURCES),
    walls: Annotated[
        str,
        typer.Option(
            "--walls",
            help="Comma-separated wall losses: "
            + ", ".join(f"{k} ({v:g} dB a wall)" for k, v in WALL_LOSSES_DB.items())
            + ".",
        ),
    ] = ",".join(WALL_LOSSES_DB),
    sigmas_db: Annotated[
        str, typer.Option("--sigmas-db", help="Comma-separated shadowing σ [dB] (0 = none).")
    ] = ",".join(f"{g:g}" for g in SIGMAS_DB),
    episodes: Annotated[int, typer.Option("--episodes", help="Episodes per cell.")] = 10,
    speed_mps: _SpeedOpt = 2.0,
    window_s: _WindowOpt = 1.0,
    t_max_s: _TmaxOpt = 600.0,
    seed: _SeedOpt = 0,
    workers: Annotated[
        int, typer.Option("--workers", help="Threads per cell (default 1: a shared machine).")
    ] = 1,
    resume: Annotated[
        bool,
        typer.Option("--resume", help="Continue a study, or add navigators to it."),
    ] = False,
    redo: Annotated[
        bool,
        typer.Option(
            "--redo", help="With --resume: drop the stored rows of --agents and run them again."
        ),
    ] = False,
) -> None:
    """Robustness study: median time / oracle and success vs σ, wall loss and source place.

    Example: rfseek study robustness --out out/robustness --workers 1
    """
    from rfseek.experiments.robustness import (
        FAMILIES,
        StudyConfig,
        check_study_folder,
        family_of,
        run_study,
    )
    from rfseek.plots.robustness import robustness_figure
    from rfseek.plots.style import save_figure

    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    sigma_list = [t.strip() for t in sigmas_db.split(",") if t.strip()]
    try:
        sigmas = tuple(float(t) for t in sigma_list)
    except ValueError:
        raise ConfigError(f"--sigmas-db: {sigmas_db!r} is not a list of numbers") from None
    config = StudyConfig(
        sources=tuple(parse_list("--sources", sources, number=False)),
        walls=tuple(parse_list("--walls", walls, number=False)),
        sigmas_db=sigmas, episodes=episodes, speed_mps=speed_mps, window_s=window_s,
        t_max_s=t_max_s, seed=seed,
    )  # fmt: skip
    agent_list = parse_list("--agents", agents, number=False)
    for name in agent_list:  # each navigator's comparisons live in a folder of its name
        if "/" in name or "\\" in name:
            raise ConfigError(
                f"--agents: {name!r} cannot name a study folder (a path separator); a study "
                "takes built-in, installed and package.module:factory navigators"
            )
    check_study_folder(out, config, resume=resume)
    console = Console()
    try:
        outcome = run_study(
            config, agent_list, out, resume=resume, redo=redo, workers=workers,
            on_progress=lambda line: console.print(escape(line)),
        )  # fmt: skip
    except KeyboardInterrupt:
        console.print(
            "[bold yellow]interrupted:[/] the finished cells are kept; resume with:\n  "
            + escape(_resume_hint(sys.argv[1:], True))
        )
        raise
    written: list[Path] = []
    for family in dict.fromkeys(family_of(r.agent) for r in outcome.rows):
        rows = [r for r in outcome.rows if family_of(r.agent) == family]
        present = {r.agent for r in rows}
        names = ", ".join(a for a in FAMILIES.get(family, (family,)) if a in present)
        written += save_figure(
            robustness_figure(rows, title=f"robustness: {names}"),
            out / f"robustness-{family}.png",
        )
    typer.echo((out / "robustness.md").read_text(encoding="utf-8"))
    console.print(
        f"{outcome.ran} comparisons run, {outcome.skipped} already stored; written: "
        + ", ".join(
            escape(str(p)) for p in [out / "robustness.csv", out / "robustness.md", *written]
        )
    )


def _int_list(option: str, text: str) -> list[int]:
    items = parse_list(option, text, number=True)
    if any(float(t) != int(float(t)) for t in items):
        raise ConfigError(f"{option}: {text!r} must be whole numbers")
    return [int(float(t)) for t in items]


@study_app.command("team")
def team_command(
    out: Annotated[Path, typer.Option("--out", help="Study folder (created if needed).")],
    agents: Annotated[
        str, typer.Option("--agents", help="Comma-separated navigators (bayes-team or copies).")
    ] = "bayes,bayes-team",
    uavs: Annotated[str, typer.Option("--uavs", help="Comma-separated team sizes K.")] = "1,2,4",
    sources: Annotated[
        str, typer.Option("--sources", help="Comma-separated source counts M.")
    ] = "1,2,3",
    motions: Annotated[
        str, typer.Option("--motions", help="Comma-separated source motions (still, walk).")
    ] = "still,walk",
    starts: Annotated[
        str, typer.Option("--starts", help="Comma-separated start rules (spread, entry).")
    ] = "spread,entry",
    missions: Annotated[
        int,
        typer.Option("--missions", help="Missions per cell on office-120x75 (0: leave it out)."),
    ] = 20,
    realistic_missions: Annotated[
        int,
        typer.Option(
            "--realistic-missions",
            help="Missions per cell in the realistic preset's world (0: leave it out).",
        ),
    ] = 6,
    realistic_motions: Annotated[
        str,
        typer.Option(
            "--realistic-motions",
            help="Source motions in the realistic world (walking sources there cost about "
            "0.5 s of compute per second walked, docs/model.md §10.3).",
        ),
    ] = "still",
    speed_mps: _SpeedOpt = 1.0,
    window_s: _WindowOpt = 1.0,
    t_max_s: _TmaxOpt = 600.0,
    seed: _SeedOpt = 0,
    workers: Annotated[
        int, typer.Option("--workers", help="Processes per cell (default 1: a shared machine).")
    ] = 1,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue a study, or grow its grid.")
    ] = False,
) -> None:
    """Team study (issue 16): time to find every victim against K, M, navigator, motion, starts.

    Every chunk of missions is stored as it ends; --resume goes on from the first missing
    mission of each cell (docs/model.md §10.10).

    Example: rfseek study team --out out/team-study --missions 12 --resume
    """
    from rfseek.experiments.team_study import (
        TeamCell,
        TeamStudyConfig,
        check_team_study_folder,
        run_team_study,
        study_cells,
    )
    from rfseek.plots.style import save_figure
    from rfseek.plots.team import team_study_figure

    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    config = TeamStudyConfig(speed_mps=speed_mps, window_s=window_s, t_max_s=t_max_s, seed=seed)
    navs = parse_list("--agents", agents, number=False)
    ks, ms = _int_list("--uavs", uavs), _int_list("--sources", sources)
    rules = parse_list("--starts", starts, number=False)
    for option, n in (("--missions", missions), ("--realistic-missions", realistic_missions)):
        if n < 0:
            raise ConfigError(f"{option} must be >= 0 (0: leave that world out), got {n}")
    if missions == 0 and realistic_missions == 0:
        raise ConfigError(
            "--missions and --realistic-missions are both 0: no world left to fly "
            "(give one of them missions)"
        )
    cells: list[TeamCell] = []
    if missions > 0:
        cells += study_cells(
            [("office", missions)], navs, ks, ms,
            parse_list("--motions", motions, number=False), rules,
        )  # fmt: skip
    if realistic_missions > 0:
        cells += study_cells(
            [("realistic", realistic_missions)], navs, ks, ms,
            parse_list("--realistic-motions", realistic_motions, number=False), rules,
        )  # fmt: skip
    check_team_study_folder(out, config, resume=resume)
    console = Console()
    try:
        rows = run_team_study(
            config,
            cells,
            out,
            workers=workers,
            on_progress=lambda line: console.print(escape(line)),
        )
    except KeyboardInterrupt:
        console.print(
            "[bold yellow]interrupted:[/] the stored missions are kept; resume with:\n  "
            + escape(_resume_hint(sys.argv[1:], True))
        )
        raise
    written = save_figure(team_study_figure(rows, config.t_max_s), out / "team-study.png")
    typer.echo((out / "team-study.md").read_text(encoding="utf-8"))
    console.print(
        "written: "
        + ", ".join(
            escape(str(p)) for p in [out / "team-study.csv", out / "team-study.md", *written]
        )
    )
