"""Navigators against the oracle: a comparison is a stored experiment, like a sweep.

A ``CompareConfig`` is maps × navigators × speeds × windows, ``episodes`` per cell from one
root seed. It expands to one ``SweepConfig`` per map, each run by ``run_sweep`` into its own
result store ``DIR/maps/<k>-<map>/`` (per-episode cell files, manifest with input digests,
lock, resume). Every cell draws from stream (): episode i of every navigator on a map flies
the same fading field (common random numbers, docs/model.md §5.4). The Python navigators'
cells run side by side on processes.

The folder ``DIR`` holds ``compare.json`` (the config), ``maps/`` (the stores), and, once
every cell is stored: ``compare.csv`` (one row per cell: the ``Summary`` fields),
``compare.md`` (per map, navigator and speed: the best window, docs/model.md §5.5) and the
figure ``compare.png`` / ``.pdf`` (drawn by the caller). ``DIR`` has its own lock; a second
run into it waits for nothing and is refused.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from rfseek.engine import Summary
from rfseek.errors import ConfigError, OutputError
from rfseek.outputs import atomic_write_text, check_output_folder, folder_entries
from rfseek.world import builtin_names

from .best import best_per_group
from .config import SweepConfig, build_cells, validate_config
from .store import STORE_FILES, SweepStore, folder_lock
from .sweep import SweepMonitor, run_sweep

__all__ = [
    "COMPARE_FILE",
    "DEFAULT_AGENTS",
    "OUTPUT_FILES",
    "CompareCell",
    "CompareConfig",
    "CompareOutcome",
    "best_windows",
    "compare_csv",
    "compare_markdown",
    "run_compare",
]

DEFAULT_AGENTS = (
    "q-varying", "q-fixed", "single-state", "random-walk", "texplore", "texplore-table1",
    "gradient", "bayes", "bayes-ptx",
)  # fmt: skip
COMPARE_FILE = "compare.json"
MAPS_DIR = "maps"
OUTPUT_FILES = ("compare.csv", "compare.md", "compare.png", "compare.pdf")
FOLDER_FILES = (COMPARE_FILE, MAPS_DIR, *OUTPUT_FILES)


@dataclass(frozen=True)
class CompareConfig:
    """A comparison: every navigator at every speed and window on every map."""

    maps: tuple[str, ...]  # built-in map names or map files
    navigators: tuple[str, ...]  # registry names
    speeds_mps: tuple[float, ...]
    windows_s: tuple[float, ...]
    episodes: int = 10  # per cell
    seed: int = 0  # shared by every cell
    success: str = "state"
    t_max_s: float = 3600.0
    channel: dict[str, Any] = field(default_factory=dict)  # the [channel] table of a sweep
    source_m: tuple[float, float] | None = None  # moves every map's source [m] (map.source_m)

    def __post_init__(self) -> None:
        for name in ("maps", "navigators", "speeds_mps", "windows_s"):
            values = getattr(self, name)
            if not values:
                raise ConfigError(f"compare: {name} needs at least one value")
            if len(set(values)) != len(values):
                raise ConfigError(f"compare: repeated values in {name} {list(values)}")
        self.sweep_configs()  # the sweep schema's bounds

    def sweep_config(self, map_name: str) -> SweepConfig:
        """The sweep of one map (validated by the sweep schema)."""
        return validate_config(
            {
                "name": "compare",
                "episodes": self.episodes,
                "seed": self.seed,
                "speeds_mps": list(self.speeds_mps),
                "windows_s": list(self.windows_s),
                "map": {"name": _map_path(map_name)}
                | ({} if self.source_m is None else {"source_m": list(self.source_m)}),
                "channel": dict(self.channel),
                "episode": {"success": self.success, "t_max_s": self.t_max_s},
                "navigators": [{"name": n} for n in self.navigators],
            },
            source="compare",
        )

    def sweep_configs(self) -> list[SweepConfig]:
        """One sweep per map, in map order."""
        return [self.sweep_config(m) for m in self.maps]

    def as_dict(self) -> dict[str, Any]:
        """Plain values (what ``compare.json`` holds)."""
        data = asdict(self)
        for key in ("maps", "navigators", "speeds_mps", "windows_s"):
            data[key] = list(data[key])
        data["maps"] = [_map_path(m) for m in self.maps]
        if self.source_m is None:
            del data["source_m"]  # a comparison stored before sources moved reads the same
        else:
            data["source_m"] = list(self.source_m)
        return data


def _map_path(name: str) -> str:
    """A map file as an absolute path (a resume from another folder finds it); names as given."""
    if name in builtin_names():
        return name
    path = Path(name)
    return str(path.resolve()) if path.exists() else name


def _slug(k: int, name: str) -> str:
    stem = Path(name).stem if name not in builtin_names() else name
    return f"{k:02d}-{re.sub(r'[^A-Za-z0-9._-]+', '_', stem)[:60]}"


def store_folders(config: CompareConfig, out: Path) -> list[Path]:
    """``DIR/maps/<k>-<map>`` of every map."""
    return [out / MAPS_DIR / _slug(k, m) for k, m in enumerate(config.maps)]


@dataclass(frozen=True)
class CompareCell:
    """One cell of a comparison: where, who, how fast, which window, and its summary."""

    map_name: str
    agent: str
    speed_mps: float
    window_s: float
    summary: Summary
    wall_s: float = math.nan  # time the cell took to run [s] (NaN: stored by an earlier run)

    @property
    def censored_median_ratio(self) -> float:
        """Median time over all episodes (truncated ranked last) over the oracle's [-]."""
        return self.summary.median_time_s / self.summary.oracle_time_s

    def row(self) -> dict[str, object]:
        """The CSV row: the cell's keys, then every ``Summary`` field."""
        keys = {"map": self.map_name, "agent": self.agent, "speed_mps": self.speed_mps,
                "window_s": self.window_s}  # fmt: skip
        return {**keys, "censored_median_ratio": self.censored_median_ratio,
                **self.summary.as_dict(), "wall_s": self.wall_s}  # fmt: skip


