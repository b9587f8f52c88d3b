"""The team study (issue 16, item 5): time to find every victim against K, M, navigator, motion
and starts, stored mission by mission so that an interrupted study loses nothing but the
missions in flight (docs/model.md §10.10).

A *cell* is one (world, navigator, K, M, motion, starts); its missions ``0 .. n − 1`` are the
team engine's (``engine.team.run_team_batch``, root seed ``seed``, stream ()), so every
navigator and start rule meets the same channel draws in mission i, and the same sources
where the starts allow (drawn sources keep r_v clear of every start). Worlds:

- ``office``: ``office-120x75`` in the paper's channel (the paper preset's world);
- ``realistic``: the realistic preset's world (``office-rooms-120x75``, 3GPP InH-Office with
  its shadowing, the radius rule; docs/model.md §9.8).

With K = 1 both start rules place the one UAV at the entry point: a K = 1 cell is flown
once, under ``entry``, and stands for both.

``DIR`` holds ``team-study.json`` (the study's identity: speed, window, T_max, seed; the
grid may grow on ``--resume``), ``cells/<world>/<cell>.csv`` (one row per mission,
``TeamBatchResult.rows``, rewritten atomically after every chunk of missions: a resumed cell
goes on from its first missing mission) beside ``<cell>.json`` (the cell), and, after each
run, over every stored cell: ``team-study.csv`` (one row per cell: its parameters and
``TeamSummary``) and ``team-study.md`` (the tables and the two targets of issue 16).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rfseek.engine.summary import TeamSummary, team_summary
from rfseek.engine.team import TeamBatchResult
from rfseek.errors import ConfigError, OutputError
from rfseek.outputs import atomic_write_text, check_output_folder, folder_entries

from .store import _csv_text as csv_text

__all__ = [
    "STUDY_FILE",
    "WORLDS",
    "TeamCell",
    "TeamStudyConfig",
    "TeamStudyRow",
    "run_team_study",
    "stored_rows",
    "study_cells",
    "team_study_markdown",
]

STUDY_FILE = "team-study.json"
WORLDS: dict[str, dict[str, Any]] = {
    "office": {"map": {"name": "office-120x75"}},
    "realistic": {
        "map": {"name": "office-rooms-120x75"},
        "channel": {"pathloss": "3gpp-38.901-inh"},
        "episode": {"success": "radius"},
    },
}
"""The worlds of the study: run configs' map, channel and episode sections (the paper and
realistic presets' worlds, ``experiments.presets``)."""


@dataclass(frozen=True)
class TeamStudyConfig:
    """The study's identity (``team-study.json``): what every cell shares."""

    speed_mps: float = 1.0
    window_s: float = 1.0
    t_max_s: float = 600.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("speed_mps", "window_s", "t_max_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                flag = "--" + name.replace("_", "-")
                raise ConfigError(f"{flag} must be a positive number, got {v!r}")
        if self.seed < 0:
            raise ConfigError(f"--seed must be >= 0, got {self.seed}")


@dataclass(frozen=True)
class TeamCell:
    """One cell of the study and how many missions it flies."""

    world: str
    navigator: str
    uavs: int
    sources: int
    motion: str
    starts: str
    missions: int

    @property
    def name(self) -> str:
        """The cell's file stem."""
        safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in self.navigator)
        return f"{safe}-k{self.uavs}-m{self.sources}-{self.motion}-{self.starts}"


def study_cells(
    worlds: Sequence[tuple[str, int]],
    navigators: Sequence[str],
    uavs: Sequence[int],
    sources: Sequence[int],
    motions: Sequence[str],
    starts: Sequence[str],
) -> list[TeamCell]:
    """The grid's cells in the order they run: world by world, then motion, M, K, starts,
    navigator (a K = 1 cell once, under ``entry``; see the module doc)."""
    for w, n in worlds:
        if w not in WORLDS:
            raise ConfigError(f"--worlds: {w!r} is not one of {', '.join(WORLDS)}")
        if n < 1:
            raise ConfigError(f"--missions for {w!r} must be >= 1, got {n}")
    for rule in starts:
        if rule not in ("entry", "spread"):
            raise ConfigError(f"--starts: {rule!r} is not entry or spread")
    cells: dict[TeamCell, None] = {}
    for w, n in worlds:
        for motion in motions:
            for m in sources:
                for k in uavs:
                    for rule in starts:
                        for nav in navigators:
                            r = "entry" if k == 1 else rule
                            cells[TeamCell(w, nav, k, m, motion, r, n)] = None
    return list(cells)


