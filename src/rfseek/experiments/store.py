"""The result store: one folder per sweep, written cell by cell, atomically, resumable.

Layout::

    DIR/
      config.toml          the resolved config (every default written out)
      manifest.json        versions, git commit, root seed, machine, start and end times
      cells/<cell-id>.csv  one row per episode (``rfseek.engine.RESULT_COLUMNS``)
      summary.csv          one row per finished cell (``SUMMARY_COLUMNS``), in config order

A cell file appears only once the cell is complete (temporary file in the same folder,
fsync, ``os.replace``), so a killed sweep leaves finished cells and nothing half-written.
Summaries are computed from the stored rows, so a resumed sweep's tables are byte-identical
to an uninterrupted one's.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from rfseek.engine import RESULT_COLUMNS, BatchResult, Summary, summarize
from rfseek.errors import ConfigError

from .config import Cell, SweepConfig, config_differences, dumps_config, loads_config

__all__ = [
    "CELL_COLUMNS",
    "SUMMARY_COLUMNS",
    "CellSummary",
    "SweepStore",
    "atomic_write_text",
    "read_summary",
    "result_from_rows",
]

CONFIG_FILE = "config.toml"
MANIFEST_FILE = "manifest.json"
SUMMARY_FILE = "summary.csv"
CELLS_DIR = "cells"
CELL_COLUMNS = ("cell_id", "navigator", "agent", "speed_mps", "window_s", "step_m")
SUMMARY_COLUMNS = (*CELL_COLUMNS, *(f.name for f in fields(Summary)))
_INT_FIELDS = {"n", "successes"}


_UMASK = os.umask(0)
os.umask(_UMASK)


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the whole new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; results are for sharing
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    try:  # make the rename itself durable
        dir_fd = os.open(path.parent, os.O_RDONLY)
    except OSError:  # pragma: no cover - not on POSIX
        return
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def _csv_text(columns: Sequence[str], rows: Iterable[Mapping[str, Any]]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell_text(row[k]) for k in columns})
    return buf.getvalue()


def _cell_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float | np.floating):
        return repr(float(value))  # round-trips exactly
    return str(value)


def result_from_rows(rows: Sequence[Mapping[str, Any]], oracle_time_s: float) -> BatchResult:
    """A ``BatchResult`` (without Q-tables) from per-episode rows."""
    n = len(rows)

    def col(name: str, dtype: Any) -> Any:
        return np.array([rows[i][name] for i in range(n)], dtype=dtype)

    return BatchResult(
        episode=col("episode", np.int64),
        time_s=col("time_s", np.float64),
        success=col("success", np.bool_),
        epochs=col("epochs", np.int64),
        metres_flown=col("metres_flown", np.float64),
        redraws=col("redraws", np.int64),
        final_distance_m=col("final_distance_m", np.float64),
        q_tables=np.zeros((n, 0, 8)),
        oracle_time_s=float(oracle_time_s),
    )


def _parse_cell_csv(path: Path) -> list[dict[str, Any]]:
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        if tuple(reader.fieldnames or ()) != RESULT_COLUMNS:
            raise ConfigError(
                f"{path}: not a cell table (columns {reader.fieldnames}); delete it to rerun "
                "the cell"
            )
        rows: list[dict[str, Any]] = []
        for raw in reader:
            rows.append(
                {
                    "episode": int(raw["episode"]),
                    "time_s": float(raw["time_s"]),
                    "success": raw["success"] == "true",
                    "epochs": int(raw["epochs"]),
                    "metres_flown": float(raw["metres_flown"]),
                    "redraws": int(raw["redraws"]),
                    "final_distance_m": float(raw["final_distance_m"]),
                    "oracle_time_s": float(raw["oracle_time_s"]),
                    "time_ratio": float(raw["time_ratio"]),
                }
            )
    return rows


@dataclass(frozen=True)
class CellSummary:
    """One row of ``summary.csv``: which cell, and its ``Summary``."""

    cell_id: str
    navigator: str  # label
    agent: str  # registry name
    speed_mps: float
    window_s: float
    step_m: float  # v·T_S [m]
    summary: Summary

    def as_row(self) -> dict[str, Any]:
        """The row as written to ``summary.csv``."""
        head = {
            "cell_id": self.cell_id,
            "navigator": self.navigator,
            "agent": self.agent,
            "speed_mps": self.speed_mps,
            "window_s": self.window_s,
            "step_m": self.step_m,
        }
        return {**head, **self.summary.as_dict()}

    @classmethod
    def from_row(cls, row: Mapping[str, str]) -> CellSummary:
        """Parse one ``summary.csv`` row."""
        values = {
            f.name: int(row[f.name]) if f.name in _INT_FIELDS else float(row[f.name])
            for f in fields(Summary)
        }
        return cls(
            cell_id=row["cell_id"],
            navigator=row["navigator"],
            agent=row["agent"],
            speed_mps=float(row["speed_mps"]),
            window_s=float(row["window_s"]),
            step_m=float(row["step_m"]),
            summary=Summary(**values),  # type: ignore[arg-type]
        )


def read_summary(root: str | os.PathLike[str]) -> list[CellSummary]:
    """The rows of a sweep folder's ``summary.csv``."""
    path = Path(root) / SUMMARY_FILE
    if not path.is_file():
        raise ConfigError(f"{path}: no summary; run the sweep first (rfseek sweep ... --out)")
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        if tuple(reader.fieldnames or ()) != SUMMARY_COLUMNS:
            raise ConfigError(f"{path}: not a sweep summary (columns {reader.fieldnames})")
        return [CellSummary.from_row(r) for r in reader]


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _git_commit() -> str | None:
    """The commit of the source tree rfseek runs from, if it is a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = out.stdout.strip()
    return commit if out.returncode == 0 and commit else None


def _environment() -> dict[str, Any]:
    import numba

    from rfseek import __version__

    return {
        "rfseek": __version__,
        "git_commit": _git_commit(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "numba": numba.__version__,
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(),
            "node": platform.node(),
        },
    }


class SweepStore:
    """A sweep's folder. Open it with ``SweepStore.open``; write cells as they finish."""

    def __init__(self, root: Path, config: SweepConfig) -> None:
        self.root = root
        self.config = config

    @property
    def cells_dir(self) -> Path:
        """``DIR/cells``."""
        return self.root / CELLS_DIR

    def cell_path(self, cell_id: str) -> Path:
        """``DIR/cells/<cell-id>.csv``."""
        return self.cells_dir / f"{cell_id}.csv"

    @staticmethod
    def holds_results(root: Path) -> bool:
        """Whether a folder holds (part of) a sweep."""
        return (root / CONFIG_FILE).exists() or (root / CELLS_DIR).exists()

    @classmethod
    def open(cls, root: str | os.PathLike[str], config: SweepConfig, *, resume: bool) -> SweepStore:
        """Create the folder, or reopen it with ``resume`` if it holds the same config.

        Refused: a folder that holds results without ``resume`` (no silent overwrite), and
        with ``resume`` a folder whose config differs (what differs is listed).
        """
        path = Path(root)
        if path.exists() and not path.is_dir():
            raise ConfigError(f"--out {path}: exists and is not a folder; choose another path")
        if cls.holds_results(path):
            if not resume:
                raise ConfigError(
                    f"--out {path}: holds results of an earlier sweep; continue it with "
                    "--resume, or choose a new folder (nothing was overwritten)"
                )
            stored = cls._stored_config(path)
            diff = config_differences(stored, config)
            if diff:
                lines = "\n".join(f"  - {d}" for d in diff)
                raise ConfigError(
                    f"--out {path}: its config differs from this one (folder → this):\n{lines}\n"
                    f"Use a new --out folder for the new config, or resume with the folder's "
                    f"own config: {path / CONFIG_FILE}"
                )
            store = cls(path, stored)
            store._clean_temporaries()
            store._update_manifest(resumed=True)
            return store
        store = cls(path, config)
        path.mkdir(parents=True, exist_ok=True)
        store.cells_dir.mkdir(exist_ok=True)
        atomic_write_text(path / CONFIG_FILE, dumps_config(config))
        store._update_manifest(resumed=False)
        return store

    @staticmethod
    def _stored_config(path: Path) -> SweepConfig:
        file = path / CONFIG_FILE
        if not file.is_file():
            raise ConfigError(
                f"--out {path}: has cells/ but no {CONFIG_FILE}; it is not a sweep this "
                "version wrote: choose a new folder"
            )
        return loads_config(file.read_bytes(), source=str(file))

    def _clean_temporaries(self) -> None:
        """Remove temporary files a killed run left behind."""
        for folder in (self.root, self.cells_dir):
            if folder.is_dir():
                for tmp in folder.glob(".*.tmp"):
                    tmp.unlink(missing_ok=True)
        self.cells_dir.mkdir(exist_ok=True)

    def _read_manifest(self) -> dict[str, Any]:
        try:
            data = json.loads((self.root / MANIFEST_FILE).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}
        return data if isinstance(data, dict) else {}

    def _update_manifest(self, *, resumed: bool, finished: bool = False) -> None:
        manifest = self._read_manifest() if resumed or finished else {}
        now = _now()
        if not manifest:
            manifest = {
                "sweep": self.config.name,
                "root_seed": self.config.seed,
                "cells": self.config.n_cells,
                "episodes_per_cell": self.config.episodes,
                "started_utc": now,
                "finished_utc": None,
                "runs": [],
            }
        runs = manifest.setdefault("runs", [])
        if finished:
            if runs:
                runs[-1]["ended_utc"] = now
            manifest["finished_utc"] = now
        else:
            env = _environment()
            runs.append({"started_utc": now, "ended_utc": None, **env})
            manifest.update(env)  # the latest run's versions and machine
        atomic_write_text(
            self.root / MANIFEST_FILE, json.dumps(manifest, indent=2, sort_keys=False) + "\n"
        )

    def completed(self) -> set[str]:
        """Ids of the cells whose tables are stored."""
        if not self.cells_dir.is_dir():
            return set()
        return {p.stem for p in self.cells_dir.glob("*.csv") if not p.name.startswith(".")}

    def write_cell(self, cell: Cell, rows: Sequence[Mapping[str, Any]]) -> None:
        """Store a finished cell's per-episode rows, atomically."""
        if len(rows) != self.config.episodes:
            raise ValueError(
                f"cell {cell.cell_id}: {len(rows)} rows, expected {self.config.episodes}"
            )
        atomic_write_text(self.cell_path(cell.cell_id), _csv_text(RESULT_COLUMNS, rows))

    def read_cell(self, cell: Cell) -> BatchResult:
        """A stored cell's rows as a ``BatchResult``; a table of the wrong size is refused."""
        path = self.cell_path(cell.cell_id)
        rows = _parse_cell_csv(path)
        if [r["episode"] for r in rows] != list(range(self.config.episodes)):
            raise ConfigError(
                f"{path}: holds {len(rows)} episodes, expected 0..{self.config.episodes - 1}; "
                "delete the file and resume to rerun the cell"
            )
        oracle = rows[0]["oracle_time_s"] if rows else math.nan
        return result_from_rows(rows, oracle)

    def cell_summary(self, cell: Cell) -> CellSummary:
        """The summary of a stored cell, from its stored rows."""
        return CellSummary(
            cell_id=cell.cell_id,
            navigator=cell.navigator,
            agent=cell.agent,
            speed_mps=cell.speed_mps,
            window_s=cell.window_s,
            step_m=cell.spec.step_m,
            summary=summarize(self.read_cell(cell)),
        )

    def write_summary(self, cells: Sequence[Cell]) -> list[CellSummary]:
        """Rewrite ``summary.csv`` from the stored cells among ``cells`` (config order)."""
        done = self.completed()
        rows = [self.cell_summary(c) for c in cells if c.cell_id in done]
        atomic_write_text(
            self.root / SUMMARY_FILE, _csv_text(SUMMARY_COLUMNS, [r.as_row() for r in rows])
        )
        return rows

    def finish(self) -> None:
        """Record the end time in the manifest."""
        self._update_manifest(resumed=True, finished=True)
