"""rfseek's parameter bounds, declared once: limits, units, defaults and their messages.

The sweep config (``rfseek.experiments.config``), the command line (generated from it) and the
Gymnasium environment's keyword arguments (``rfseek.envs.config``) all validate through the
records and annotated types here, and ``rfseek.engine.EpisodeSpec`` checks itself against them
(the Python API's door), so a bound holds in every door. It imports only ``rfseek.errors`` and
pydantic, so every layer may use it.

Sanity maxima, and why:

- ``sample_rate_hz`` ≤ 1e5 Hz: at the fastest speed (100 m/s) that is a sample per mm, 60 per
  half wavelength at 2.4 GHz; a faster rate only burns time.
- ``n_sinusoids`` ≤ 4096: a sum of N sinusoids is Gaussian to within O(1/N); beyond a few
  thousand the statistics no longer change, and every sample costs O(N).
- samples per window (T_S·f_rss) ≤ 1e6 (8 MB a window) and ≥ 1: a window shorter than one
  sample period has no sample of its own and is refused.
- ``episodes`` ≤ 1e7 per cell, and no more than half the machine's memory at
  ``RESULT_BYTES_PER_EPISODE`` bytes an episode (the per-episode rows held before writing).
- ``seed``: 0 ≤ seed ≤ 2^63 − 1 everywhere (a numpy ``SeedSequence`` entropy).
- ``sensitivity_dbm`` (the receiver's, docs/model.md §3.3): −200 ≤ x ≤ 0 dBm, default None (every
  sample received). Real 2.4 GHz receivers sit at −90 … −105 dBm (BLE 1 Mbps chips −95 … −99
  dBm, the Core Specification's floor −70 dBm); 0 dBm is a receiver that hears nothing past a
  metre, −200 dBm one that hears everything the path-loss models give on a floor.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import types
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, ConfigDict, Field, ValidationError
from pydantic.fields import FieldInfo

from rfseek.errors import ConfigError

__all__ = [
    "MAX_EPISODES",
    "MAX_SAMPLES_PER_WINDOW",
    "MAX_SAMPLE_RATE_HZ",
    "MAX_SEED",
    "MAX_SENSITIVITY_DBM",
    "MAX_SINUSOIDS",
    "MAX_SPEED_MPS",
    "MAX_T_MAX_S",
    "MAX_WINDOW_S",
    "MIN_SENSITIVITY_DBM",
    "MIN_SINUSOIDS",
    "RESULT_BYTES_PER_EPISODE",
    "EpisodeConfig",
    "Episodes",
    "Record",
    "Seed",
    "Speed",
    "Window",
    "bounded",
    "check_episode",
    "check_sensitivity_dbm",
    "describe_error",
    "episode_memory_problem",
    "memory_budget_bytes",
    "sampling_problems",
    "sensitivity_field",
    "short_repr",
    "validate_env_kwargs",
]

MAX_SEED = 2**63 - 1  # one seed range everywhere: 0 … 2^63 − 1
MAX_SAMPLE_RATE_HZ = 1e5  # a sample per mm at 100 m/s (see the module doc)
MAX_SINUSOIDS = 4096  # Gaussian to within O(1/N) long before; each sample costs O(N)
MIN_SINUSOIDS = 20  # fewer: the sum of sinusoids is visibly non-Rayleigh
MAX_SAMPLES_PER_WINDOW = 1_000_000  # 8 MB of float64 samples a window
MAX_EPISODES = 10_000_000  # per cell
MAX_SPEED_MPS = 100.0
MAX_WINDOW_S = 3600.0
MAX_T_MAX_S = 1e7
MIN_SENSITIVITY_DBM = -200.0  # receiver sensitivity bounds [dBm] (see the module doc)
MAX_SENSITIVITY_DBM = 0.0
# Memory an episode holds until its cell is written: six result columns, a 10×8 Q-table and its
# CSV row as a Python dict. tracemalloc over run_batch + rows() of 5000 toy-map episodes: 1.1 KiB
# an episode; 2 KiB leaves room for the CSV writer and the summary.
RESULT_BYTES_PER_EPISODE = 2048


def _bound_text(x: float) -> str:
    """A bound as written: integers exactly (2^63 − 1 in full), floats as ``%g``."""
    return str(x) if isinstance(x, int) else f"{x:g}"


def bounded(
    what: str,
    unit: str,
    lo: float,
    hi: float,
    *,
    lo_open: bool = True,
    hi_open: bool = False,
    default: Any = ...,
) -> Any:
    """A ``Field`` bounded to [lo, hi] (open or closed ends), its rule in the description."""
    lo_sign, hi_sign = ("<" if lo_open else "≤"), ("<" if hi_open else "≤")
    unit_text = f" [{unit}]" if unit else ""
    rule = f"{what}: {_bound_text(lo)} {lo_sign} x {hi_sign} {_bound_text(hi)}{unit_text}"
    return Field(
        default,
        description=rule,
        gt=lo if lo_open else None,
        ge=None if lo_open else lo,
        lt=hi if hi_open else None,
        le=None if hi_open else hi,
    )


class Record(BaseModel):
    """Strict, frozen, closed: no coercion from strings, no NaN, no unknown keys."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


