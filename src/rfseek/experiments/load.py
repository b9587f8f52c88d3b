"""Results as tables: every stored episode (or cell summary) as one tidy pandas DataFrame.

``load(PATH)`` reads, strictly read-only, any result rfseek writes:

- a sweep or reproduction folder (``config.toml`` + ``cells/``, ``experiments/store.py``);
- a comparison folder (``compare.json`` + ``maps/<k>-<map>/``, one store per map);
- a robustness study folder (``study.json`` + ``columns/<source>/<wall>-sigma<σ>/<agent>/``,
  one comparison each);
- the CSV of ``rfseek run`` (its parameters come from the ``<out>.json`` beside it, which
  ``run`` writes; a CSV without one gives the episode columns only);
- team results (a team run's CSV, a ``study team`` folder): one row per *mission* instead,
  with the per-source and per-UAV columns (``experiments.load_team``).

One row per episode. The columns, in this order (docs/model.md §5.2, §5.7):

- where it comes from: ``source`` and ``wall`` (a study's placement and wall-loss label);
- the cell's parameters: ``cell_id``, ``navigator`` (the label), ``agent`` (registry name),
  ``map``, ``speed_mps``, ``window_s``, ``step_m`` (v·T_S), ``seed``, every channel setting
  under its config name (``p_tx_dbm``, ``pathloss``, … ``los_rule``; unset optional numbers
  NaN), the episode rules (``obstacle_rule``, ``success_rule`` — the config's
  ``episode.success`` —, ``success_radius_m``, ``t_max_s``, ``stop_margin_m``), the map's
  overrides (``map_cell_m``, ``start_x_m``, ``start_y_m``, ``source_x_m``, ``source_y_m``;
  NaN when not set) and the navigator's overrides as ``nav_<name>`` (``nav_alpha``,
  ``nav_n_trees``, …; only those some navigator of the frame sets);
- the episode's record: ``episode``, ``time_s``, ``success``, ``epochs``, ``metres_flown``,
  ``redraws``, ``final_distance_m``, ``oracle_time_s``, ``time_ratio`` (NaN unless
  successful), ``state1_time_s`` (radius rule only), and ``censored``.

Censoring is explicit: ``time_s`` is the flight time at success *or at truncation*, so for a
truncated episode (``success`` False, ``censored`` True) it is only a lower bound of the time
it would have taken (docs/model.md §5.3). Never average ``time_s`` over all rows; use the
successes, or the censored median of ``load_summary``. Dtypes: integers ``int64``, times and
distances ``float64``, ``success``/``censored``/``los_fading`` ``bool``, names strings.

``load_summary(PATH)`` has one row per cell: the same parameter columns, then every field of
``rfseek.engine.Summary`` computed from the stored rows by ``summarize`` (as ``summary.csv``;
``inf`` = beyond T_max) and ``censored_median_ratio`` (censored median over the oracle time,
what ``rfseek compare`` reports).

Read-only: files are only opened for reading; the manifest, the lock and its holder record
are never touched, no lock is taken (a folder another run is writing is read as it stands:
cells are written atomically, so each is whole or absent), and a read-only copy loads the
same. Cells not yet stored are absent; a damaged cell file is skipped with a
``LoadWarning`` naming it. pandas (and pyarrow for Parquet) come with the ``data`` extra and
are imported on first use.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import tomllib
import types
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union, get_args, get_origin

from rfseek.engine import STATE1_COLUMN, result_columns, summarize
from rfseek.errors import ConfigError, RfseekError

from .cells import cell_id
from .config_schema import ChannelConfig, MapConfig
from .load_team import is_team_result, load_team
from .store import (
    CELLS_DIR,
    CONFIG_FILE,
    DamagedCellError,
    _field,
    parse_cell_file,
    result_from_rows,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "DATA_EXTRA_HINT",
    "EPISODE_DTYPES",
    "LoadWarning",
    "MissingExtraError",
    "load",
    "load_summary",
    "require_pandas",
    "require_pyarrow",
    "run_sidecar",
]

DATA_EXTRA_HINT = "pip install 'rfseek[data]'"
EPISODE_DTYPES = {
    "episode": "int64",
    "time_s": "float64",
    "success": "bool",
    "epochs": "int64",
    "metres_flown": "float64",
    "redraws": "int64",
    "final_distance_m": "float64",
    "oracle_time_s": "float64",
    "time_ratio": "float64",
    STATE1_COLUMN: "float64",
}
COMPARE_FILE = "compare.json"  # experiments.compare.COMPARE_FILE (not imported: it runs sweeps)
STUDY_FILE = "study.json"  # experiments.robustness.STUDY_FILE
RUN_SIDECAR_KIND = "rfseek run"


class MissingExtraError(RfseekError, ImportError):
    """An optional dependency is not installed: names the extra that brings it."""


class LoadWarning(UserWarning):
    """A stored table that could not be read (damaged) and was left out of the frame."""


def require_pandas() -> Any:
    """``pandas``, or one line naming the extra that installs it."""
    try:
        import pandas
    except ImportError:
        raise MissingExtraError(
            f"results as tables need pandas, which is not installed: {DATA_EXTRA_HINT}"
        ) from None
    return pandas


def require_pyarrow() -> Any:
    """``pyarrow`` (Parquet), or one line naming the extra that installs it."""
    try:
        import pyarrow
    except ImportError:
        raise MissingExtraError(
            f"Parquet needs pyarrow, which is not installed: {DATA_EXTRA_HINT} "
            "(or export --format csv)"
        ) from None
    return pyarrow


def run_sidecar(out: Path) -> Path:
    """The parameters file ``rfseek run`` writes beside its CSV: ``<out>.json``."""
    return out.with_name(out.name + ".json")


@dataclass(frozen=True)
class _Table:
    """One cell's stored rows and its keys (where it comes from, its parameters)."""

    keys: dict[str, Any]
    columns: tuple[str, ...]
    rows: list[dict[str, Any]]