@dataclass(frozen=True)
class CompareOutcome:
    """What a finished comparison left in its folder."""

    root: Path
    cells: tuple[CompareCell, ...]  # map, navigator, speed, window order
    ran: int  # cells run now
    skipped: int  # cells already stored (resume)


def best_windows(cells: Sequence[CompareCell]) -> list[CompareCell]:
    """Per (map, navigator, speed), the cell of the best window (docs/model.md §5.5)."""
    return best_per_group(
        cells,
        group=lambda c: (c.map_name, c.agent, c.speed_mps),
        summary=lambda c: c.summary,
        window_s=lambda c: c.window_s,
    )


def _ratio(value: float) -> str:
    return "> T_max" if value == math.inf else ("–" if math.isnan(value) else f"{value:.2f}×")


def compare_markdown(cells: Sequence[CompareCell]) -> str:
    """Markdown table of the best window of every (map, navigator, speed)."""
    lines = [
        "| map | navigator | v [m/s] | best T_S [s] | success | median time / oracle "
        "| mean time / oracle (successes) | metres flown | windows: median time / oracle |",
        "|---|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for best in best_windows(cells):
        s = best.summary
        others = sorted(
            (c for c in cells if (c.map_name, c.agent, c.speed_mps)
             == (best.map_name, best.agent, best.speed_mps)),
            key=lambda c: c.window_s,
        )  # fmt: skip
        by_window = ", ".join(
            f"{c.window_s:g} s: {_ratio(c.censored_median_ratio)} ({c.summary.success_rate:.0%})"
            for c in others
        )
        lines.append(
            f"| {best.map_name} | {best.agent} | {best.speed_mps:g} | {best.window_s:g} | "
            f"{s.success_rate:.0%} ({s.successes}/{s.n}) | {_ratio(best.censored_median_ratio)} "
            f"| {_ratio(s.mean_ratio)} | {s.mean_metres_flown:.0f} | {by_window} |"
        )
    return "\n".join(lines) + "\n"


def compare_csv(cells: Sequence[CompareCell]) -> str:
    """One CSV row per cell."""
    rows = [c.row() for c in cells]
    buf = io.StringIO(newline="")
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def compare_header(config: CompareConfig, wall_s: float) -> str:
    """The title line of ``compare.md``."""
    return (
        f"# rfseek compare: {config.episodes} episodes per cell, seed {config.seed}, success "
        f"rule `{config.success}`, T_max {config.t_max_s:g} s; wall {wall_s:.1f} s\n\n"
    )


def check_compare_folder(out: Path, config: CompareConfig, *, resume: bool) -> bool:
    """The refusals that need no lock; whether ``out`` already holds this comparison.

    Refused: a path that cannot be a folder, a non-empty folder that is not a comparison
    (or holds files that are not compare's), an earlier comparison without ``resume``, a
    comparison of another config, and every refusal of the maps' stores. Creates nothing.
    """
    check_output_folder(out, option="--out")
    entries = folder_entries(out, ignore=STORE_FILES)
    foreign = [n for n in entries if n not in FOLDER_FILES]
    holds = COMPARE_FILE in entries
    if foreign or (entries and not holds):
        shown = ", ".join((foreign or entries)[:3]) + (", …" if len(entries) > 3 else "")
        raise OutputError(
            f"--out {out}: a non-empty folder that is not an rfseek comparison ({shown}); "
            "choose a new or empty folder (nothing was written)"
        )
    if holds:
        if not resume:
            raise ConfigError(
                f"--out {out}: holds an earlier comparison; continue it with --resume, or "
                "choose a new folder (nothing was overwritten)"
            )
        stored = _stored(out)
        now = config.as_dict()
        keys = [*now, *(k for k in stored if k not in now)]
        diff = [
            f"  - {k}: {stored.get(k)!r} → {now.get(k)!r}"
            for k in keys
            if stored.get(k) != now.get(k)
        ]
        if diff:
            lines = "\n".join(diff)
            raise ConfigError(
                f"--out {out}: it holds another comparison (folder → this):\n{lines}\n"
                "Use a new --out folder, or resume with the folder's own options"
            )
    for cfg, folder in zip(config.sweep_configs(), store_folders(config, out), strict=True):
        SweepStore.check(folder, cfg, resume=resume)
    return holds


def _stored(out: Path) -> dict[str, Any]:
    try:
        data = json.loads((out / COMPARE_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError(
            f"--out {out}: cannot read {COMPARE_FILE} ({exc}); choose a new folder"
        ) from None
    if not isinstance(data, dict):
        raise ConfigError(f"--out {out}: {COMPARE_FILE} is not a comparison; choose a new folder")
    return data


class _AllMaps:
    """One progress for every map's sweep (``SweepMonitor``)."""

    def __init__(self, outer: SweepMonitor, total: int) -> None:
        self.outer = outer
        self.outer.start(total, 0)
        self.map_name = ""

    def start(self, total_episodes: int, done_episodes: int) -> None:
        self.outer.advance(done_episodes)

    def cell(self, cell_id: str) -> None:
        self.outer.cell(f"{self.map_name} · {cell_id}")

    def advance(self, episodes: int) -> None:
        self.outer.advance(episodes)


def kept_cells(config: CompareConfig, out: Path) -> int:
    """Cells stored whole in ``out``'s map stores."""
    folders = store_folders(config, out)
    return sum(
        len(SweepStore(f, cfg).completed())
        for cfg, f in zip(config.sweep_configs(), folders, strict=True)
    )


def run_compare(
    config: CompareConfig,
    out: str | os.PathLike[str],
    *,
    resume: bool = False,
    workers: int | None = None,
    monitor: SweepMonitor | None = None,
    on_warning: Callable[[str], None] | None = None,
) -> CompareOutcome:
    """Run every cell not yet stored in ``out``; write ``compare.csv`` and ``compare.md``.

    On ``KeyboardInterrupt`` (and SIGTERM, as ``Terminated``) the finished cells are kept in
    their stores and the interrupt propagates; ``--resume`` goes on from them. The figure is
    the caller's (``plots.compare.compare_figure``).
    """
    import time

    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}; or leave it out (all cores)")
    root = Path(out)
    check_compare_folder(root, config, resume=resume)  # before anything is created
    configs = config.sweep_configs()
    folders = store_folders(config, root)
    for cfg in configs:
        build_cells(cfg)  # every map and navigator checked before the first cell runs
    start = time.perf_counter()
    with folder_lock(root):
        check_compare_folder(root, config, resume=resume)  # again, now that no one writes
        atomic_write_text(root / COMPARE_FILE, json.dumps(config.as_dict(), indent=2) + "\n")
        total = sum(c.total_episodes for c in configs)
        all_maps = _AllMaps(monitor, total) if monitor is not None else None
        cells: list[CompareCell] = []
        ran = skipped = 0
        for cfg, folder in zip(configs, folders, strict=True):
            map_name = build_cells(cfg)[0].spec.plan.name
            if all_maps is not None:
                all_maps.map_name = map_name
            outcome = run_sweep(
                cfg, folder, resume=resume, workers=workers, monitor=all_maps,
                on_warning=on_warning, common_stream=True, python_cells_on_processes=True,
            )  # fmt: skip
            ran, skipped = ran + len(outcome.ran), skipped + len(outcome.skipped)
            cells += [
                CompareCell(
                    map_name,
                    s.agent,
                    s.speed_mps,
                    s.window_s,
                    s.summary,
                    outcome.walls_s.get(s.cell_id, math.nan),
                )
                for s in outcome.summaries
            ]
        wall_s = time.perf_counter() - start
        atomic_write_text(root / "compare.csv", compare_csv(cells))
        atomic_write_text(
            root / "compare.md", compare_header(config, wall_s) + compare_markdown(cells)
        )
    return CompareOutcome(root, tuple(cells), ran, skipped)
