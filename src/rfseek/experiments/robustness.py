"""The robustness study: every navigator against shadowing, wall loss and where the source is.

A grid of stored comparisons (``experiments.compare``) on ``office-rooms-120x75`` with the
COST 231 multi-wall model (docs/model.md §9.3, §9.10): shadowing σ ∈ {0, 3, 6, 9} dB ×
wall loss none / light / heavy (every wall crossed costs 0, 3.4 or 6.9 dB: COST 231's
L_w1 and L_w2 for light and heavy walls) × source placements (``SOURCES``), at one speed
and window, success within r_v of the source (the radius rule). The oracle follows the
source (``map.source_m``).

A *column* is one (source, wall loss, σ); each (column, navigator) is its own comparison
folder ``DIR/columns/<source>/<wall>-sigma<σ>/<navigator>/`` (compare's store, lock and
resume), so navigators can be added or re-run alone: ``--agents bayes-robust --resume``
adds that navigator's rows, ``--redo`` drops its stored folders first (after its code
changed). Every navigator's episode i of a column flies the same fading and shadowing
(compare's common random numbers: one stream per cell, the same for every navigator).

``DIR`` holds ``study.json`` (the study's identity: map, model, grid, episodes, speed,
window, T_max, seed; not the navigators), ``columns/``, and, after each run, over every
stored folder: ``robustness.csv`` (one row per navigator and column), ``robustness.md``
(per source, one row per navigator, one column per wall loss and σ) and the figures
``robustness-<family>.png`` (``plots.robustness``, drawn by the caller).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from rfseek.errors import ConfigError, OutputError
from rfseek.outputs import atomic_write_text, check_output_folder, folder_entries

from .compare import COMPARE_FILE, CompareCell, CompareConfig, run_compare
from .store import STORE_FILES, folder_lock

__all__ = [
    "FAMILIES",
    "SOURCES",
    "STUDY_FILE",
    "WALL_LOSSES_DB",
    "Source",
    "StudyConfig",
    "StudyOutcome",
    "StudyRow",
    "check_study_folder",
    "family_of",
    "run_study",
    "stored_rows",
    "study_csv",
    "study_markdown",
]

STUDY_FILE = "study.json"
COLUMNS_DIR = "columns"
OUTPUT_FILES = ("robustness.csv", "robustness.md")
MAP_NAME = "office-rooms-120x75"
PATHLOSS = "cost231-multiwall"
# Loss per wall crossed [dB], every material alike: the COST 231 multi-wall model's L_w1 =
# 3.4 dB (light walls) and L_w2 = 6.9 dB (heavy walls), COST 231 final report ch. 4.7 (the
# defaults of world.materials, docs/model.md §9.1).
WALL_LOSSES_DB = {"none": 0.0, "light": 3.4, "heavy": 6.9}
SIGMAS_DB = (0.0, 3.0, 6.0, 9.0)
WALL_FLAGS = ("heavy", "light", "glass", "door")


@dataclass(frozen=True)
class Source:
    """A source placement on ``office-rooms-120x75``: its name, (x, y) [m] and why."""

    name: str
    x_m: float
    y_m: float
    note: str


# The start is (2.25, 2.25) m, the south-west corner of the aisle ring. Oracle flight length
# to within r_v = 5 m and the walls a straight line from the start crosses (heavy, light,
# glass, door), from world.oracle and world.crossings.
SOURCES = {
    s.name: s
    for s in (
        Source("near-room", 25.25, 40.25, "a room west of centre, 44 m straight from the start, "
               "6 walls (1 heavy, 4 light, 1 door); oracle 50 m"),
        Source("mid-aisle", 60.25, 25.25, "the south cross aisle at mid-floor, 62 m, 10 walls "
               "(6 heavy, 4 light); oracle 71 m; LOS along the aisle"),
        Source("mid-room", 60.25, 43.25, "a room at the floor's centre, 71 m, 12 walls "
               "(7 heavy, 3 light, 1 glass, 1 door); oracle 87 m"),
        Source("far-corner", 117.75, 72.75, "the built-in source: the aisle corner farthest "
               "from the start, 135 m, 22 walls; oracle 167 m"),
    )
}  # fmt: skip
DEFAULT_SOURCES = ("near-room", "mid-room", "far-corner")  # near / middle / far

# Navigator families: one figure each.
FAMILIES = {
    "paper": ("q-varying", "q-fixed", "single-state", "random-walk"),
    "texplore": ("texplore", "texplore-table1"),
    "gradient": ("gradient",),
    "bayes": ("bayes", "bayes-ptx", "bayes-nomap"),
    "bayes-robust": ("bayes-robust", "bayes-robust-nomap"),
}


def family_of(agent: str) -> str:
    """The figure a navigator is drawn in (its own name if it is in no family)."""
    return next((f for f, names in FAMILIES.items() if agent in names), agent)


def _label(value: float) -> str:
    return f"{value:g}"


@dataclass(frozen=True)
class StudyConfig:
    """The study's identity (``study.json``): everything but which navigators ran."""

    sources: tuple[str, ...] = DEFAULT_SOURCES
    walls: tuple[str, ...] = tuple(WALL_LOSSES_DB)
    sigmas_db: tuple[float, ...] = SIGMAS_DB
    episodes: int = 10
    speed_mps: float = 2.0
    window_s: float = 1.0
    t_max_s: float = 600.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name, known in (("sources", SOURCES), ("walls", WALL_LOSSES_DB)):
            values = getattr(self, name)
            if not values:
                raise ConfigError(f"study: {name} needs at least one value")
            unknown = [v for v in values if v not in known]
            if unknown:
                raise ConfigError(
                    f"study: unknown {name} {', '.join(unknown)}; choose from {', '.join(known)}"
                )
        for name in ("sources", "walls", "sigmas_db"):
            values = getattr(self, name)
            if len(set(values)) != len(values):
                raise ConfigError(f"study: repeated values in {name} {list(values)}")
        if not self.sigmas_db:
            raise ConfigError("study: sigmas_db needs at least one value")
        self.compare_config("gradient", self.sources[0], self.walls[0], self.sigmas_db[0])

    def columns(self) -> list[tuple[str, str, float]]:
        """(source, wall loss, σ) in table order."""
        return [(s, w, g) for s in self.sources for w in self.walls for g in self.sigmas_db]

    def compare_config(self, agent: str, source: str, wall: str, sigma_db: float) -> CompareConfig:
        """The comparison of one navigator in one column (checked by the sweep schema)."""
        loss = WALL_LOSSES_DB[wall]
        channel: dict[str, Any] = {"pathloss": PATHLOSS, "shadowing_db": float(sigma_db)}
        channel |= {f"wall_loss_{m}_db": loss for m in WALL_FLAGS}
        s = SOURCES[source]
        return CompareConfig(
            maps=(MAP_NAME,), navigators=(agent,), speeds_mps=(self.speed_mps,),
            windows_s=(self.window_s,), episodes=self.episodes, seed=self.seed,
            success="radius", t_max_s=self.t_max_s, channel=channel, source_m=(s.x_m, s.y_m),
        )  # fmt: skip

    def folder(self, root: Path, agent: str, source: str, wall: str, sigma_db: float) -> Path:
        """``DIR/columns/<source>/<wall>-sigma<σ>/<navigator>``."""
        return root / COLUMNS_DIR / source / f"{wall}-sigma{_label(sigma_db)}" / agent

    def as_dict(self) -> dict[str, Any]:
        """Plain values (what ``study.json`` holds), with the placements' coordinates."""
        data = asdict(self)
        for key in ("sources", "walls", "sigmas_db"):
            data[key] = list(data[key])
        return {
            "study": "robustness", "map": MAP_NAME, "pathloss": PATHLOSS,
            "wall_losses_db": {w: WALL_LOSSES_DB[w] for w in self.walls},
            "source_m": {s: [SOURCES[s].x_m, SOURCES[s].y_m] for s in self.sources},
            **data,
        }  # fmt: skip


