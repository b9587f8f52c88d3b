"""Team results as a table: ``rfseek.load`` of a team run's CSV or a team study folder.

One row per mission (docs/model.md §10.5): where it comes from (a study's ``world``), the
cell's parameters (``navigator``, ``map``, ``speed_mps``, ``window_s``, ``seed``, ``uavs``,
``sources``, ``source_motion``, ``readings``, ``starts``; a study's ``t_max_s``), then the
mission's record as ``engine.team.TeamBatchResult.rows`` writes it (``mission``, ``time_s``,
``success``, … ``source<j>_found_s``, ``source<j>_found_by``, ``uav<k>_metres_flown``) and
``censored``. Cells of other K or M leave the columns they lack NaN. Read-only, as
``experiments.load``.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rfseek.errors import ConfigError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["TEAM_HEAD", "is_team_result", "load_team"]

TEAM_HEAD = ("mission", "time_s", "success", "epochs", "sources_found")
"""The first columns of a team mission table (``TeamBatchResult.columns``)."""
_STUDY_FILE = "team-study.json"  # experiments.team_study.STUDY_FILE (not imported: no engine)
_INTS = ("mission", "epochs", "sources_found", "redraws")


def _header(path: Path) -> tuple[str, ...]:
    try:
        with path.open(encoding="utf-8", newline="") as f:
            return tuple(next(csv.reader(f), ()))
    except (OSError, UnicodeDecodeError):
        return ()


def is_team_result(path: Path) -> bool:
    """True for a team run's CSV or a team study folder."""
    if path.is_dir():
        return (path / _STUDY_FILE).is_file()
    return path.is_file() and _header(path)[: len(TEAM_HEAD)] == TEAM_HEAD


def _frame(path: Path, keys: dict[str, Any]) -> pd.DataFrame:
    import pandas as pd

    text = path.read_text(encoding="utf-8")
    frame = pd.read_csv(io.StringIO(text), true_values=["true"], false_values=["false"])
    if tuple(frame.columns[: len(TEAM_HEAD)]) != TEAM_HEAD:
        raise ConfigError(f"{path}: not a team mission table (columns {list(frame.columns)})")
    for name in frame.columns:
        if name in _INTS or name.endswith("_found_by"):
            frame[name] = frame[name].astype("int64")
        elif name != "success":
            frame[name] = frame[name].astype("float64")
    frame["success"] = frame["success"].astype("bool")
    for i, (k, v) in enumerate(keys.items()):
        frame.insert(i, k, v)
    return frame


def _run_keys(path: Path) -> dict[str, Any]:
    sidecar = path.with_name(path.name + ".json")
    if not sidecar.is_file():
        return {}
    try:
        meta = json.loads(sidecar.read_text(encoding="utf-8"))
        config, team = meta["config"], meta["team"]
        keys = {
            "navigator": config["navigator"]["name"], "map": config["map"]["name"],
            "speed_mps": float(config["speed_mps"]), "window_s": float(config["window_s"]),
            "seed": int(config["seed"]),
        }  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ConfigError(f"{sidecar}: not the parameters rfseek run wrote ({exc})") from None
    return {**keys, **{k: team[k] for k in sorted(team) if k != "source_path"}}


def load_team(path: Path, pd: Any) -> pd.DataFrame:
    """The missions of a team run's CSV or of every stored cell of a team study; ``pd`` is the
    pandas module (``load.require_pandas``: the caller names the extra when it is missing)."""
    if path.is_file():
        frames = [_frame(path, _run_keys(path))]
    else:
        study = json.loads((path / _STUDY_FILE).read_text(encoding="utf-8"))
        frames = []
        for meta in sorted((path / "cells").glob("*/*.json")):
            cell = json.loads(meta.read_text(encoding="utf-8"))
            table = meta.with_suffix(".csv")
            if not table.is_file():
                continue
            keys = {
                "world": cell["world"], "navigator": cell["navigator"],
                "speed_mps": study["speed_mps"], "window_s": study["window_s"],
                "seed": study["seed"], "t_max_s": study["t_max_s"], "uavs": cell["uavs"],
                "sources": cell["sources"], "source_motion": cell["motion"],
                "starts": cell["starts"],
            }  # fmt: skip
            frames.append(_frame(table, keys).head(int(cell["missions"])))
    if not frames:
        return pd.DataFrame(columns=[*TEAM_HEAD, "censored"])
    frame = pd.concat(frames, ignore_index=True)
    frame["censored"] = ~frame["success"]
    return frame