# ------------------------------------------------------------------ parameters


def _is_optional_float(annotation: Any) -> bool:
    if get_origin(annotation) in (Union, types.UnionType):
        args = get_args(annotation)
        return float in args and type(None) in args
    return False


_CHANNEL_OPTIONAL_FLOATS = {
    name for name, f in ChannelConfig.model_fields.items() if _is_optional_float(f.annotation)
}


def _xy(value: Any, axis: int) -> float:
    return float(value[axis]) if isinstance(value, list | tuple) else math.nan


def _table(data: Mapping[str, Any], key: str, source: str) -> dict[str, Any]:
    table = data.get(key, {})
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [{key}] is not a table; not a result rfseek wrote")
    return table


def _parameters(data: Mapping[str, Any], source: str) -> dict[str, Any]:
    """The shared parameter columns of a sweep's (or a run's) map, channel and episode tables."""
    from rfseek.params import EpisodeConfig

    try:
        map_cfg = MapConfig.model_validate(_table(data, "map", source))
        channel = ChannelConfig.model_validate(_table(data, "channel", source))
        episode = EpisodeConfig.model_validate(_table(data, "episode", source))
    except ValueError as exc:  # pydantic's ValidationError
        first = str(exc).splitlines()[0]
        raise ConfigError(f"{source}: not a config rfseek wrote ({first})") from None
    out: dict[str, Any] = {"map": map_cfg.name}
    for name, value in channel.model_dump().items():
        out[name] = math.nan if value is None and name in _CHANNEL_OPTIONAL_FLOATS else value
    ep = episode.model_dump()
    out |= {
        "obstacle_rule": ep["obstacle_rule"],
        "success_rule": ep["success"],
        "success_radius_m": ep["success_radius_m"],
        "t_max_s": ep["t_max_s"],
        "stop_margin_m": ep["stop_margin_m"],
        "map_cell_m": math.nan if map_cfg.cell_m is None else map_cfg.cell_m,
        "start_x_m": _xy(map_cfg.start_m, 0),
        "start_y_m": _xy(map_cfg.start_m, 1),
        "source_x_m": _xy(map_cfg.source_m, 0),
        "source_y_m": _xy(map_cfg.source_m, 1),
    }
    return out


def _navigator(nav: Any, source: str) -> tuple[str, str, dict[str, Any]]:
    """(label, registry name, ``nav_<key>`` overrides) of a navigator table, read as stored.

    Not checked against the agent registry: a store of a navigator that is not installed
    here still loads.
    """
    if not isinstance(nav, dict) or not isinstance(nav.get("name"), str):
        raise ConfigError(f"{source}: a navigator table without a name; not a config rfseek wrote")
    name = nav["name"]
    label = nav.get("label") or name
    overrides: dict[str, Any] = {}
    for key, value in nav.items():
        if key in ("name", "label") or value is None:
            continue
        if key == "params" and isinstance(value, dict):
            overrides |= {f"nav_{k}": v for k, v in value.items()}
        elif isinstance(value, list):
            overrides[f"nav_{key}"] = json.dumps(value)
        else:
            overrides[f"nav_{key}"] = value
    return str(label), name, overrides


def _floats(values: Any, key: str, source: str) -> list[float]:
    if not isinstance(values, list) or not values:
        raise ConfigError(f"{source}: {key} is not a list of numbers; not a config rfseek wrote")
    return [float(v) for v in values]


