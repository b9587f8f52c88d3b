"""Your own navigators: every way to name one, resolved in one place (docs/model.md §4.10).

A navigator *spec* is the text a user writes after ``--agent`` (or in ``--agents``, or as a
sweep config's ``[[navigators]] name``). It is one of:

- a built-in name (``q-varying``, ``bayes``, … : ``rfseek.agents.AGENTS``);
- the name of an installed navigator: an entry point of the group ``rfseek.navigators``
  (``name = "package.module:factory"`` in the installing package's ``pyproject.toml``);
- ``package.module:factory``: a factory importable from the Python path (``PYTHONPATH``);
- ``scheme:rest`` for a scheme of ``AGENT_SCHEMES`` (``sb3:policy.zip``): the scheme's
  function called with ``rest``.

A *factory* is a callable (a function or a class) taking no arguments or only keyword
arguments (the navigator table's parameters: ``params = {k = 3}`` in a config) and returning
a ``PythonAgent`` (``agents/base.py``). ``resolve_agent`` returns it wrapped in a
``PluginAgent`` that remembers the spec: pickled into a worker process (a spawned process
pool, a Dask worker), it is resolved again from the spec there rather than copied, so a
navigator need not be picklable and every worker flies the same navigator.

Built-in names win over installed ones (the installed one is ignored, with one warning per
process). Every failure is one ``ConfigError`` line: which spec, what is wrong, the fix.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import re
import warnings
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import EntryPoint
from typing import TYPE_CHECKING, Any

from rfseek.errors import ConfigError, RfseekError

from .base import Navigator, PythonAgent
from .tabular import TabularAgent

if TYPE_CHECKING:
    import numpy as np

    from .view import NavigatorView

__all__ = [
    "AGENT_SCHEMES",
    "ENTRY_POINT_GROUP",
    "SCHEME_EXTRAS",
    "PluginAgent",
    "PluginWarning",
    "agent_parameters",
    "check_agent_spec",
    "default_label",
    "plugin_names",
    "refresh_plugins",
    "resolve_agent",
]

ENTRY_POINT_GROUP = "rfseek.navigators"
# ``scheme:rest`` specs: the scheme's function (``module:function``) is called with ``rest``.
AGENT_SCHEMES: dict[str, str] = {"sb3": "rfseek.agents.sb3_policy:load_policy"}
# The extra of ``pip install 'rfseek[EXTRA]'`` a scheme needs.
SCHEME_EXTRAS: dict[str, str] = {"sb3": "sb3"}
# What an installed navigator may be called (as a sweep label: no ':' or '/').
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,63}")
_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")
MAX_LABEL_CHARS = 64
DOCS = "docs/model.md §4.10"


# The built-in navigators by name: ``rfseek.agents.AGENTS``, handed over by the package's
# ``__init__`` as it is imported (this module never imports its own package: no cycle).
_BUILTINS: Mapping[str, TabularAgent | PythonAgent] = {}


def register_builtins(agents: Mapping[str, TabularAgent | PythonAgent]) -> None:
    """Use ``agents`` (the package's ``AGENTS``, the same dict) as the built-in navigators."""
    global _BUILTINS
    _BUILTINS = agents
    _entry_points.cache_clear()


class PluginWarning(UserWarning):
    """An installed navigator is ignored (a built-in's name, a bad name, a second package)."""


_WARNED: set[str] = set()


def _warn_once(message: str) -> None:
    if message not in _WARNED:
        _WARNED.add(message)
        warnings.warn(message, PluginWarning, stacklevel=3)


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


@dataclass(frozen=True)
class PluginAgent:
    """A navigator from outside the registry, with the spec it was resolved from.

    It flies as its ``agent`` does (``label``, ``navigator``); two are equal when their spec
    and parameters are. Pickled, it is the call ``resolve_agent(spec, **overrides)``.

    Attributes:
        spec: what the user wrote (``package.module:factory``, an installed name, ``sb3:…``).
        overrides: the keyword arguments the factory was called with, sorted by name.
        agent: the ``PythonAgent`` the factory returned.
    """

    spec: str
    overrides: tuple[tuple[str, Any], ...]
    agent: PythonAgent = field(compare=False, repr=False)

    @property
    def label(self) -> str:
        """The navigator's own short name (for ``rfseek fly`` and figures)."""
        return self.agent.label

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> Navigator:
        """A fresh navigator for one episode: the factory's agent's."""
        return self.agent.navigator(view, rng)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_reresolve, (self.spec, self.overrides))


