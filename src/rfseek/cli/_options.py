"""The episode options of ``run``, ``fly`` and ``bench``, generated from the one schema.

Every option is a field of ``rfseek.experiments.config.RunConfig`` (the sweep config's
tables plus speed, window, seed and episodes): its flag, type, default and help text (with the
bound and unit) are read from that field here, and the values a user typed are validated by the
same model, so the command line, the TOML configs and the Python API share one declaration.
A command asks for the options with ``@episode_options(...)`` and receives a ``RunConfig``.

A field that takes a name from a fixed set (a ``Literal`` in the schema: ``--pathloss``,
``--generator``, ``--domain``, ``--los-rule``, ``--success``, …) is a typed choice: its values
are listed in ``--help``, offered by shell completion, and a wrong one is refused by the
parser in one line naming them. The other options that name something from a fixed set are
declared here too (``PresetOpt``, ``ReproducePresetOpt``, ``BackendOpt``, ``TableFormatOpt``
…, and the schema fields' choice options that commands declare by hand: ``choice_option``),
so each is written once.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import types
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union, get_args, get_origin

import typer
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from rfseek.agents import agent_names
from rfseek.errors import ConfigError
from rfseek.experiments.config import RunConfig, validate_run
from rfseek.experiments.presets import preset_names
from rfseek.params import TeamConfig
from rfseek.world import FloorPlan, builtin_names, load_map

__all__ = [
    "EPISODE_OPTIONS",
    "TEAM_FLAGS",
    "CellOpt",
    "MapArg",
    "OutOpt",
    "ReadingsOpt",
    "SchemaOption",
    "SourceMotionOpt",
    "SourceOpt",
    "SourcePathOpt",
    "SourcesOpt",
    "StartOpt",
    "UavsOpt",
    "choice_option",
    "default_for",
    "episode_options",
    "flag_names",
    "help_for",
    "load_plan",
    "parse_xy",
]

OutOpt = Annotated[Path, typer.Option("--out", help="Output file.")]
MapArg = Annotated[
    str,
    typer.Argument(
        help="Built-in map name, a .txt grid, or an image (dark = wall).",
        autocompletion=lambda incomplete: [n for n in builtin_names() if n.startswith(incomplete)],
    ),
]
CellOpt = Annotated[
    float | None,
    typer.Option(
        "--cell-m", help="Cell size [m]: overrides a .txt header; metres per pixel of an image."
    ),
]
StartOpt = Annotated[
    str | None, typer.Option("--start", help="Image maps: start 'x,y' [m] from the lower-left.")
]
SourceOpt = Annotated[
    str | None, typer.Option("--source", help="Image maps: source 'x,y' [m] from the lower-left.")
]

# Fields of RunConfig that are not options: set by the agent's name, or only in a config.
_NOT_OPTIONS = {
    "navigator.label",
    "navigator.kind",
    "navigator.states",
    "navigator.state_edges_dbm",
    "navigator.params",
}
# Flags that do not follow the ``--field-name`` rule (kept as the CLI always spelled them).
_FLAGS = {
    "map.name": ("--map", "map_name"),
    "map.start_m": ("--start", "start"),
    "map.source_m": ("--source-m", "source"),
    "navigator.name": ("--agent", "agent"),
}
# Older spellings a flag still answers to.
_ALIASES = {"map.source_m": ("--source",)}
_HELP = {
    "map.name": "Built-in map name or a .txt/.png file.",
    "map.cell_m": "Cell size [m]: overrides a .txt header; metres per pixel of an image.",
    "map.start_m": "Image maps: start 'x,y' [m] from the lower-left.",
    "map.source_m": "Source 'x,y' [m] from the lower-left: moves a built-in map's or a text "
    "grid's source (the oracle follows; refused outside the floor or in a wall); required "
    "for an image map (also --source).",
    "navigator.name": (
        f"Navigator: {', '.join(agent_names())}; or package.module:factory, or "
        "sb3:policy.zip (docs/model.md §4.10)."
    ),
}
# Shown first in --help, in this order; the rest follow in the schema's order.
_FIRST = ("map.name", "navigator.name", "speed_mps", "window_s", "episodes", "seed")


@dataclass(frozen=True)
class SchemaOption:
    """One command-line option: its flag, Python parameter name and schema field."""

    path: str  # dotted path of the RunConfig field, e.g. "channel.n_sinusoids"
    flag: str  # e.g. "--n-sinusoids"
    param: str  # the command function's parameter name, e.g. "n_sinusoids"
    python_type: Any  # what typer parses: float, int, str, or one of them | None
    default: Any
    help: str
    xy: bool = False  # a [x, y] pair typed as 'x,y'
    aliases: tuple[str, ...] = ()  # older spellings of the flag
    choices: tuple[str, ...] = ()  # a name from a fixed set (the schema's Literal)


def _plain(annotation: Any) -> tuple[Any, bool, list[str]]:
    """The base type of an annotation, whether it is optional, and a Literal's choices."""
    optional = False
    while True:
        origin = get_origin(annotation)
        if origin is Annotated:
            annotation = get_args(annotation)[0]
        elif origin in (Union, types.UnionType):
            args = [a for a in get_args(annotation) if a is not type(None)]
            optional = optional or len(args) < len(get_args(annotation))
            annotation = args[0]
        elif origin is Literal:
            return str, optional, [str(a) for a in get_args(annotation)]
        else:
            return annotation, optional, []