class EpisodeConfig(Record):
    """How an episode flies and ends (docs/model.md §3, §5)."""

    obstacle_rule: Literal["redraw", "stop"] = Field(
        "redraw", description="obstacle rule: redraw (the paper) or stop (fly to the wall)"
    )
    success: Literal["state", "radius"] = Field(
        "state", description="success rule: state (s = 1, the paper) or radius (within r_v)"
    )
    success_radius_m: float = bounded("success radius r_v", "m", 0.0, 1e4, default=5.0)
    t_max_s: float = bounded("flight-time limit T_max", "s", 0.0, MAX_T_MAX_S, default=3600.0)
    stop_margin_m: float = bounded("stop short of a wall by", "m", 0.0, 1.0, default=0.05)


Speed = Annotated[float, bounded("UAV speed v", "m/s", 0.0, MAX_SPEED_MPS)]
Window = Annotated[float, bounded("averaging window T_S", "s", 0.0, MAX_WINDOW_S)]
Seed = Annotated[int, bounded("root seed", "", 0, MAX_SEED, lo_open=False)]
Episodes = Annotated[int, bounded("episodes per cell", "", 1, MAX_EPISODES, lo_open=False)]


def sensitivity_field() -> Any:
    """The one declaration of the receiver sensitivity [dBm] (``sensitivity_dbm``): bounds,
    unit, default None = no floor. Every door's field is this (``ChannelConfig``, the
    ``--sensitivity-dbm`` options generated from it) or checks through it (``Channel``)."""
    return bounded(
        "receiver sensitivity, below it a sample is lost (default: none)", "dBm",
        MIN_SENSITIVITY_DBM, MAX_SENSITIVITY_DBM, lo_open=False, default=None,
    )  # fmt: skip


class _Receiver(Record):
    sensitivity_dbm: float | None = sensitivity_field()


def check_sensitivity_dbm(value: Any) -> float | None:
    """``value`` as a receiver sensitivity [dBm] (None = no floor), checked against
    ``sensitivity_field``: one ``ConfigError`` line naming the bound otherwise."""
    try:
        return _Receiver.model_validate({"sensitivity_dbm": value}).sensitivity_dbm
    except ValidationError as exc:
        raise ConfigError("; ".join(describe_error(e, _Receiver) for e in exc.errors())) from None