def _reresolve(spec: str, overrides: tuple[tuple[str, Any], ...]) -> object:
    """A worker process's copy of a ``PluginAgent``: the spec resolved again there."""
    return resolve_agent(spec, **dict(overrides))


# --- installed navigators (entry points) -------------------------------------------------


@functools.cache
def _entry_points() -> dict[str, EntryPoint]:
    """Installed navigators by name (built-in names, bad names and second copies left out)."""
    from importlib.metadata import entry_points

    found: dict[str, EntryPoint] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        where = f"{ep.name} = {ep.value!r}" + (f" of {ep.dist.name}" if ep.dist else "")
        if ep.name in _BUILTINS:
            _warn_once(
                f"installed navigator {where} has a built-in's name: the built-in "
                f"{ep.name!r} is used; rename the entry point in that package"
            )
        elif not _NAME.fullmatch(ep.name):
            _warn_once(
                f"installed navigator {where} is ignored: a name is letters, digits and "
                ". _ + - (at most 64, no ':' or '/'); rename the entry point in that package"
            )
        elif ep.name in found:
            if found[ep.name].value != ep.value:
                _warn_once(
                    f"installed navigator {where} is ignored: {found[ep.name].value!r} has "
                    f"that name too and comes first on the path; uninstall one of them"
                )
        else:
            found[ep.name] = ep
    return found


def plugin_names() -> tuple[str, ...]:
    """Names of the installed navigators (entry points of ``rfseek.navigators``), sorted."""
    return tuple(sorted(_entry_points()))


def refresh_plugins() -> None:
    """Forget the installed navigators found so far (after installing one in this process)."""
    _entry_points.cache_clear()
    _WARNED.clear()


# --- specs to factories --------------------------------------------------------------------


def _known_names() -> list[str]:
    return [*_BUILTINS, *plugin_names()]