def _literal(choices: Sequence[str], optional: bool = False) -> Any:
    """``Literal[*choices]`` (``| None`` if optional): typer parses it as a typed choice."""
    literal = Literal[tuple(choices)]  # type: ignore[valid-type]
    return (literal | None) if optional else literal


def _complete_from(names: Callable[[], Sequence[str]]) -> Callable[[str], list[str]]:
    """Shell completion of a name that may also be something else (a map file, a plugin)."""

    def complete(incomplete: str) -> list[str]:
        return [n for n in names() if n.startswith(incomplete)]

    return complete


def _rule(info: FieldInfo) -> str:
    """The field's description, or its Annotated metadata's (where bounds live)."""
    if info.description:
        return info.description
    for meta in info.metadata:
        if isinstance(meta, FieldInfo) and meta.description:
            return meta.description
    return ""


def _collect(model: type[BaseModel], prefix: str = "") -> list[SchemaOption]:
    options: list[SchemaOption] = []
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        base, optional, choices = _plain(info.annotation)
        if isinstance(base, type) and issubclass(base, BaseModel):
            options += _collect(base, f"{path}.")
            continue
        if path in _NOT_OPTIONS:
            continue
        flag, param = _FLAGS.get(path, ("--" + name.replace("_", "-"), name))
        xy = get_origin(base) is list
        default = model.model_fields[name].get_default(call_default_factory=True)
        if xy:
            python_type: Any = str | None
        elif choices:
            python_type = _literal(choices, optional)
        else:
            python_type = (base | None) if optional else base
        text = _HELP.get(path) or _rule(info)
        if choices:  # the choices themselves are listed by the parser (--help, completion)
            text = f"{text}." if text else ""
        options.append(
            SchemaOption(
                path, flag, param, python_type, default, text, xy, _ALIASES.get(path, ()),
                tuple(choices),
            )
        )  # fmt: skip
    return options


def _with_defaults(options: list[SchemaOption]) -> tuple[SchemaOption, ...]:
    """The nested tables' defaults are those of a default RunConfig (e.g. --agent q-varying)."""
    base = RunConfig.model_validate({}).model_dump()
    out = []
    for opt in options:
        node: Any = base
        for part in opt.path.split("."):
            node = node[part]
        out.append(dataclasses.replace(opt, default=node))
    first = [opt for path in _FIRST for opt in out if opt.path == path]
    return (*first, *(opt for opt in out if opt.path not in _FIRST))


EPISODE_OPTIONS: tuple[SchemaOption, ...] = _with_defaults(_collect(RunConfig))
_BY_PATH = {opt.path: opt for opt in EPISODE_OPTIONS}
# Names from a set that stays open (a map file, a navigator given as module:factory): offered
# by shell completion, not enforced by the parser.
_COMPLETIONS = {
    "map.name": _complete_from(builtin_names),
    "navigator.name": _complete_from(agent_names),
}


def choice_option(
    path: str,
    *,
    flag: str | None = None,
    choices: Sequence[str] | None = None,
    help: str | None = None,
) -> Any:
    """A typed-choice option of schema field ``path`` for a command that declares it by hand.

    ``Annotated[Literal[...], typer.Option(...)]`` with the field's choices (or the subset
    ``choices``), flag and help text.
    """
    opt = _BY_PATH[path]
    names = tuple(choices) if choices is not None else opt.choices
    if not names or not set(names) <= set(opt.choices):
        raise TypeError(f"{path}: {names} are not choices of the field ({opt.choices})")
    return Annotated[_literal(names), typer.Option(flag or opt.flag, help=help or opt.help)]