@dataclass(frozen=True)
class StudyRow:
    """One navigator in one column: its best (only) cell."""

    agent: str
    source: str
    wall: str
    sigma_db: float
    cell: CompareCell

    def row(self) -> dict[str, object]:
        """The CSV row: the column's keys, then the comparison cell's row."""
        return {"source": self.source, "wall": self.wall,
                "wall_loss_db": WALL_LOSSES_DB[self.wall], "sigma_db": self.sigma_db,
                **self.cell.row()}  # fmt: skip


@dataclass(frozen=True)
class StudyOutcome:
    """What a run of the study left in its folder."""

    root: Path
    rows: tuple[StudyRow, ...]  # every stored navigator and column
    ran: int  # comparisons that ran cells now
    skipped: int  # comparisons stored whole before


def check_study_folder(out: Path, config: StudyConfig, *, resume: bool) -> bool:
    """The refusals that need no lock; whether ``out`` already holds this study.

    Refused: a path that cannot be a folder, a non-empty folder that is not a robustness
    study, an earlier study without ``resume``, a study of another config. Creates nothing.
    """
    check_output_folder(out, option="--out")
    entries = folder_entries(out, ignore=STORE_FILES)
    known = (STUDY_FILE, COLUMNS_DIR, *OUTPUT_FILES)
    foreign = [n for n in entries if n not in known and not _is_figure(n)]
    holds = STUDY_FILE in entries
    if foreign or (entries and not holds):
        shown = ", ".join((foreign or entries)[:3]) + (", …" if len(entries) > 3 else "")
        raise OutputError(
            f"--out {out}: a non-empty folder that is not an rfseek robustness study ({shown}); "
            "choose a new or empty folder (nothing was written)"
        )
    if not holds:
        return False
    if not resume:
        raise ConfigError(
            f"--out {out}: holds an earlier robustness study; continue it (or add navigators) "
            "with --resume, or choose a new folder (nothing was overwritten)"
        )
    try:
        stored = json.loads((out / STUDY_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError(
            f"--out {out}: cannot read {STUDY_FILE} ({exc}); choose a new folder"
        ) from None
    now = config.as_dict()
    if not isinstance(stored, dict):
        raise ConfigError(f"--out {out}: {STUDY_FILE} is not a study; choose a new folder")
    keys = [*now, *(k for k in stored if k not in now)]
    diff = [f"  - {k}: {stored.get(k)!r} → {now.get(k)!r}" for k in keys
            if stored.get(k) != now.get(k)]  # fmt: skip
    if diff:
        lines = "\n".join(diff)
        raise ConfigError(
            f"--out {out}: it holds another robustness study (folder → this):\n{lines}\n"
            "Use a new --out folder, or resume with the folder's own options"
        )
    return True


def _is_figure(name: str) -> bool:
    return name.startswith("robustness-") and name.endswith((".png", ".pdf"))


def _complete(folder: Path) -> bool:
    """Whether a comparison folder holds its finished table."""
    return (folder / COMPARE_FILE).is_file() and (folder / "compare.csv").is_file()


def _read_cell(folder: Path) -> CompareCell | None:
    """The one cell of a finished comparison folder, from its ``compare.csv``."""
    from rfseek.engine import Summary

    try:
        with (folder / "compare.csv").open(encoding="utf-8", newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError:
        return None
    if len(rows) != 1:
        return None
    r = rows[0]
    fields = Summary.__dataclass_fields__
    values: dict[str, Any] = {}
    for name, f in fields.items():
        if name not in r:
            return None
        values[name] = int(r[name]) if f.type in ("int", int) else float(r[name])
    return CompareCell(
        r["map"], r["agent"], float(r["speed_mps"]), float(r["window_s"]), Summary(**values),
        float(r["wall_s"]) if r.get("wall_s") not in (None, "", "nan") else math.nan,
    )  # fmt: skip


def stored_rows(config: StudyConfig, out: Path) -> list[StudyRow]:
    """Every navigator's finished comparison in every column of ``out`` (table order)."""
    rows: list[StudyRow] = []
    agents: list[str] = []
    for source, wall, sigma in config.columns():
        column = config.folder(out, "x", source, wall, sigma).parent
        if column.is_dir():
            agents += [p.name for p in sorted(column.iterdir()) if p.name not in agents]
    order = {a: k for k, a in enumerate(a for names in FAMILIES.values() for a in names)}
    agents.sort(key=lambda a: (order.get(a, len(order)), a))
    for source, wall, sigma in config.columns():
        for agent in agents:
            folder = config.folder(out, agent, source, wall, sigma)
            if not _complete(folder):
                continue
            cell = _read_cell(folder)
            if cell is not None:
                rows.append(StudyRow(agent, source, wall, sigma, cell))
    return rows


def run_study(
    config: StudyConfig,
    agents: Sequence[str],
    out: str | os.PathLike[str],
    *,
    resume: bool = False,
    redo: bool = False,
    workers: int | None = 1,
    on_progress: Callable[[str], None] | None = None,
) -> StudyOutcome:
    """Run every (column, navigator) comparison of ``agents`` not yet stored in ``out``.

    ``redo``: drop the stored folders of ``agents`` first (needs ``resume``). The tables are
    rewritten over every stored navigator, the figures are the caller's
    (``plots.robustness``). An interrupt keeps every finished cell; ``resume`` goes on.
    """
    if not agents:
        raise ConfigError("--agents needs at least one navigator")
    if len(set(agents)) != len(agents):
        raise ConfigError(f"--agents: repeated navigators in {list(agents)}")
    if redo and not resume:
        raise ConfigError("--redo drops stored navigators of an earlier study: add --resume")
    root = Path(out)
    check_study_folder(root, config, resume=resume)
    for agent in agents:  # every navigator checked by the schema before anything runs
        config.compare_config(agent, *config.columns()[0])
    ran = skipped = 0
    with folder_lock(root, "study"):
        check_study_folder(root, config, resume=resume)
        atomic_write_text(root / STUDY_FILE, json.dumps(config.as_dict(), indent=2) + "\n")
        if redo:
            for agent in agents:
                for column in config.columns():
                    folder = config.folder(root, agent, *column)
                    if folder.is_dir():
                        shutil.rmtree(folder)
        for column in config.columns():
            for agent in agents:
                folder = config.folder(root, agent, *column)
                cfg = config.compare_config(agent, *column)
                start = time.perf_counter()
                if _complete(folder):
                    skipped += 1
                    continue
                outcome = run_compare(cfg, folder, resume=folder.exists(), workers=workers)
                ran += 1
                if on_progress is not None:
                    source, wall, sigma = column
                    c = outcome.cells[0]
                    on_progress(
                        f"{source} · {wall} walls · σ {sigma:g} dB · {agent}: "
                        f"{_ratio(c.censored_median_ratio)} ({c.summary.success_rate:.0%}), "
                        f"{time.perf_counter() - start:.1f} s"
                    )
        rows = stored_rows(config, root)
        atomic_write_text(root / "robustness.csv", study_csv(rows))
        atomic_write_text(root / "robustness.md", study_markdown(config, rows))
    return StudyOutcome(root, tuple(rows), ran, skipped)


def _ratio(value: float) -> str:
    return "> T_max" if value == math.inf else ("–" if math.isnan(value) else f"{value:.2f}×")


def study_csv(rows: Sequence[StudyRow]) -> str:
    """One CSV row per navigator and column (a header only when none is stored)."""
    buf = io.StringIO(newline="")
    if not rows:
        return "source,wall,wall_loss_db,sigma_db,agent\n"
    table = [r.row() for r in rows]
    writer = csv.DictWriter(buf, fieldnames=list(table[0]))
    writer.writeheader()
    writer.writerows(table)
    return buf.getvalue()


def study_markdown(config: StudyConfig, rows: Sequence[StudyRow]) -> str:
    """Per source: one row per navigator, one column per (wall loss, σ): ratio (success)."""
    head = (
        f"# rfseek robustness study: {MAP_NAME}, {PATHLOSS}, v = {config.speed_mps:g} m/s, "
        f"T_S = {config.window_s:g} s, {config.episodes} episodes per cell, seed "
        f"{config.seed}, success within r_v = 5 m, T_max {config.t_max_s:g} s\n\n"
        "Each entry: censored median flight time / the oracle's (success rate). Wall loss per "
        "wall crossed: " + ", ".join(f"{w} {WALL_LOSSES_DB[w]:g} dB" for w in config.walls) + ".\n"
    )
    parts = [head]
    by_key = {(r.source, r.wall, r.sigma_db, r.agent): r for r in rows}
    agents = list(dict.fromkeys(r.agent for r in rows))
    for source in config.sources:
        s = SOURCES[source]
        oracle = next((r.cell.summary.oracle_time_s for r in rows if r.source == source), None)
        o_text = f", oracle {oracle:.0f} s" if oracle is not None else ""
        parts.append(f"\n## {source}: source at ({s.x_m:g}, {s.y_m:g}) m{o_text}\n\n{s.note}.\n\n")
        cols = [(w, g) for w in config.walls for g in config.sigmas_db]
        parts.append(
            "| navigator | "
            + " | ".join(f"{w}, σ {g:g}" for w, g in cols)
            + " |\n"
            + "|---|"
            + "---:|" * len(cols)
            + "\n"
        )
        for agent in agents:
            cells = []
            for w, g in cols:
                r = by_key.get((source, w, g, agent))
                if r is None:
                    cells.append("")
                    continue
                ok = r.cell.summary.success_rate
                cells.append(f"{_ratio(r.cell.censored_median_ratio)} ({ok:.0%})")
            parts.append(f"| {agent} | " + " | ".join(cells) + " |\n")
    return "".join(parts)
