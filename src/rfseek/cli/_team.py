"""What ``run``, ``compare`` and ``fly`` share for team missions (docs/model.md §10).

The team options are declared once (``params.TeamConfig``, the flags in ``_options``);
``team_config`` validates what a command was given, ``team_spec`` builds the ``TeamSpec``
(loading and checking ``--source-path``), and ``team_summary`` is the honest summary of a
batch of missions: the success rate (Wilson 95 %), the censored median mission time (truncated
missions ranked last), the team oracle and the ratio to it, and each source's found rate.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.table import Table

from rfseek.engine import EpisodeSpec
from rfseek.engine.summary import TeamSummary, team_summary
from rfseek.engine.team import TeamBatchResult, TeamSpec
from rfseek.experiments.store import _csv_text as csv_text
from rfseek.outputs import atomic_write_text
from rfseek.params import TeamConfig, check_team

if TYPE_CHECKING:
    from rfseek.experiments.compare import CompareConfig

TEAM_SIDECAR_KIND = "rfseek run team"


def team_config(
    uavs: int, sources: int, source_motion: str, source_path: Path | None, readings: str,
    starts: str = "entry",
) -> TeamConfig:  # fmt: skip
    """The team options as given, validated (one line per problem, naming the flag)."""
    return check_team(
        uavs=uavs, sources=sources, source_motion=source_motion,
        source_path=None if source_path is None else str(source_path), readings=readings,
        starts=starts,
    )  # fmt: skip


def is_team(team: TeamConfig) -> bool:
    """True if the options ask for more than the single-UAV world (its code path otherwise)."""
    return (
        not team.single
        or team.source_path is not None
        or team.readings != "per-source"
        or team.starts != "entry"
    )


def team_spec(spec: EpisodeSpec, team: TeamConfig) -> TeamSpec:
    """The cell of missions of ``spec``'s world with the team ``team``."""
    return TeamSpec.from_config(spec, team)


def median_ci_text(low_s: float, high_s: float) -> str:
    """The median's 95 % interval as a table shows it: its order-statistic bounds, or why there
    is none (below 6 episodes no order statistic lies below the median at 95 %)."""
    if math.isnan(low_s) or low_s == -math.inf:
        return "95 % CI needs ≥ 6 episodes"

    def fmt(v: float) -> str:
        return "> T_max" if v == math.inf else f"{v:.1f} s"

    return f"95 % CI {fmt(low_s)}–{fmt(high_s)}"


def team_table(summary: TeamSummary, title: str) -> Table:
    """A rich table of one team cell's summary."""

    def fmt(v: float, unit: str = " s") -> str:
        return "> T_max" if v == math.inf else f"{v:.1f}{unit}"

    table = Table(title=title, show_header=False)
    table.add_row(
        "every source found",
        f"{summary.success_rate:.1%} ({summary.successes}/{summary.n}; 95 % CI "
        f"{summary.success_ci_low:.1%}–{summary.success_ci_high:.1%})",
    )
    table.add_row(
        "median mission time (all)",
        f"{fmt(summary.median_time_s)} "
        f"({median_ci_text(summary.median_time_ci_low_s, summary.median_time_ci_high_s)})",
    )
    table.add_row("median team oracle", fmt(summary.median_oracle_time_s))
    ratio = summary.median_ratio
    table.add_row("median ratio to the oracle", "> T_max" if ratio == math.inf else f"{ratio:.2f}×")
    table.add_row("mean metres flown per UAV", fmt(summary.mean_metres_per_uav, " m"))
    table.add_row(
        "found per source", ", ".join(f"{j + 1}: {r:.0%}" for j, r in enumerate(summary.found_rate))
    )
    return table


def write_team_rows(result: TeamBatchResult, path: Path) -> None:
    """One CSV row per mission (docs/model.md §10.5), spelled as a sweep's cell file."""
    atomic_write_text(path, csv_text(result.columns, result.rows()))


def write_team_parameters(config: dict[str, Any], team: TeamConfig, path: Path) -> None:
    """The run's parameters: the single-UAV world's ``RunConfig`` and the team, as JSON."""
    from rfseek._version import __version__

    data = {
        "kind": TEAM_SIDECAR_KIND, "rfseek": __version__, "config": config,
        "team": team.model_dump(mode="json"),
    }  # fmt: skip
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")


