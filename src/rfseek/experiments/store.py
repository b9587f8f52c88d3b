"""The result store: one folder per sweep, written cell by cell, atomically, resumable.

Layout::

    DIR/
      config.toml          the resolved config (every default written out)
      manifest.json        versions, git commit, root seed, machine, start and end times
      cells/<cell-id>.csv  one row per episode (``rfseek.engine.result_columns``)
      summary.csv          one row per finished cell (``SUMMARY_COLUMNS``), in config order
      .rfseek.lock         the writer's lock (``filelock``); .rfseek.lock.holder: who holds it

A cell file appears only once the cell is complete (``rfseek.outputs``: temporary file in
the same folder, fsync, ``os.replace``), so a killed sweep leaves finished cells and nothing
half-written. Summaries are computed from the stored rows, so a resumed sweep's tables are
byte-identical to an uninterrupted one's.

The store knows what it stored: the manifest's ``inputs`` list the files the config reads
(role, absolute path, sha256), and a resume whose input changed is refused, naming it. A cell
file is read back strictly (header, field count, types, booleans exactly ``true``/``false``,
finite floats, episodes ``0..n-1``, a final newline); a damaged one is not counted as stored
and is re-run on resume. One writer at a time: ``open`` takes the folder's lock without
waiting and refuses, naming the holder, when another run holds it.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import platform
import socket
import subprocess
import sys
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, fields
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from filelock import FileLock, Timeout

from rfseek.engine import (
    RESULT_COLUMNS,
    STATE1_COLUMN,
    STATE1_FIELDS,
    BatchResult,
    Summary,
    result_columns,
    summarize,
)
from rfseek.errors import ConfigError, OutputError
from rfseek.outputs import (
    TEMPORARY_GLOBS,
    atomic_write_text,
    check_output_folder,
    folder_entries,
)

from .config import Cell, SweepConfig, config_differences, dumps_config, loads_config

__all__ = [
    "CELL_COLUMNS",
    "RADIUS_SUMMARY_COLUMNS",
    "SUMMARY_COLUMNS",
    "CellSummary",
    "DamagedCell",
    "DamagedCellError",
    "InputFile",
    "StoreLockedError",
    "SweepStore",
    "atomic_write_text",
    "cell_columns",
    "folder_lock",
    "input_files",
    "input_paths",
    "parse_cell_file",
    "read_summary",
    "result_from_rows",
    "summary_columns",
]

CONFIG_FILE = "config.toml"
MANIFEST_FILE = "manifest.json"
SUMMARY_FILE = "summary.csv"
CELLS_DIR = "cells"
LOCK_FILE = ".rfseek.lock"
HOLDER_FILE = ".rfseek.lock.holder"
STORE_FILES = (LOCK_FILE, HOLDER_FILE)  # not results: a folder with only these is empty
INPUTS_KEY = "inputs"  # the manifest's list of input files with their digests
CELL_COLUMNS = ("cell_id", "navigator", "agent", "speed_mps", "window_s", "step_m")
SUMMARY_COLUMNS = (*CELL_COLUMNS, *(f.name for f in fields(Summary) if f.name not in STATE1_FIELDS))
RADIUS_SUMMARY_COLUMNS = (*SUMMARY_COLUMNS, *STATE1_FIELDS)  # radius rule: the s = 1 event last


def summary_columns(config: SweepConfig) -> tuple[str, ...]:
    """``summary.csv``'s columns: the s = 1 event is appended under the radius rule only."""
    return RADIUS_SUMMARY_COLUMNS if config.episode.success == "radius" else SUMMARY_COLUMNS


def cell_columns(config: SweepConfig) -> tuple[str, ...]:
    """A cell file's columns (``rfseek.engine.result_columns`` of the config's success rule)."""
    return result_columns(config.episode.success == "radius")


_INT_FIELDS = {"n", "successes"}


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

    state1 = col(STATE1_COLUMN, np.float64) if n and STATE1_COLUMN in rows[0] else None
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
        state1_time_s=state1,
    )


_INT_COLUMNS = ("episode", "epochs", "redraws")  # integers >= 0
_FINITE_COLUMNS = ("time_s", "metres_flown", "final_distance_m", "oracle_time_s")
_FLOAT_COLUMNS = ("time_ratio",)  # any number: NaN where the episode was truncated
_BOOL_TEXT = {"true": True, "false": False}


class DamagedCellError(ConfigError):
    """A stored cell file that is not a complete, well-formed table."""