def memory_budget_bytes() -> int:
    """Half the machine's physical memory [bytes] (what one run may hold in results)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")) // 2
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8 << 30


def episode_memory_problem(episodes: int, where: str) -> str | None:
    """A problem if ``episodes`` results cannot fit in memory, else None."""
    need = episodes * RESULT_BYTES_PER_EPISODE
    budget = memory_budget_bytes()
    if need <= budget:
        return None
    return (
        f"{where} = {episodes}: about {need / 2**30:.3g} GiB of results "
        f"({RESULT_BYTES_PER_EPISODE} B an episode), more than half this machine's memory "
        f"({budget / 2**30:.3g} GiB); run at most {budget // RESULT_BYTES_PER_EPISODE} episodes"
    )


def sampling_problems(sample_rate_hz: float, window_s: float, where: str) -> list[str]:
    """A window must hold at least one sample and at most ``MAX_SAMPLES_PER_WINDOW``."""
    rate = sample_rate_hz
    problems: list[str] = []
    if window_s * rate < 1.0:
        problems.append(
            f"{where} = {window_s!r}: shorter than one sample period 1/f_rss = "
            f"{1.0 / rate:g} s (sample_rate_hz = {rate:g}); lengthen the window to at least "
            f"{1.0 / rate:g} s or raise the sample rate"
        )
    elif math.floor(window_s * rate + 0.5) > MAX_SAMPLES_PER_WINDOW:
        problems.append(
            f"{where} = {window_s!r}: {window_s * rate:.3g} samples a window at "
            f"{rate:g} Hz, more than {MAX_SAMPLES_PER_WINDOW}; shorten the window or lower "
            "the sample rate"
        )
    return problems


def _is_union(annotation: Any) -> bool:
    return get_origin(annotation) in (Union, types.UnionType)


def _unwrap(annotation: Any, rule: str | None) -> tuple[Any, str | None]:
    """Strip ``Annotated`` (keeping its rule text) and ``| None`` from an annotation."""
    while True:
        if get_origin(annotation) is Annotated:
            for meta in get_args(annotation)[1:]:
                if isinstance(meta, FieldInfo) and meta.description:
                    rule = meta.description
            annotation = get_args(annotation)[0]
        elif _is_union(annotation):
            args = [a for a in get_args(annotation) if a is not type(None)]
            if len(args) != 1:
                return annotation, rule
            annotation = args[0]
        else:
            return annotation, rule


def _walk(
    loc: tuple[str | int, ...], root: type[BaseModel]
) -> tuple[type[BaseModel] | None, str | None]:
    """The model holding the last key of ``loc`` and the rule text of the value at ``loc``."""
    annotation: Any = root
    holder: type[BaseModel] | None = None
    rule: str | None = None
    for part in loc:
        annotation, rule = _unwrap(annotation, rule)
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            holder = annotation
            if not isinstance(part, str) or part not in annotation.model_fields:
                return holder, None
            info = annotation.model_fields[part]
            rule = info.description
            annotation = info.annotation
        elif get_origin(annotation) is list and isinstance(part, int):
            holder = None
            annotation = get_args(annotation)[0]
        else:
            return None, rule
    _, rule = _unwrap(annotation, rule)
    return holder, rule


def _path(loc: tuple[str | int, ...]) -> str:
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


def short_repr(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


RANGE_ERRORS = {
    "greater_than",
    "greater_than_equal",
    "less_than",
    "less_than_equal",
    "finite_number",
}


def describe_error(error: Any, root: type[BaseModel], names: dict[str, str] | None = None) -> str:
    """One problem as ``path = value: what is wrong; allowed rule`` (``names`` renames paths)."""
    loc = tuple(error.get("loc", ()))
    kind = error.get("type", "")
    path = _path(loc)
    if names is not None and path in names:
        path = f"{names[path]} ({path})"  # the flag typed, and its key in a config
    if kind == "extra_forbidden":
        holder, _ = _walk(loc, root)
        valid = list((holder or root).model_fields)
        key = str(loc[-1]) if loc else ""
        close = difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        return f"{path}: unknown key{hint} (valid keys here: {', '.join(valid)})"
    _, rule = _walk(loc, root)
    msg = str(error.get("msg", "invalid value"))
    if kind == "value_error":
        msg = msg.removeprefix("Value error, ")
    if kind == "missing":
        return f"{path}: missing" + (f" (required: {rule})" if rule else "")
    shown = f" = {short_repr(error.get('input'))}" if "input" in error else ""
    if kind == "literal_error" and isinstance(error.get("input"), str):
        choices = re.findall(r"'([^']*)'", str(error.get("ctx", {}).get("expected", "")))
        close = difflib.get_close_matches(error["input"], choices, n=1, cutoff=0.5)
        if close:
            msg += f"; did you mean {close[0]!r}?"
    if kind == "finite_number" and rule:
        return f"{path}{shown}: must be a finite number; allowed {rule}"
    if kind in RANGE_ERRORS and rule:
        return f"{path}{shown}: out of range; allowed {rule}"
    return f"{path}{shown}: {msg}" + (f" ({rule})" if rule and kind != "value_error" else "")


class _EnvArgs(EpisodeConfig):
    """The Gymnasium environment's episode keyword arguments (the sweep's [episode] table too)."""

    speed_mps: Speed
    window_s: Window


def check_episode(
    *, sample_rate_hz: float, n_sinusoids: int, window_s: float, **kwargs: Any
) -> None:
    """The schema's bounds on an ``EpisodeSpec`` built in Python (the engine's own door).

    ``kwargs`` are speed, window and the episode fields (as ``validate_env_kwargs``); the
    channel's sample rate and sinusoid count are held to their maxima and the window to one
    sample at least (the lower bound on N stays a warning of ``Fading`` in Python).
    """
    validate_env_kwargs(window_s=window_s, **kwargs)
    problems = []
    if not sample_rate_hz <= MAX_SAMPLE_RATE_HZ:
        problems.append(
            f"channel.sample_rate_hz = {sample_rate_hz:g}: above the maximum "
            f"{MAX_SAMPLE_RATE_HZ:g} Hz"
        )
    if n_sinusoids > MAX_SINUSOIDS:
        problems.append(
            f"channel.fading.n_sinusoids = {n_sinusoids}: above the maximum {MAX_SINUSOIDS}"
        )
    problems += sampling_problems(sample_rate_hz, window_s, "window_s")
    if problems:
        raise ConfigError("; ".join(problems))


def validate_env_kwargs(**kwargs: Any) -> None:
    """Check the env's ``speed_mps``, ``window_s`` and episode keywords against the schema."""
    try:
        _EnvArgs.model_validate(kwargs)
    except ValidationError as exc:
        raise ConfigError("; ".join(describe_error(e, _EnvArgs) for e in exc.errors())) from None