def run_team_compare(
    config: CompareConfig, team: TeamConfig, out: Path, *, resume: bool, workers: int | None
) -> None:
    """``rfseek compare`` with a team: every (map, navigator, speed, window) cell as missions.

    Every navigator flies mission i of a map in the same world (the same sources, walks and
    channel draws: stream (), docs/model.md §10.8). Writes ``DIR/team-compare.csv`` (one row
    per cell: its parameters and ``TeamSummary``), ``DIR/team-compare.md`` (printed) and
    ``DIR/missions/<k>-<map>/<navigator>-v<v>-w<w>.csv`` (every mission's row).
    """
    from rich.console import Console

    from rfseek.engine.team import run_team_batch
    from rfseek.errors import ConfigError, OutputError
    from rfseek.experiments.config import validate_run
    from rfseek.outputs import check_output_folder, folder_entries

    if resume:
        raise ConfigError(
            "--resume: a team comparison is not stored cell by cell; run it again into a new "
            "folder (nothing was written)"
        )
    check_output_folder(out, option="--out")
    if folder_entries(out, ignore=()):
        raise OutputError(
            f"--out {out}: not an empty folder; choose a new or empty folder for a team "
            "comparison (nothing was written)"
        )
    cells = []
    for k, map_name in enumerate(config.maps):
        for nav in config.navigators:
            for v in config.speeds_mps:
                for w in config.windows_s:
                    data: dict[str, Any] = {
                        "map": {"name": map_name}, "navigator": {"name": nav},
                        "speed_mps": v, "window_s": w, "episodes": config.episodes,
                        "seed": config.seed, "channel": dict(config.channel),
                        "episode": {"success": config.success, "t_max_s": config.t_max_s},
                    }  # fmt: skip
                    if config.source_m is not None:
                        data["map"]["source_m"] = list(config.source_m)
                    spec = validate_run(data).build_spec()
                    cells.append((k, map_name, nav, v, w, team_spec(spec, team)))
    console = Console()
    rows = []
    folder = out / "missions"
    for k, map_name, nav, v, w, cell in cells:  # every check above, before the first cell
        console.print(f"{nav} × {team.uavs} UAVs on {map_name}, v = {v:g} m/s, T_S = {w:g} s")
        result = run_team_batch(cell, config.episodes, config.seed, workers=workers)
        safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in nav)
        stem = "".join(c if c.isalnum() or c in "-_." else "_" for c in Path(map_name).stem)
        write_team_rows(result, folder / f"{k}-{stem}" / f"{safe}-v{v:g}-w{w:g}.csv")
        rows.append({
            "map": map_name, "navigator": nav, "speed_mps": v, "window_s": w,
            "uavs": team.uavs, "sources": team.sources, "source_motion": team.source_motion,
            "readings": team.readings, "starts": team.starts, **team_summary(result).as_row(),
        })  # fmt: skip
    atomic_write_text(out / "team-compare.csv", csv_text(list(rows[0]), rows))
    md = team_markdown(rows)
    atomic_write_text(out / "team-compare.md", md)
    import typer

    typer.echo(md)
    console.print(f"written: {out / 'team-compare.csv'}, {out / 'team-compare.md'}, {folder}/")


def team_markdown(rows: list[dict[str, Any]]) -> str:
    """The team comparison as a markdown table (censored medians; '> T_max' beyond it)."""

    def t(v: float) -> str:
        return "> T_max" if v == math.inf else f"{v:.0f}"

    head = rows[0]
    lines = [
        f"# Team comparison: {head['uavs']} UAVs, {head['sources']} sources "
        f"({head['source_motion']}, {head['readings']} readings, starts {head['starts']})",
        "",
        "Censored medians over missions (truncated ranked last); ratio = mission time over "
        "the team oracle (docs/model.md §10.6).",
        "",
        "| map | navigator | v [m/s] | T_S [s] | all found | median time [s] | oracle [s] "
        "| ratio | m per UAV |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ratio = "> T_max" if r["median_ratio"] == math.inf else f"{r['median_ratio']:.2f}×"
        lines.append(
            f"| {r['map']} | {r['navigator']} | {r['speed_mps']:g} | {r['window_s']:g} | "
            f"{r['success_rate']:.0%} | {t(r['median_time_s'])} | "
            f"{r['median_oracle_time_s']:.0f} | {ratio} | {r['mean_metres_per_uav']:.0f} |"
        )
    return "\n".join(lines) + "\n"
