"""Sweep configs as TOML text: read (checked down to each cell, without building them), written."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from rfseek.errors import ConfigError
from rfseek.world import builtin_names

from .cells import check_cells
from .config_schema import MAX_CONFIG_BYTES, SweepConfig, validate_config

__all__ = ["dumps_config", "load_config", "loads_config", "read_toml"]


def _anchor_map_path(data: dict[str, Any], base_dir: Path) -> None:
    """Make a relative map file path relative to the config file's folder (absolute)."""
    table = data.get("map")
    name = table.get("name") if isinstance(table, dict) else None
    if not isinstance(name, str) or not name or name in builtin_names():
        return
    try:
        path = Path(name)
        if not path.is_absolute() and (path.suffix or "/" in name):
            table["name"] = str((base_dir / path).resolve())  # type: ignore[index]
    except (OSError, ValueError):
        return  # left as written: loading the map reports the problem


def read_toml(text: str | bytes, *, source: str = "config") -> dict[str, Any]:
    """TOML text (or bytes, which must be UTF-8) as a table; every problem one ``ConfigError``.

    The one reader of every config rfseek takes (sweeps, tunes): size limit, encoding, syntax.
    """
    if isinstance(text, bytes):
        if len(text) > MAX_CONFIG_BYTES:
            raise ConfigError(f"{source}: larger than {MAX_CONFIG_BYTES} bytes; not a config")
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ConfigError(
                f"{source}: not UTF-8 text (byte {exc.start}: "
                f"{text[exc.start : exc.start + 1]!r}); save the file as UTF-8"
            ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{source}: nested too deeply to be a config") from None


def loads_config(
    text: str | bytes, *, source: str = "config", base_dir: Path | None = None
) -> SweepConfig:
    """A config from TOML text (or bytes, which must be UTF-8), checked down to each cell.

    A relative map file path is taken relative to ``base_dir`` (default: the working folder).
    """
    data = read_toml(text, source=source)
    if base_dir is not None:
        _anchor_map_path(data, base_dir)
    config = validate_config(data, source=source)
    try:
        check_cells(config)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    return config


def load_config(path: str | Path) -> SweepConfig:
    """A config from a TOML file (see the module docstring); raises ``ConfigError``.

    A map given as a relative file path is found relative to the config file.
    """
    file = Path(path)
    try:
        size = file.stat().st_size
        if size > MAX_CONFIG_BYTES:
            raise ConfigError(f"{file}: {size} bytes; a sweep config is at most 1 MiB")
        raw = file.read_bytes()
    except ConfigError:
        raise
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{file}: cannot read the config ({exc}); check the path") from None
    return loads_config(raw, source=str(file), base_dir=file.parent)


def dumps_config(config: SweepConfig) -> str:
    """The config as TOML, every default written out; ``loads_config`` reads it back equal."""
    import tomli_w

    return tomli_w.dumps(config.model_dump(exclude_none=True))