MAX_UAVS = 64  # a team's UAVs (issue 16): beyond a few dozen a floor is a swarm problem
MAX_SOURCES = 32  # sources (victims) on one floor
WALK_SPEED_MPS = (0.5, 1.4)  # a walking source's speed range [m/s]: slow to brisk walk


class TeamConfig(Record):
    """The team of a mission (docs/model.md §10): UAVs, sources, their motion, the readings.

    The one declaration of ``--uavs``, ``--sources``, ``--source-motion``, ``--source-path``,
    ``--readings`` and ``--starts`` (``rfseek run``, ``compare``, ``fly``, the PettingZoo
    environment, ``TeamSpec.from_config``); the defaults are the single-UAV world (K = M = 1,
    still), which takes the single-UAV code path unchanged.
    """

    uavs: int = bounded("UAVs K", "", 1, MAX_UAVS, lo_open=False, default=1)
    sources: int = bounded("sources M", "", 1, MAX_SOURCES, lo_open=False, default=1)
    source_motion: Literal["still", "walk", "path"] = Field(
        "still",
        description="source motion: still, walk (random waypoints at 0.5–1.4 m/s) or path "
        "(the first source follows --source-path)",
    )
    source_path: str | None = Field(
        None, description="CSV file t_s,x_m,y_m: the first source's scripted track"
    )
    readings: Literal["per-source", "sum"] = Field(
        "per-source",
        description="readings: per-source (packets carry an ID, the default) or sum (of the "
        "powers received)",
    )
    starts: str = Field(
        "entry",
        description="UAV starts: entry (the free cells nearest the plan's start, the "
        "default), spread (over the floor's free space) or a CSV file x_m,y_m (one row per "
        "UAV)",
        min_length=1,
    )

    @property
    def single(self) -> bool:
        """True for the single-UAV world (one UAV, one still source)."""
        return self.uavs == 1 and self.sources == 1 and self.source_motion == "still"


def check_team(**kwargs: Any) -> TeamConfig:
    """The team options, validated by ``TeamConfig`` (one line naming each flag's problem)."""
    try:
        return TeamConfig.model_validate(kwargs)
    except ValidationError as exc:
        names = {f: "--" + f.replace("_", "-") for f in TeamConfig.model_fields}
        raise ConfigError(
            "; ".join(describe_error(e, TeamConfig, names) for e in exc.errors())
        ) from None