_PRESET_HELP = (
    "Take the map, channel and episode rules of a preset; options given beside it override it."
)
_FORMATS = ("parquet", "csv")
_TABLES = ("episodes", "summary")
_BACKENDS = ("local", "dask")
TRACE_GENERATORS = ("sos", "iid")  # rss-trace draws fading: not "none"

if TYPE_CHECKING:  # what the command receives (str); typer sees the choices below
    PresetOpt = Annotated[str | None, typer.Option("--preset")]
    ReproducePresetOpt = Annotated[str, typer.Option("--preset")]
    BackendOpt = Annotated[str, typer.Option("--backend")]
    TableFormatOpt = Annotated[str | None, typer.Option("--format")]
    TableOpt = Annotated[str, typer.Option("--table")]
    SuccessOpt = Annotated[str, typer.Option("--success")]
    PathlossOpt = Annotated[str, typer.Option("--pathloss")]
    DomainOpt = Annotated[str, typer.Option("--domain")]
    TraceGeneratorOpt = Annotated[str, typer.Option("--generator")]
else:
    PresetOpt = Annotated[
        _literal(preset_names(), optional=True), typer.Option("--preset", help=_PRESET_HELP)
    ]
    ReproducePresetOpt = Annotated[
        _literal(preset_names()), typer.Option("--preset", help="The sweep to run.")
    ]
    BackendOpt = Annotated[
        _literal(_BACKENDS),
        typer.Option("--backend", help="Where cells run: local cores, or a dask cluster."),
    ]
    TableFormatOpt = Annotated[
        _literal(_FORMATS, optional=True),
        typer.Option("--format", help="File format (default: from --out's suffix)."),
    ]
    TableOpt = Annotated[
        _literal(_TABLES),
        typer.Option("--table", help="One row per episode, or one per cell (its summary)."),
    ]
    SuccessOpt = choice_option("episode.success")
    PathlossOpt = choice_option("channel.pathloss")
    DomainOpt = choice_option("channel.domain")
    TraceGeneratorOpt = choice_option("channel.generator", choices=TRACE_GENERATORS)


def _team_help(name: str, example: str) -> str:
    """A team option's help: its ``TeamConfig`` rule, then an example."""
    return f"{_rule(TeamConfig.model_fields[name])}. Example: {example}"


def _team_choices(name: str) -> tuple[str, ...]:
    return tuple(_plain(TeamConfig.model_fields[name].annotation)[2])


TEAM_FLAGS = (
    "--uavs", "--sources", "--source-motion", "--source-path", "--readings", "--starts",
)  # fmt: skip
if TYPE_CHECKING:
    SourceMotionOpt = Annotated[str, typer.Option("--source-motion")]
    ReadingsOpt = Annotated[str, typer.Option("--readings")]
else:
    SourceMotionOpt = Annotated[
        _literal(_team_choices("source_motion")),
        typer.Option(
            "--source-motion",
            help=_team_help("source_motion", "--sources 2 --source-motion walk"),
        ),
    ]
    ReadingsOpt = Annotated[
        _literal(_team_choices("readings")),
        typer.Option("--readings", help=_team_help("readings", "--sources 3 --readings sum")),
    ]
UavsOpt = Annotated[int, typer.Option("--uavs", help=_team_help("uavs", "--uavs 4"))]
SourcesOpt = Annotated[int, typer.Option("--sources", help=_team_help("sources", "--sources 3"))]
StartsOpt = Annotated[
    str, typer.Option("--starts", help=_team_help("starts", "--uavs 4 --starts spread"))
]
SourcePathOpt = Annotated[
    Path | None,
    typer.Option(
        "--source-path",
        help=_team_help("source_path", "--source-motion path --source-path walk.csv"),
    ),
]


def help_for(path: str) -> str:
    """The help text of schema field ``path`` (its rule, bound and unit)."""
    return _BY_PATH[path].help


def default_for(path: str) -> Any:
    """The default of schema field ``path``."""
    return _BY_PATH[path].default


def flag_names(paths: Sequence[str] | None = None) -> dict[str, str]:
    """Field path → flag, for messages (``channel.n_sinusoids`` → ``--n-sinusoids``)."""
    chosen = EPISODE_OPTIONS if paths is None else [_BY_PATH[p] for p in paths]
    return {opt.path: opt.flag for opt in chosen}


def parse_xy(option: str, value: str | None) -> tuple[float, float] | None:
    """Parse 'x,y' [m] given to ``option``; None stays None."""
    if value is None:
        return None
    parts = value.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return (float(parts[0]), float(parts[1]))
    except ValueError:
        raise ConfigError(
            f"{option} must be two numbers 'x,y' in metres, e.g. {option} 2.5,3.0; got {value!r}"
        ) from None