# ------------------------------------------------------------------ the stores


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{path}: cannot be read as a sweep config ({exc})") from None


def _sweep_tables(root: Path, outer: Mapping[str, Any]) -> Iterator[_Table]:
    """The stored cells of one sweep store, in config order."""
    config_file = root / CONFIG_FILE
    data = _read_toml(config_file)
    source = str(config_file)
    params = _parameters(data, source)
    speeds = _floats(data.get("speeds_mps"), "speeds_mps", source)
    windows = _floats(data.get("windows_s"), "windows_s", source)
    episodes, seed = data.get("episodes"), data.get("seed", 0)
    if not isinstance(episodes, int) or not isinstance(seed, int):
        raise ConfigError(f"{source}: episodes or seed is not an integer; not a sweep config")
    navigators = data.get("navigators")
    if not isinstance(navigators, list) or not navigators:
        raise ConfigError(f"{source}: no [[navigators]]; not a sweep config rfseek wrote")
    columns = result_columns(params["success_rule"] == "radius")
    for nav in navigators:
        label, agent, overrides = _navigator(nav, source)
        for v in speeds:
            for w in windows:
                cid = cell_id(label, v, w)
                path = root / CELLS_DIR / f"{cid}.csv"
                if not path.is_file():
                    continue  # not stored (yet)
                try:
                    rows = parse_cell_file(path, episodes, columns)
                except DamagedCellError as exc:
                    warnings.warn(f"{exc}; left out of the table", LoadWarning, stacklevel=4)
                    continue
                keys = {
                    **outer, "cell_id": cid, "navigator": label, "agent": agent,
                    "map": params["map"], "speed_mps": v, "window_s": w, "step_m": v * w,
                    "seed": seed, **params, **overrides,
                }  # fmt: skip
                yield _Table(keys, columns, rows)


def _compare_tables(root: Path, outer: Mapping[str, Any]) -> Iterator[_Table]:
    """Every map store of one comparison, in map order."""
    maps = root / "maps"
    if not maps.is_dir():
        return
    for folder in sorted(p for p in maps.iterdir() if p.is_dir()):
        if (folder / CONFIG_FILE).is_file():
            yield from _sweep_tables(folder, outer)


_SIGMA_FOLDER = re.compile(r"^(?P<wall>.+)-sigma(?P<sigma>[^-]+)$")


def _study_tables(root: Path) -> Iterator[_Table]:
    """Every (column, navigator) comparison of a robustness study, in folder order."""
    columns = root / "columns"
    if not columns.is_dir():
        return
    for source in sorted(p for p in columns.iterdir() if p.is_dir()):
        for column in sorted(p for p in source.iterdir() if p.is_dir()):
            match = _SIGMA_FOLDER.match(column.name)
            wall = match["wall"] if match else column.name
            for agent in sorted(p for p in column.iterdir() if p.is_dir()):
                if (agent / COMPARE_FILE).is_file():
                    yield from _compare_tables(agent, {"source": source.name, "wall": wall})


_RUN_BOOLS = {"true": "true", "false": "false", "True": "true", "False": "false"}


def _run_rows(path: Path) -> tuple[tuple[str, ...], list[dict[str, Any]]]:
    """A ``rfseek run`` CSV's rows, checked like a cell file (``True``/``False`` of files
    written before rfseek spelled booleans one way are read too)."""
    try:
        text = path.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot be read as a results table ({exc})") from None
    records = [r for r in csv.reader(io.StringIO(text, newline="")) if r]
    header = tuple(records[0]) if records else ()
    if header not in (result_columns(False), result_columns(True)):
        raise ConfigError(
            f"{path}: not an rfseek result (columns {list(header)}); give a sweep, reproduce, "
            "compare or study folder, or the CSV of rfseek run"
        )
    rows = []
    for line, record in enumerate(records[1:], start=2):
        if len(record) != len(header):
            raise ConfigError(f"{path}: line {line} has {len(record)} fields, not {len(header)}")
        try:
            rows.append(
                {
                    name: _field(path, line, name, _RUN_BOOLS.get(t, t) if name == "success" else t)
                    for name, t in zip(header, record, strict=True)
                }
            )
        except DamagedCellError as exc:
            raise ConfigError(str(exc)) from None
    return header, rows