def check_team_study_folder(out: Path, config: TeamStudyConfig, *, resume: bool) -> None:
    """Refuse a folder that is not this study's (one line, nothing written)."""
    check_output_folder(out, option="--out")
    stored = out / STUDY_FILE
    if not resume:
        if folder_entries(out):
            raise OutputError(
                f"--out {out}: not an empty folder; add --resume to continue the study stored "
                "there, or choose a new folder (nothing was written)"
            )
        return
    if not stored.is_file():
        if folder_entries(out):
            raise OutputError(f"--out {out}: holds no {STUDY_FILE}, so no team study to resume")
        return
    try:
        have = json.loads(stored.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise OutputError(f"--out {out}: {STUDY_FILE} is unreadable ({exc})") from None
    want = asdict(config)
    if have != want:
        diff = ", ".join(
            f"{k} {have.get(k)!r} → {v!r}" for k, v in want.items() if have.get(k) != v
        )
        raise ConfigError(
            f"--resume: the study in {out} was run with other settings ({diff}); give the "
            "stored ones or use a new folder"
        )


def _read_rows(path: Path) -> list[dict[str, str]]:
    if not path.is_file():
        return []
    with path.open(encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


def result_from_rows(rows: Sequence[dict[str, str]], uavs: int, sources: int) -> TeamBatchResult:
    """A ``TeamBatchResult`` from its stored rows (``TeamBatchResult.rows``, as text)."""

    def col(name: str, dtype: type) -> Any:
        if dtype is bool:
            return np.array([r[name] == "true" for r in rows], dtype=np.bool_)
        return np.array([dtype(float(r[name])) for r in rows], dtype=dtype)

    def cols(pattern: str, n: int, dtype: type) -> Any:
        return np.stack([col(pattern.format(j + 1), dtype) for j in range(n)], axis=1)

    return TeamBatchResult(
        mission=col("mission", np.int64), time_s=col("time_s", np.float64),
        success=col("success", bool), epochs=col("epochs", np.int64),
        found_time_s=cols("source{}_found_s", sources, np.float64),
        found_by=cols("source{}_found_by", sources, np.int64) - 1,
        metres_flown=cols("uav{}_metres_flown", uavs, np.float64),
        redraws=np.zeros((len(rows), uavs), dtype=np.int64),  # stored as the team's total
        oracle_time_s=col("oracle_time_s", np.float64),
    )  # fmt: skip


@dataclass(frozen=True)
class TeamStudyRow:
    """One stored cell and its summary."""

    cell: TeamCell
    summary: TeamSummary

    def as_row(self) -> dict[str, Any]:
        """The cell's parameters, then its summary (one flat row)."""
        c = self.cell
        head = {
            "world": c.world, "navigator": c.navigator, "uavs": c.uavs, "sources": c.sources,
            "source_motion": c.motion, "starts": c.starts,
        }  # fmt: skip
        row = {k: v for k, v in self.summary.as_row().items() if not k.startswith("source")}
        return {**head, **row}


def run_team_study(
    config: TeamStudyConfig,
    cells: Sequence[TeamCell],
    out: Path,
    *,
    workers: int = 1,
    chunk: int | None = None,
    on_progress: Callable[[str], None] = lambda _line: None,
) -> list[TeamStudyRow]:
    """Fly every cell's missing missions, ``chunk`` at a time (default 6 per worker: a pool of
    processes starts per chunk, ``engine.team.run_team_batch``), each chunk stored at once;
    return every stored cell's summary and write the tables."""
    from rfseek.engine.team import TeamSpec, run_team_batch

    from .config import validate_run

    chunk = chunk or 6 * workers
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / STUDY_FILE, json.dumps(asdict(config), indent=2) + "\n")
    for cell in cells:
        path = out / "cells" / cell.world / f"{cell.name}.csv"
        stored = _read_rows(path)
        if len(stored) >= cell.missions:
            continue
        atomic_write_text(path.with_suffix(".json"), json.dumps(asdict(cell), indent=2) + "\n")
        data: dict[str, Any] = {
            "navigator": {"name": cell.navigator}, "speed_mps": config.speed_mps,
            "window_s": config.window_s, "episodes": cell.missions, "seed": config.seed,
        }  # fmt: skip
        for key, section in WORLDS[cell.world].items():
            data[key] = dict(section)
        data.setdefault("episode", {})["t_max_s"] = config.t_max_s
        spec = validate_run(data).build_spec()
        team = TeamSpec(
            episode=spec, n_uavs=cell.uavs, n_sources=cell.sources, motion=cell.motion,
            start_rule=cell.starts,
        )  # fmt: skip
        while len(stored) < cell.missions:
            first = len(stored)
            n = min(chunk, cell.missions - first)
            result = run_team_batch(
                team, n, config.seed, first_mission=first, workers=min(workers, n)
            )
            stored = stored + [{k: _text(v) for k, v in r.items()} for r in result.rows()]
            atomic_write_text(path, csv_text(list(stored[0]), stored))
            on_progress(f"{cell.world} {cell.name}: {len(stored)}/{cell.missions} missions")
    rows = stored_rows(out)
    table = [r.as_row() for r in rows]
    atomic_write_text(out / "team-study.csv", csv_text(list(table[0]), table))
    atomic_write_text(out / "team-study.md", team_study_markdown(rows, config))
    return rows


def stored_rows(out: Path) -> list[TeamStudyRow]:
    """Every stored cell of the study in ``out`` (``cells/<world>/<cell>.json`` and its rows,
    as many missions as it asked for, or as are stored), in its running order."""
    rows = []
    for meta in sorted((out / "cells").glob("*/*.json")):
        cell = TeamCell(**json.loads(meta.read_text(encoding="utf-8")))
        stored = _read_rows(meta.with_suffix(".csv"))[: cell.missions]
        if stored:
            result = result_from_rows(stored, cell.uavs, cell.sources)
            rows.append(TeamStudyRow(cell, team_summary(result)))
    return rows


def _text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _t(v: float) -> str:
    return "> T_max" if v == math.inf else f"{v:.0f}"


def _ratio(v: float) -> str:
    return "> T_max" if v == math.inf else f"{v:.2f}×"


def team_study_markdown(rows: Sequence[TeamStudyRow], config: TeamStudyConfig) -> str:
    """The study's tables (one per world and motion) and the two targets of issue 16."""
    lines = [
        "# Team study (issue 16)",
        "",
        f"v = {config.speed_mps:g} m/s, T_S = {config.window_s:g} s, T_max = "
        f"{config.t_max_s:g} s, seed {config.seed}. Censored medians over missions (a "
        "truncated mission ranked last); ratio = mission time over the team oracle "
        "(docs/model.md §10.6).",
    ]
    groups: dict[tuple[str, str], list[TeamStudyRow]] = {}
    for r in rows:
        groups.setdefault((r.cell.world, r.cell.motion), []).append(r)
    for (world, motion), group in groups.items():
        lines += [
            "",
            f"## {world}, {motion} sources",
            "",
            "| navigator | K | M | starts | missions | all found | median time [s] | "
            "oracle [s] | ratio |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for r in sorted(group, key=lambda r: (r.cell.sources, r.cell.starts, r.cell.uavs)):
            c, s = r.cell, r.summary
            lines.append(
                f"| {c.navigator} | {c.uavs} | {c.sources} | {c.starts} | {s.n} | "
                f"{s.success_rate:.0%} | {_t(s.median_time_s)} | {s.median_oracle_time_s:.0f} "
                f"| {_ratio(s.median_ratio)} |"
            )
    lines += ["", "## Targets", "", *target_lines(rows)]
    return "\n".join(lines) + "\n"


def target_lines(rows: Sequence[TeamStudyRow]) -> list[str]:
    """Issue 16's two targets, per world and start rule, from the stored cells."""
    by = {
        (
            r.cell.world,
            r.cell.navigator,
            r.cell.uavs,
            r.cell.sources,
            r.cell.motion,
            r.cell.starts,
        ): r
        for r in rows
    }
    out = []
    for world in dict.fromkeys(r.cell.world for r in rows):
        base = by.get((world, "bayes", 1, 1, "still", "entry"))
        for rule in ("spread", "entry"):
            team = by.get((world, "bayes-team", 4, 1, "still", rule))
            if base and team and base.summary.n == team.summary.n:
                a, b = team.summary.median_time_s, base.summary.median_time_s
                ratio = a / b if math.isfinite(a) and math.isfinite(b) else math.nan
                verdict = "met" if ratio <= 0.6 else "missed"
                out.append(
                    f"- {world}, {rule} starts: bayes-team K = 4 finds one still source in "
                    f"{_t(a)} s (median), bayes K = 1 in {_t(b)} s: {ratio:.2f}× "
                    f"(target ≤ 0.6×: {verdict})"
                )
            three = by.get((world, "bayes-team", 4, 3, "still", rule))
            if three:
                ratio = three.summary.median_ratio
                verdict = "met" if ratio <= 1.3 else "missed"
                out.append(
                    f"- {world}, {rule} starts: bayes-team K = 4, M = 3 still sources at "
                    f"{_ratio(ratio)} the team oracle (median; target ≤ 1.3×: {verdict})"
                )
    return out or ["- (the cells of the targets are not stored yet)"]