def _field(path: Path, line: int, name: str, text: str) -> Any:
    """One field of a cell row, parsed and checked; raises ``DamagedCellError``."""
    where = f"{path}: line {line}, column {name}"
    if name in _INT_COLUMNS:
        if not (text.isascii() and text.isdigit()):
            raise DamagedCellError(f"{where}: {text!r} is not an integer >= 0")
        return int(text)
    if name == "success":
        if text not in _BOOL_TEXT:
            raise DamagedCellError(f"{where}: {text!r} is not true or false")
        return _BOOL_TEXT[text]
    try:
        value = float(text)
    except ValueError:
        raise DamagedCellError(f"{where}: {text!r} is not a number") from None
    if name in _FINITE_COLUMNS and not math.isfinite(value):
        raise DamagedCellError(f"{where}: {text!r} is not a finite number")
    return value


def parse_cell_file(
    path: Path, episodes: int, columns: Sequence[str] = RESULT_COLUMNS
) -> list[dict[str, Any]]:
    """A stored cell's rows, checked strictly; raises ``DamagedCellError`` naming the fault.

    The file must be UTF-8 with the header ``columns`` (``cell_columns``), exactly ``episodes`` rows
    numbered 0..episodes-1 with one field per column, integers, booleans ``true``/``false``,
    finite floats where a time or distance is stored, and end with a newline (a file cut
    mid-row does not).
    """
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DamagedCellError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise DamagedCellError(f"{path}: cannot be read ({exc.strerror})") from None
    if not text.endswith("\n"):
        raise DamagedCellError(f"{path}: does not end with a newline (cut mid-row)")
    records = list(csv.reader(io.StringIO(text, newline="")))
    columns = tuple(columns)
    if records and tuple(records[0]) == RESULT_COLUMNS and STATE1_COLUMN in columns:
        raise DamagedCellError(
            f"{path}: written before rfseek recorded the s = 1 time ({STATE1_COLUMN}) of a "
            f"radius-rule episode; it is run again on resume"
        )
    if not records or tuple(records[0]) != columns:
        head = records[0] if records else []
        raise DamagedCellError(f"{path}: not a cell table (columns {head})")
    rows: list[dict[str, Any]] = []
    for line, record in enumerate(records[1:], start=2):
        if len(record) != len(columns):
            raise DamagedCellError(
                f"{path}: line {line} has {len(record)} fields, expected {len(columns)}"
            )
        rows.append(
            {name: _field(path, line, name, t) for name, t in zip(columns, record, strict=True)}
        )
    if [r["episode"] for r in rows] != list(range(episodes)):
        raise DamagedCellError(
            f"{path}: holds {len(rows)} episodes, expected 0..{episodes - 1} in order"
        )
    return rows


@dataclass(frozen=True)
class DamagedCell:
    """A cell file found damaged: which, and what is wrong (it is re-run on resume)."""

    cell_id: str
    path: Path
    reason: str  # the DamagedCellError message (names the file)


@dataclass(frozen=True)
class InputFile:
    """A file a sweep reads: its role (``map``), absolute path and content digest."""

    role: str
    path: str
    sha256: str

    def as_dict(self) -> dict[str, str]:
        """As recorded in the manifest's ``inputs``."""
        return {"role": self.role, "path": self.path, "sha256": self.sha256}


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def input_paths(config: SweepConfig) -> list[tuple[str, Path]]:
    """(role, path) of every file ``config`` reads: the map, when it is a file; a radio map."""
    from rfseek.world import builtin_names

    found: list[tuple[str, Path]] = []
    if config.map.name not in builtin_names():
        found.append(("map", Path(config.map.name).resolve()))
    if config.channel.radio_map is not None:
        found.append(("radio map", Path(config.channel.radio_map).resolve()))
    return found


def input_files(config: SweepConfig) -> list[InputFile]:
    """Every input file of ``config`` with its sha256 (a missing file is a ``ConfigError``)."""
    files = []
    for role, path in input_paths(config):
        try:
            files.append(InputFile(role, str(path), _sha256(path)))
        except OSError as exc:
            raise ConfigError(f"{role} {path}: cannot be read ({exc.strerror})") from None
    return files


class StoreLockedError(OutputError):
    """Another run holds the store's lock."""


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
            if f.name in row  # the s = 1 fields: radius-rule sweeps only (else NaN)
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
        if tuple(reader.fieldnames or ()) not in (SUMMARY_COLUMNS, RADIUS_SUMMARY_COLUMNS):
            raise ConfigError(f"{path}: not a sweep summary (columns {reader.fieldnames})")
        return [CellSummary.from_row(r) for r in reader]


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def acquire_folder_lock(root: Path, what: str = "folder") -> FileLock:
    """Take ``root``'s lock without waiting, or refuse naming the holder; records the holder.

    One lock for every writer of a results folder (a sweep's store, a comparison, a study):
    a second writer is refused with one line, never blocked and never interleaved.
    """
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"--out {root}: cannot create it ({exc.strerror})") from None
    lock = FileLock(root / LOCK_FILE, timeout=0)
    try:
        lock.acquire(blocking=False)
    except Timeout:
        raise StoreLockedError(
            f"--out {root}: another rfseek run is writing this {what} "
            f"({_holder(root)}); wait for it to end, or stop it and resume"
        ) from None
    holder = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "since_utc": _now(),
        "command": " ".join(["rfseek", *sys.argv[1:]]),
    }
    atomic_write_text(root / HOLDER_FILE, json.dumps(holder) + "\n")
    return lock