def load_plan(
    name_or_file: str, cell_m: float | None, start: str | None, source: str | None
) -> FloorPlan:
    """The floor plan named on the command line (built-in, text grid or image)."""
    return load_map(
        name_or_file,
        cell_m=cell_m,
        start_m=parse_xy("--start", start),
        source_m=parse_xy("--source", source),
    )


def preset_world(name: str) -> dict[str, Any]:
    """The world of preset ``name`` (its map, channel and episode rules) as RunConfig data."""
    from rfseek.experiments.presets import preset

    config = preset(name)
    return {
        "map": config.map.model_dump(exclude_none=True),
        "channel": config.channel.model_dump(exclude_none=True),
        "episode": config.episode.model_dump(exclude_none=True),
    }


def run_config(
    values: dict[str, Any], paths: Sequence[str], base: dict[str, Any] | None = None
) -> RunConfig:
    """The ``RunConfig`` of the options a command was given (by parameter name), on top of
    ``base`` (a preset's world) where given."""
    data: dict[str, Any] = {k: dict(v) for k, v in (base or {}).items()}
    for path in paths:
        opt = _BY_PATH[path]
        value = values[opt.param]
        if value is None:
            continue
        if opt.xy:
            xy = parse_xy(opt.flag, value)
            value = list(xy) if xy is not None else None
        node = data
        *parents, leaf = path.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return validate_run(data, names=flag_names(paths))


def episode_options(
    paths: Sequence[str] | None = None,
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Give a command the schema's options ``paths`` (default: all) as one ``cfg: RunConfig``.

    The command declares its own options as usual plus a parameter ``cfg``; the generated
    options are appended to its signature (typer reads ``__signature__``), parsed by typer,
    validated by ``RunConfig`` and handed over as ``cfg``.
    """
    chosen = tuple(opt.path for opt in EPISODE_OPTIONS) if paths is None else tuple(paths)

    def decorate(fn: Callable[..., Any]) -> Callable[..., Any]:
        sig = inspect.signature(fn, eval_str=True)
        own = [p for p in sig.parameters.values() if p.name != "cfg"]
        taken = {p.name for p in own}
        generated = []
        for path in chosen:
            opt = _BY_PATH[path]
            if opt.param in taken:
                raise TypeError(f"{fn.__name__}: option {opt.flag} declared twice")
            # A yes/no field gets its "--no-" twin (e.g. --los-fading / --no-los-fading).
            decl = f"{opt.flag}/--no-{opt.flag[2:]}" if opt.python_type is bool else opt.flag
            completion = _COMPLETIONS.get(path)
            option = typer.Option(decl, *opt.aliases, help=opt.help, autocompletion=completion)
            annotation = Annotated[opt.python_type, option]  # type: ignore[name-defined]
            generated.append(
                inspect.Parameter(
                    opt.param,
                    inspect.Parameter.KEYWORD_ONLY,
                    default=None if opt.xy else opt.default,
                    annotation=annotation,
                )
            )
        names = [_BY_PATH[p].param for p in chosen]
        # A preset's world (map, channel, episode rules) under the options, for commands that
        # take the map: only the options typed on the command line override it.
        with_preset = "map.name" in chosen
        if with_preset:
            generated += [
                inspect.Parameter(
                    "preset", inspect.Parameter.KEYWORD_ONLY, default=None, annotation=PresetOpt
                ),
                inspect.Parameter(
                    "rfseek_ctx", inspect.Parameter.KEYWORD_ONLY, annotation=typer.Context
                ),
            ]  # fmt: skip

        @functools.wraps(fn)
        def command(**kwargs: Any) -> Any:
            values = {name: kwargs.pop(name) for name in names}
            if not with_preset:
                return fn(cfg=run_config(values, chosen), **kwargs)
            name, ctx = kwargs.pop("preset"), kwargs.pop("rfseek_ctx")
            if name is None:
                return fn(cfg=run_config(values, chosen), **kwargs)
            typed = [
                path for path in chosen
                if ctx.get_parameter_source(_BY_PATH[path].param).name
                not in ("DEFAULT", "DEFAULT_MAP")
            ]  # fmt: skip
            return fn(cfg=run_config(values, typed, preset_world(name)), **kwargs)

        params = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in own] + generated
        del command.__wrapped__  # typer must read the generated signature, not fn's
        command.__signature__ = sig.replace(parameters=params)  # type: ignore[attr-defined]
        command.__annotations__ = {p.name: p.annotation for p in params}
        return command

    return decorate