def _unknown(spec: str) -> ConfigError:
    import difflib

    names = _known_names()
    close = difflib.get_close_matches(spec, names, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return ConfigError(
        f"unknown agent {spec!r}{hint}; choose from {', '.join(names)}, or name your own as "
        f"package.module:factory ({DOCS})"
    )


def _import(module: str, spec: str) -> Any:
    """Import ``module`` for ``spec``; a missing or broken module is one line."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        missing = exc.name or module
        if module == missing or module.startswith(f"{missing}."):
            raise ConfigError(
                f"navigator {spec!r}: no module named {missing!r} on the Python path; install "
                f"its package, or add the folder that holds it to PYTHONPATH"
            ) from None
        raise ConfigError(
            f"navigator {spec!r}: importing {module!r} failed: it needs {missing!r}, which is "
            f"not installed; install it"
        ) from None
    except Exception as exc:
        raise ConfigError(
            f"navigator {spec!r}: importing {module!r} failed ({type(exc).__name__}: "
            f"{_one_line(exc)}); fix that module"
        ) from None


def _attribute(module: Any, path: str, spec: str) -> Any:
    """``module.a.b`` for ``path`` ``a.b``; a missing attribute is one line."""
    target = module
    for k, part in enumerate(path.split(".")):
        if not hasattr(target, part):
            owner = ".".join([module.__name__, *path.split(".")[:k]])
            home = getattr(target, "__name__", None)
            public = sorted(
                n for n, v in vars(target).items()
                if callable(v) and not n.startswith("_") and getattr(v, "__module__", 0) == home
            ) if hasattr(target, "__dict__") else []  # fmt: skip
            shown = f" (its callables: {', '.join(public[:8])})" if public else ""
            raise ConfigError(f"navigator {spec!r}: {owner!r} has no attribute {part!r}{shown}")
        target = getattr(target, part)
    return target


def _dotted(text: str) -> bool:
    return bool(text) and all(part.isidentifier() for part in text.split("."))


@dataclass(frozen=True)
class _Factory:
    """What a spec names: the callable, where it came from, and its leading arguments."""

    call: Callable[..., Any]
    where: str  # for messages: "my_pkg.mod:make", "entry point best-of-k = …"
    args: tuple[str, ...] = ()  # a scheme's rest


def _load_factory(spec: str) -> _Factory:
    """The factory ``spec`` names (not a built-in); imports, never calls it."""
    head, sep, rest = spec.partition(":")
    if sep and head in AGENT_SCHEMES:
        if not rest:
            raise ConfigError(f"navigator {spec!r}: {head}: needs what follows, e.g. {head}:FILE")
        target = AGENT_SCHEMES[head]
        module_name, _, attr = target.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            extra = SCHEME_EXTRAS.get(head, head)
            raise ConfigError(
                f"navigator {spec!r} needs rfseek's {extra} extra ({module_name} cannot be "
                f"imported: {_one_line(exc)}); install it: pip install 'rfseek[{extra}]'"
            ) from None
        except Exception as exc:
            raise ConfigError(
                f"navigator {spec!r}: importing {module_name!r} failed ({type(exc).__name__}: "
                f"{_one_line(exc)})"
            ) from None
        return _Factory(_callable(_attribute(module, attr, spec), target, spec), target, (rest,))
    if sep:
        if not (_dotted(head) and _dotted(rest)):
            raise ConfigError(
                f"navigator {spec!r}: not package.module:factory (dotted Python names on both "
                f"sides of one ':'); or use a built-in or installed name ({DOCS})"
            )
        return _Factory(_callable(_attribute(_import(head, spec), rest, spec), spec, spec), spec)
    ep = _entry_points().get(spec)
    if ep is None:
        raise _unknown(spec)
    where = f"entry point {ep.name} = {ep.value!r}" + (f" of {ep.dist.name}" if ep.dist else "")
    try:
        loaded = ep.load()
    except Exception as exc:
        raise ConfigError(
            f"installed navigator {spec!r} is broken: its {where} cannot be loaded "
            f"({type(exc).__name__}: {_one_line(exc)}); reinstall or fix that package"
        ) from None
    return _Factory(_callable(loaded, where, spec), where)


def _callable(target: Any, where: str, spec: str) -> Callable[..., Any]:
    if not callable(target):
        raise ConfigError(
            f"navigator {spec!r}: {where} is {type(target).__name__} "
            f"{_one_line(repr(target))[:40]}, not a factory; name a function or class that "
            f"returns a PythonAgent ({DOCS})"
        )
    return target


def _signature(call: Callable[..., Any]) -> inspect.Signature | None:
    try:
        return inspect.signature(call)
    except (TypeError, ValueError):  # some builtins and C callables have none
        return None


def _check_navigator(agent: object, factory: _Factory, spec: str) -> None:
    """Refuse a factory's result that cannot fly: one line naming what it returned."""
    if isinstance(agent, TabularAgent):
        return
    shown = _one_line(repr(agent))[:60]
    if isinstance(agent, Navigator):
        hint = " (a Navigator: return the PythonAgent record that makes one per episode)"
    else:
        hint = ""
    try:
        ok = isinstance(agent, PythonAgent) and callable(agent.navigator)
        label = agent.label if ok else None  # type: ignore[attr-defined]
    except Exception:  # a label property that raises
        ok, label = False, None
    if not ok:
        raise ConfigError(
            f"navigator {spec!r}: {factory.where} returned {type(agent).__name__} {shown}, not "
            f"a navigator{hint}; a factory returns a PythonAgent: a record with a .label and "
            f"a .navigator(view, rng) method ({DOCS})"
        )
    if not isinstance(label, str) or not label:
        raise ConfigError(
            f"navigator {spec!r}: {factory.where} returned an agent whose .label is "
            f"{label!r}; give it a non-empty text label"
        )


def resolve_agent(spec: str, **overrides: object) -> TabularAgent | PythonAgent:
    """The navigator ``spec`` names, with parameters ``overrides`` (docs/model.md §4.10).

    A built-in name gives its record with the fields replaced (``alpha=1.0``); any other spec
    gives its factory's result, the factory called with ``overrides`` as keyword arguments,
    as a ``PluginAgent`` (a ``TabularAgent`` a factory returns is returned as it is).
    """
    import dataclasses

    if not isinstance(spec, str) or not spec.strip():
        raise ConfigError(f"a navigator is named by a non-empty text, got {spec!r}")
    if spec in _BUILTINS:
        try:
            return dataclasses.replace(_BUILTINS[spec], **overrides)  # type: ignore[type-var]
        except TypeError as exc:
            fields = ", ".join(f.name for f in dataclasses.fields(_BUILTINS[spec]))  # type: ignore[arg-type]
            raise ConfigError(f"bad parameter for agent {spec!r}: {exc}; valid: {fields}") from exc
    factory = _load_factory(spec)
    sig = _signature(factory.call)
    if sig is not None:
        try:
            sig.bind(*factory.args, **overrides)
        except TypeError as exc:
            takes = _parameter_text(sig, len(factory.args))
            raise ConfigError(
                f"bad parameter for navigator {spec!r}: {_one_line(exc)}; {factory.where} "
                f"takes {takes}"
            ) from None
    try:
        agent = factory.call(*factory.args, **overrides)
    except ImportError as exc:
        head = spec.partition(":")[0]
        if factory.args and head in AGENT_SCHEMES:  # a scheme whose extra is not installed
            extra = SCHEME_EXTRAS.get(head, head)
            raise ConfigError(
                f"navigator {spec!r} needs rfseek's {extra} extra ({_one_line(exc)}); install "
                f"it: pip install 'rfseek[{extra}]'"
            ) from None
        raise ConfigError(
            f"navigator {spec!r}: {factory.where} failed (ImportError: {_one_line(exc)})"
        ) from None
    except RfseekError as exc:
        raise ConfigError(f"navigator {spec!r}: {_one_line(exc)}") from None
    except Exception as exc:
        raise ConfigError(
            f"navigator {spec!r}: {factory.where} failed ({type(exc).__name__}: {_one_line(exc)})"
        ) from None
    _check_navigator(agent, factory, spec)
    if isinstance(agent, TabularAgent):
        return agent
    items = tuple(sorted(overrides.items(), key=lambda kv: kv[0]))
    return PluginAgent(spec=spec, overrides=items, agent=agent)


def _parameter_text(sig: inspect.Signature, skip: int) -> str:
    names = [p.name for p in list(sig.parameters.values())[skip:]
             if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]  # fmt: skip
    return f"the keyword parameters {', '.join(names)}" if names else "no parameters"


def check_agent_spec(spec: str) -> None:
    """Refuse a spec that names no navigator (imports its module; does not call the factory)."""
    if not isinstance(spec, str) or not spec.strip():
        raise ConfigError(f"a navigator is named by a non-empty text, got {spec!r}")
    if spec not in _BUILTINS:
        _load_factory(spec)


def agent_parameters(spec: str) -> tuple[str, ...] | None:
    """The parameters a navigator's table may set (None: its factory takes any keyword)."""
    import dataclasses

    if spec in _BUILTINS:
        return tuple(f.name for f in dataclasses.fields(_BUILTINS[spec]) if f.init)  # type: ignore[arg-type]
    factory = _load_factory(spec)
    sig = _signature(factory.call)
    if sig is None:
        return None
    params = list(sig.parameters.values())[len(factory.args) :]
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    return tuple(p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD))


def default_label(spec: str) -> str:
    """The sweep label of a navigator table without one: the spec, file-name safe.

    Built-in and installed names are their own label; elsewhere every run of characters other
    than letters, digits and ``. _ + -`` becomes ``-`` (``my_pkg.mod:make`` →
    ``my_pkg.mod-make``), and a label longer than 64 characters is cut, with its CRC-32 added.
    """
    label = _UNSAFE.sub("-", spec).strip("-") or "navigator"
    if not label[0].isalnum():
        label = f"n{label}"
    if len(label) > MAX_LABEL_CHARS:
        crc = zlib.crc32(spec.encode("utf-8"))
        label = f"{label[: MAX_LABEL_CHARS - 9]}-{crc:08x}"
    return label