def release_folder_lock(root: Path, lock: FileLock) -> None:
    """Drop the holder record and release ``lock`` (from ``acquire_folder_lock``)."""
    (root / HOLDER_FILE).unlink(missing_ok=True)
    lock.release()


@contextmanager
def folder_lock(root: Path, what: str = "folder") -> Iterator[None]:
    """``acquire_folder_lock`` for the duration of a ``with`` block."""
    lock = acquire_folder_lock(root, what)
    try:
        yield
    finally:
        release_folder_lock(root, lock)


def _holder(root: Path) -> str:
    try:
        h = json.loads((root / HOLDER_FILE).read_text(encoding="utf-8"))
        return f"pid {h['pid']} on {h['host']} since {h['since_utc']}: {h['command']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "holder unknown"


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

    from rfseek._version import __version__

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


def _warn(message: str) -> None:
    warnings.warn(message, stacklevel=3)


class SweepStore:
    """A sweep's folder. Open it with ``SweepStore.open``; write cells as they finish.

    An opened store holds the folder's lock until ``close`` (or the end of a ``with``).
    """

    def __init__(self, root: Path, config: SweepConfig) -> None:
        self.root = root
        self.config = config
        self.damaged: tuple[DamagedCell, ...] = ()  # found by the last ``completed``
        self._lock: FileLock | None = None
        self._parsed: dict[str, tuple[tuple[int, int], list[dict[str, Any]]]] = {}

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
    def open(
        cls,
        root: str | os.PathLike[str],
        config: SweepConfig,
        *,
        resume: bool,
        on_warning: Callable[[str], None] | None = None,
    ) -> SweepStore:
        """Create the folder, or reopen it with ``resume`` if it holds the same config.

        Refused: a path that is not a folder or cannot be written, a non-empty folder that
        is not a sweep, a folder that holds results without ``resume`` (no silent
        overwrite), a folder another run is writing (its lock is held), and with ``resume``
        a folder whose config differs or whose input files changed (what differs is
        listed). Damaged cell files are reported through ``on_warning`` (default:
        ``warnings.warn``) and not counted as stored.
        """
        path = Path(root)
        cls.check(path, config, resume=resume)  # refuse before creating anything
        store = cls(path, config)
        store._acquire()
        try:
            stored = cls.check(path, config, resume=resume)  # again, now that no one writes
            holds = stored is not None
            if stored is not None:
                store.config = stored
            if holds:
                inputs = store._check_inputs()
                store._clean_temporaries()
                store.completed()
                warn = on_warning or _warn
                for bad in store.damaged:
                    warn(f"damaged cell file, it will be run again: {bad.reason}")
                store._update_manifest(resumed=True, inputs=inputs)
            else:
                inputs = input_files(config)
                store.cells_dir.mkdir(parents=True, exist_ok=True)
                atomic_write_text(path / CONFIG_FILE, dumps_config(config))
                store._update_manifest(resumed=False, inputs=inputs)
        except BaseException:
            store.close()
            raise
        return store

    @classmethod
    def check(
        cls, root: str | os.PathLike[str], config: SweepConfig, *, resume: bool
    ) -> SweepConfig | None:
        """The refusals of ``open`` that need no lock; the stored config (None: a new store).

        Creates nothing: a command calls it before its first expensive step.
        """
        path = Path(root)
        check_output_folder(path, option="--out")
        holds = cls.holds_results(path)
        entries = folder_entries(path, ignore=STORE_FILES)
        if entries and not holds:
            shown = ", ".join(entries[:3]) + (", …" if len(entries) > 3 else "")
            raise OutputError(
                f"--out {path}: a non-empty folder that is not an rfseek sweep ({shown}); "
                "choose a new or empty folder (nothing was written)"
            )
        if not holds:
            return None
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
        return stored

    # ------------------------------------------------------------ the lock

    def _acquire(self) -> None:
        """Take the folder's lock without waiting, or refuse naming the holder."""
        self._lock = acquire_folder_lock(self.root)

    def close(self) -> None:
        """Release the folder's lock (a store opened with ``open``); idempotent."""
        if self._lock is None:
            return
        release_folder_lock(self.root, self._lock)
        self._lock = None

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ inputs

    def _check_inputs(self) -> list[InputFile]:
        """Refuse a resume whose input files changed; the inputs to record."""
        now = input_files(self.config)
        recorded = self._read_manifest().get(INPUTS_KEY)
        if not isinstance(recorded, list):
            return now  # a store from before digests: record them from now on
        current = {(f.role, f.path): f.sha256 for f in now}
        changed = []
        for entry in recorded:
            if not isinstance(entry, dict):
                continue
            key = (str(entry.get("role")), str(entry.get("path")))
            digest = current.get(key)
            if digest != entry.get("sha256"):
                was = str(entry.get("sha256"))[:12]
                is_now = digest[:12] if digest else "missing"
                changed.append(f"  - {key[0]} {key[1]}: sha256 {was}… when stored, {is_now}… now")
        if changed:
            lines = "\n".join(changed)
            raise ConfigError(
                f"--out {self.root}: an input file changed since the sweep stored its cells:\n"
                f"{lines}\nRestore the file to resume, or run the new input into a new --out "
                "folder"
            )
        return now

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
        """Remove temporary files a killed run left behind (the lock is held)."""
        for folder in (self.root, self.cells_dir, self.root / "figures"):
            if folder.is_dir():
                for pattern in TEMPORARY_GLOBS:
                    for tmp in folder.glob(pattern):
                        tmp.unlink(missing_ok=True)
        self.cells_dir.mkdir(exist_ok=True)

    def _read_manifest(self) -> dict[str, Any]:
        try:
            data = json.loads((self.root / MANIFEST_FILE).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}
        return data if isinstance(data, dict) else {}

    def _update_manifest(
        self,
        *,
        resumed: bool,
        finished: bool = False,
        interrupted: bool = False,
        inputs: Sequence[InputFile] | None = None,
    ) -> None:
        manifest = self._read_manifest() if resumed or finished or interrupted else {}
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
        if inputs is not None:
            manifest[INPUTS_KEY] = [f.as_dict() for f in inputs]
        runs = manifest.setdefault("runs", [])
        if finished or interrupted:
            if runs:
                runs[-1]["ended_utc"] = now
                if interrupted:
                    runs[-1]["interrupted"] = True
            if finished:
                manifest["finished_utc"] = now
        else:
            env = _environment()
            runs.append({"started_utc": now, "ended_utc": None, **env})
            manifest.update(env)  # the latest run's versions and machine
        atomic_write_text(
            self.root / MANIFEST_FILE, json.dumps(manifest, indent=2, sort_keys=False) + "\n"
        )

    def _rows(self, cell_id: str) -> list[dict[str, Any]]:
        """A cell file's checked rows (cached while the file is unchanged)."""
        path = self.cell_path(cell_id)
        st = path.stat()
        key = (st.st_mtime_ns, st.st_size)
        hit = self._parsed.get(cell_id)
        if hit is not None and hit[0] == key:
            return hit[1]
        rows = parse_cell_file(path, self.config.episodes, cell_columns(self.config))
        self._parsed[cell_id] = (key, rows)
        return rows

    def completed(self) -> set[str]:
        """Ids of the cells whose tables are stored and read back whole.

        Damaged files are left out (they are run again) and listed in ``self.damaged``.
        """
        if not self.cells_dir.is_dir():
            self.damaged = ()
            return set()
        done: set[str] = set()
        damaged: list[DamagedCell] = []
        for p in sorted(self.cells_dir.glob("*.csv")):
            if p.name.startswith("."):
                continue
            try:
                self._rows(p.stem)
            except DamagedCellError as exc:
                damaged.append(DamagedCell(p.stem, p, str(exc)))
            except OSError:
                continue  # removed meanwhile
            else:
                done.add(p.stem)
        self.damaged = tuple(damaged)
        return done

    def write_cell(self, cell: Cell, rows: Sequence[Mapping[str, Any]]) -> None:
        """Store a finished cell's per-episode rows, atomically."""
        if len(rows) != self.config.episodes:
            raise ValueError(
                f"cell {cell.cell_id}: {len(rows)} rows, expected {self.config.episodes}"
            )
        text = _csv_text(cell_columns(self.config), rows)
        atomic_write_text(self.cell_path(cell.cell_id), text)

    def read_cell(self, cell: Cell) -> BatchResult:
        """A stored cell's rows as a ``BatchResult``; a damaged table is refused, named."""
        try:
            rows = self._rows(cell.cell_id)
        except DamagedCellError as exc:
            raise DamagedCellError(
                f"{exc}; resume the sweep (--resume) to run the cell again"
            ) from None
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
            self.root / SUMMARY_FILE,
            _csv_text(summary_columns(self.config), [r.as_row() for r in rows]),
        )
        return rows

    def finish(self) -> None:
        """Record the end time of the run and of the sweep in the manifest."""
        self._update_manifest(resumed=True, finished=True)

    def interrupted(self) -> None:
        """Record the end time of an interrupted run in the manifest."""
        self._update_manifest(resumed=True, interrupted=True)