def _run_tables(path: Path) -> Iterator[_Table]:
    columns, rows = _run_rows(path)
    keys: dict[str, Any] = {}
    sidecar = run_sidecar(path)
    if sidecar.is_file():
        try:
            meta = json.loads(sidecar.read_text(encoding="utf-8"))
            data = meta["config"]
            speed, window, seed = float(data["speed_mps"]), float(data["window_s"]), data["seed"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ConfigError(f"{sidecar}: not the parameters rfseek run wrote ({exc})") from None
        label, agent, overrides = _navigator(data.get("navigator"), str(sidecar))
        params = _parameters(data, str(sidecar))
        keys = {
            "cell_id": cell_id(label, speed, window), "navigator": label, "agent": agent,
            "map": params["map"], "speed_mps": speed, "window_s": window,
            "step_m": speed * window, "seed": seed, **params, **overrides,
        }  # fmt: skip
    yield _Table(keys, columns, rows)


def _tables(path: str | os.PathLike[str]) -> list[_Table]:
    root = Path(path)
    if root.is_file():
        return list(_run_tables(root))
    if not root.is_dir():
        raise ConfigError(f"{root}: no such file or folder; give an rfseek result (--out of a run)")
    if (root / STUDY_FILE).is_file():
        return list(_study_tables(root))
    if (root / COMPARE_FILE).is_file():
        return list(_compare_tables(root, {}))
    if (root / CONFIG_FILE).is_file():
        return list(_sweep_tables(root, {}))
    raise ConfigError(
        f"{root}: not an rfseek result folder (no {CONFIG_FILE}, {COMPARE_FILE} or "
        f"{STUDY_FILE}); give the --out of rfseek sweep, reproduce, compare, study or run"
    )


# ------------------------------------------------------------------ the frames


def _bool_keys(tables: list[_Table]) -> set[str]:
    """Key columns that hold a bool in every table that has them."""
    kinds: dict[str, set[bool]] = {}
    for t in tables:
        for k, v in t.keys.items():
            kinds.setdefault(k, set()).add(isinstance(v, bool))
    return {k for k, s in kinds.items() if s == {True} and all(k in t.keys for t in tables)}


def load(path: str | os.PathLike[str]) -> pd.DataFrame:
    """Every stored episode under ``path`` as one tidy DataFrame (module docstring: columns).

    ``path``: a sweep, reproduce, compare or study folder, or the CSV of ``rfseek run``; a
    team run's CSV or team study folder gives one row per mission (``load_team``).
    Read-only. Raises ``ConfigError`` for a path that is no rfseek result and
    ``MissingExtraError`` without pandas.
    """
    pd = require_pandas()
    if is_team_result(Path(path)):
        return load_team(Path(path), pd)
    tables = _tables(path)
    keys = list(dict.fromkeys(k for t in tables for k in t.keys))
    record = [c for c in EPISODE_DTYPES if any(c in t.columns for t in tables)]
    if not tables:
        record = list(result_columns(False))
    data: dict[str, list[Any]] = {c: [] for c in (*keys, *record)}
    for t in tables:  # one column list each, filled table by table: one frame at the end
        n = len(t.rows)
        for k in keys:
            data[k].extend([t.keys.get(k)] * n)
        for c in record:
            data[c].extend([r[c] for r in t.rows] if c in t.columns else [math.nan] * n)
    frame = pd.DataFrame(data)
    frame = frame.astype(
        {c: EPISODE_DTYPES[c] for c in record} | dict.fromkeys(_bool_keys(tables), "bool")
    )
    frame["censored"] = ~frame["success"]
    return frame


def load_summary(path: str | os.PathLike[str]) -> pd.DataFrame:
    """One row per stored cell under ``path``: its parameters and its ``Summary``.

    The summary is computed from the stored rows by ``rfseek.engine.summarize`` (the function
    that writes ``summary.csv``), plus ``censored_median_ratio``. Read-only, like ``load``.
    """
    from rfseek.engine import Summary

    pd = require_pandas()
    if is_team_result(Path(path)):
        raise ConfigError(
            f"{path}: a team result (one row per mission); rfseek.load reads its missions, and "
            "its cells' summaries are the team-study.csv or the table rfseek run printed"
        )
    tables = _tables(path)
    fields = list(Summary.__dataclass_fields__)
    records = []
    for t in tables:
        oracle = t.rows[0]["oracle_time_s"] if t.rows else math.nan
        s = summarize(result_from_rows(t.rows, oracle))
        ratio = s.median_time_s / s.oracle_time_s if s.oracle_time_s > 0 else math.nan
        records.append({**t.keys, **s.as_dict(), "censored_median_ratio": ratio})
    if not records:
        return pd.DataFrame(columns=[*fields, "censored_median_ratio"])
    frame = pd.DataFrame(records)
    return frame.astype(
        {"n": "int64", "successes": "int64"} | {c: "bool" for c in _bool_keys(tables)}
    )
