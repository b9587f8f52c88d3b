"""``rfseek tune``: an Optuna search over a navigator's declared parameters (docs/model.md §5.6).

A tune config is a sweep config (the world, the cells: speeds × windows, episodes per cell,
root seed) without ``navigators``, plus a ``[tune]`` table naming the navigator and the
search space::

    [tune]
    navigator = "q-varying"        # an agent registry name
    sampler = "tpe"                # tpe (default) or random
    pruner = "median"              # median (default), halving or none
    startup_trials = 5             # trials before TPE models and before pruning starts
    include_default = true         # trial 0 flies the navigator's defaults (the baseline)
    fixed = { learning_rate = "varying" }   # parameters held fixed (optional)
    [tune.parameters.alpha_best]   # one table per tuned parameter
    low = 0.02
    high = 1.0
    log = true                     # sample on a log scale (low > 0)
    [tune.parameters.states]
    choices = ["table1", "single"]

Every parameter is checked against the navigator before anything runs: a name that is
neither a navigator table key (``epsilon``, ``gamma``, ``alpha``, ``alpha_worst``,
``alpha_best``, ``kind``, ``states``, ``learning_rate``) nor a field of the agent record is
refused with the closest name, and ``low``, ``high`` and every choice are validated as that
parameter's value (so the schema's bounds apply: ε in [0, 1], …).

**Objective** (minimised). Each cell (speed × window) of a trial is scored from its censored
median time T̃ over the oracle time T_o (docs/model.md §5.3) and its success rate p:
``log(min(T̃, T_max) / T_o) + PENALTY · max(0, 0.5 − p) / 0.5``. Below 50 % success the
censored median is +∞ (beyond T_max); it counts as T_max there and the penalty (one e-fold,
×2.7, at p = 0) keeps ordering such cells by their success rate, continuously at p = 0.5.
The trial's value is the mean over its cells, so a halving of every cell's median is −0.69.

**Pruning.** The cells run in config order (speed, then window); after each the running mean
of the cell scores is reported as the intermediate value at step k (k cells done), and the
pruner (``MedianPruner``: the running mean is worse than the median of the completed trials'
at the same step, after ``startup_trials`` completed trials; ``SuccessiveHalvingPruner``
with rungs at 1, 3, 9… cells) stops a hopeless trial after its first cells. Pruned trials
keep their stored cells but never become the best.

**Determinism.** Trial k's sampler is seeded from ``SeedSequence([seed, k])`` and the history
of finished trials, so the same config gives the same trials; every cell of every trial uses
the same label (``tuned``) and so the same random stream: trials are compared on common
random numbers, and a trial's ``config.toml`` re-run with ``rfseek sweep`` gives its rows.
Rows do not depend on ``--workers``. An interrupted tune resumes (``--resume``) by continuing
its unfinished trial with the same parameters and its stored cells.

The folder::

    DIR/
      tune.toml            the resolved tune config (a resume with another is refused)
      study.db             the Optuna study (SQLite)
      trials/trial-NNNN/   one sweep store per trial (``rfseek.load`` reads it)
      trials.csv           one row per trial: state, value, cells, parameters
      best.toml            a sweep config: the default and the best setting, ready to confirm
      confirm/             with --confirm: the best against the default on fresh seeds
      confirm.csv          per cell: medians, success, Mann–Whitney p, interval verdict
"""

from __future__ import annotations

import csv
import dataclasses
import difflib
import io
import math
import time
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np
from pydantic import Field, ValidationError, field_validator, model_validator

from rfseek.agents import AGENTS, agent_names, make_agent
from rfseek.engine import Summary
from rfseek.errors import ConfigError, OutputError, RfseekError
from rfseek.outputs import atomic_write_text, check_output_folder, folder_entries
from rfseek.params import Record, Seed, bounded, describe_error

from .cells import build_cells, check_cells
from .claims import compare
from .config import NavigatorConfig, SweepConfig, config_differences, validate_config
from .config_io import read_toml
from .store import STORE_FILES, CellSummary, SweepStore, folder_lock
from .sweep import run_cell, run_sweep, sigterm_as_interrupt

__all__ = [
    "DEFAULT_LABEL",
    "PENALTY",
    "TUNED_LABEL",
    "Confirmation",
    "ParameterSpec",
    "TrialRecord",
    "TuneConfig",
    "TuneOutcome",
    "TuneSettings",
    "cell_score",
    "confirm_best",
    "load_tune_config",
    "loads_tune_config",
    "require_optuna",
    "run_tune",
]

PENALTY = 1.0  # added to a cell's log ratio at 0 % success (linear from 50 %)
TUNED_LABEL = "tuned"  # every trial's navigator label: one random stream per cell
DEFAULT_LABEL = "default"
STUDY_NAME = "rfseek-tune"
TUNE_FILE = "tune.toml"
STUDY_FILE = "study.db"
TRIALS_DIR = "trials"
TRIALS_CSV = "trials.csv"
BEST_FILE = "best.toml"
CONFIRM_DIR = "confirm"
CONFIRM_CSV = "confirm.csv"
MAX_TRIALS = 10_000
ALPHA = 0.05  # the confirmation's family-wise level (Holm over the cells)
# Navigator table keys that are scalar parameters (the rest of NavigatorConfig: name, label,
# state_edges_dbm, params); any other name must be a field of the agent record (``params``).
_TABLE_KEYS = ("kind", "states", "learning_rate", "epsilon", "gamma", "alpha", "alpha_worst",
               "alpha_best")  # fmt: skip
_FLOAT_KEYS = ("epsilon", "gamma", "alpha", "alpha_worst", "alpha_best")

Scalar = float | int | str | bool


class ParameterSpec(Record):
    """One tuned parameter: a range (``low``, ``high``, ``log``) or a list of ``choices``."""

    low: float | int | None = Field(None, description="lowest value (with high)")
    high: float | int | None = Field(None, description="highest value (with low)")
    log: bool = Field(False, description="sample on a log scale (low > 0)")
    choices: list[Scalar] | None = Field(
        None, min_length=1, max_length=64, description="the values to choose from"
    )

    @model_validator(mode="after")
    def _range_or_choices(self) -> ParameterSpec:
        if self.choices is not None:
            if self.low is not None or self.high is not None or self.log:
                raise ValueError("give either choices or low/high (and log), not both")
            return self
        if self.low is None or self.high is None:
            raise ValueError("give low and high (a range) or choices (a list)")
        if not self.low < self.high:
            raise ValueError(f"low = {self.low} must be below high = {self.high}")
        if self.log and self.low <= 0:
            raise ValueError(f"log = true needs low > 0, got low = {self.low}")
        return self


class TuneSettings(Record):
    """The ``[tune]`` table: which navigator, which parameters, how to search."""

    navigator: str = Field(description="agent registry name")
    sampler: Literal["tpe", "random"] = Field("tpe", description="Optuna sampler")
    pruner: Literal["median", "halving", "none"] = Field("median", description="Optuna pruner")
    startup_trials: int = bounded(
        "trials before TPE models and pruning starts", "", 0, 1000, lo_open=False, default=5
    )
    include_default: bool = Field(True, description="trial 0 flies the navigator's defaults")
    confirm_seed: Seed | None = Field(None, description="root seed of --confirm (seed + 1)")
    fixed: dict[str, Scalar] = Field(
        default_factory=dict, max_length=64, description="parameters held fixed"
    )
    parameters: dict[str, ParameterSpec] = Field(
        min_length=1, max_length=32, description="the search space"
    )

    @field_validator("navigator")
    @classmethod
    def _registered(cls, value: str) -> str:
        names = agent_names()
        if value not in names:
            close = difflib.get_close_matches(value, names, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"unknown navigator {value!r}{hint} (choose from {', '.join(names)})")
        return value


@dataclass(frozen=True)
class TuneConfig:
    """A checked tune config: the sweep it flies (one placeholder navigator) and ``[tune]``."""

    base: SweepConfig  # navigators = [the default navigator, label "default"]
    settings: TuneSettings
    kinds: dict[str, Literal["float", "int", "categorical"]]  # parameter → how it is drawn

    @property
    def confirm_seed(self) -> int:
        """The confirmation's root seed: ``[tune] confirm_seed``, else the tune's seed + 1."""
        s = self.settings.confirm_seed
        return s if s is not None else self.base.seed + 1

    def navigator_table(self, values: dict[str, Scalar], label: str) -> dict[str, Any]:
        """A ``[[navigators]]`` table: the navigator, its fixed and given parameters."""
        table: dict[str, Any] = {"name": self.settings.navigator, "label": label}
        params: dict[str, Scalar] = {}
        for key, value in {**self.settings.fixed, **values}.items():
            if key in _TABLE_KEYS:
                table[key] = float(value) if key in _FLOAT_KEYS else value
            else:
                params[key] = value
        if params:
            table["params"] = params
        return table

    def defaults(self) -> dict[str, Scalar]:
        """The tuned parameters' values in the navigator with the fixed ones applied."""
        nav = NavigatorConfig.model_validate(self.navigator_table({}, DEFAULT_LABEL))
        agent = make_agent(nav.name, **nav.overrides())
        return {name: getattr(agent, name) for name in self.settings.parameters}

    def trial_config(self, index: int, values: dict[str, Scalar]) -> SweepConfig:
        """The sweep of trial ``index``: the base cells, one navigator labelled ``tuned``."""
        return self.base.with_changes(
            {"name": _trial_name(self.base.name, index),
             "navigators": [self.navigator_table(values, TUNED_LABEL)]}
        )  # fmt: skip

    def as_toml(self) -> str:
        """The resolved config as TOML (``loads_tune_config`` reads it back equal)."""
        import tomli_w

        data = self.base.model_dump(exclude_none=True)
        del data["navigators"]
        data["tune"] = self.settings.model_dump(exclude_none=True)
        return tomli_w.dumps(data)


def _trial_name(name: str, index: int) -> str:
    stem = name[: 64 - len("-trial-0000")]
    return f"{stem}-trial-{index:04d}"


def _problem(source: str, where: str, message: str) -> ConfigError:
    return ConfigError(f"{source}: [tune.parameters.{where}]: {message}")


def _kind(
    nav: str, name: str, spec: ParameterSpec, source: str
) -> Literal["float", "int", "categorical"]:
    """How a parameter is drawn; an unknown or non-scalar parameter is refused, named."""
    record = AGENTS[nav]
    if not dataclasses.is_dataclass(record):  # every built-in is a frozen record
        raise _problem(source, name, f"{nav} declares no parameters")
    record_fields = {f.name: f for f in dataclasses.fields(record) if f.init}
    if name not in _TABLE_KEYS and name not in record_fields:
        valid = sorted({*_TABLE_KEYS, *record_fields} - {"state_edges_dbm", "label"})
        close = difflib.get_close_matches(name, valid, n=1, cutoff=0.5)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise _problem(
            source, name, f"{nav} has no such parameter{hint} (valid: {', '.join(valid)})"
        )
    default = getattr(record, name, None)
    if not isinstance(default, float | int | str | bool):
        raise _problem(source, name, f"{nav}.{name} is not a number or a name; it cannot be tuned")
    if spec.choices is not None:
        return "categorical"
    if isinstance(default, bool | str):
        raise _problem(source, name, f"{nav}.{name} = {default!r} is not a number: give choices")
    if isinstance(default, int) and name not in _FLOAT_KEYS:
        if not (isinstance(spec.low, int) and isinstance(spec.high, int)):
            raise _problem(source, name, f"{nav}.{name} is an integer: give integer low and high")
        return "int"
    return "float"


def _check_value(config: TuneConfig, values: dict[str, Scalar], where: str, source: str) -> None:
    """Refuse a navigator built with ``values``, in one line naming ``where``."""
    table = config.navigator_table(values, TUNED_LABEL)
    try:
        nav = NavigatorConfig.model_validate(table)
    except ValidationError as exc:
        problems = "; ".join(describe_error(e, NavigatorConfig) for e in exc.errors())
        raise ConfigError(f"{source}: {where}: {problems}") from None
    try:
        check_cells(config.base.with_changes({"navigators": [table]}))
    except RfseekError as exc:
        raise ConfigError(f"{source}: {where}: {exc}") from None
    del nav


def _validate(data: dict[str, Any], source: str) -> TuneConfig:
    if "navigators" in data:
        raise ConfigError(
            f"{source}: a tune config names its navigator in [tune] (navigator = ...); "
            "drop the navigators list"
        )
    table = data.pop("tune", None)
    if not isinstance(table, dict):
        raise ConfigError(
            f"{source}: no [tune] table; add one with navigator = ... and "
            "[tune.parameters.NAME] tables (see rfseek tune --help)"
        )
    try:
        settings = TuneSettings.model_validate(table)
    except ValidationError as exc:
        problems = [describe_error(e, TuneSettings) for e in exc.errors()]
        raise ConfigError(f"{source}: [tune] " + "; ".join(problems)) from None
    kinds = {
        name: _kind(settings.navigator, name, spec, source)
        for name, spec in settings.parameters.items()
    }
    for name in settings.fixed:
        if name in settings.parameters:
            raise ConfigError(f"{source}: [tune]: {name} is both fixed and tuned; keep one")
        _kind(settings.navigator, name, ParameterSpec.model_validate({"choices": [0]}), source)
    nav = {"name": settings.navigator, "label": DEFAULT_LABEL}
    base = validate_config({**data, "navigators": [nav]}, source=source)
    config = TuneConfig(base, settings, kinds)
    _check_value(config, {}, "[tune.fixed]", source)  # the fixed parameters, and the cells
    for name, spec in settings.parameters.items():
        probes = spec.choices if spec.choices is not None else [spec.low, spec.high]
        for i, value in enumerate(probes):
            assert value is not None
            what = f"choices[{i}]" if spec.choices is not None else ("low", "high")[i]
            shown = int(value) if kinds[name] == "int" else value
            where = f"[tune.parameters.{name}] {what} = {value!r}"
            _check_value(config, {name: shown}, where, source)
    if settings.include_default:
        for name, value in config.defaults().items():
            spec = settings.parameters[name]
            inside = (
                value in spec.choices
                if spec.choices is not None
                else spec.low <= value <= spec.high  # type: ignore[operator]
            )
            if not inside:
                raise _problem(
                    source, name,
                    f"include_default: the default {name} = {value!r} is outside the search "
                    "space; widen it or set include_default = false",
                )  # fmt: skip
    return config


def loads_tune_config(text: str | bytes, *, source: str = "config") -> TuneConfig:
    """A tune config from TOML text; every problem one ``ConfigError`` line."""
    return _validate(read_toml(text, source=source), source)


def load_tune_config(path: str | Path) -> TuneConfig:
    """A tune config from a TOML file (see the module docstring); raises ``ConfigError``."""
    file = Path(path)
    try:
        raw = file.read_bytes()
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{file}: cannot read the tune config ({exc}); check the path") from None
    return loads_tune_config(raw, source=str(file))


def _differences(stored: TuneConfig, new: TuneConfig) -> list[str]:
    diff = config_differences(stored.base, new.base)
    a, b = stored.settings.model_dump(), new.settings.model_dump()
    diff += [f"tune.{k}: {a[k]!r} → {b[k]!r}" for k in a if a[k] != b[k]]
    return diff


# ---------------------------------------------------------------- the objective


def cell_score(summary: Summary, t_max_s: float) -> float:
    """One cell's score (lower is better): see the module docstring."""
    oracle = summary.oracle_time_s
    if not (math.isfinite(oracle) and oracle > 0):
        raise ConfigError(
            f"the oracle's time is {oracle} s: the start is at the source; move the source"
        )
    median = min(summary.median_time_s, t_max_s)
    shortfall = max(0.0, 0.5 - summary.success_rate) / 0.5
    return math.log(median / oracle) + PENALTY * shortfall


# ---------------------------------------------------------------- the search


class TuneMonitor(Protocol):
    """What a tune reports while it runs (the CLI draws its progress from it)."""

    def start(self, total_trials: int, done_trials: int) -> None:
        """Called once: the trials asked for, and those already finished."""

    def trial(self, index: int, params: dict[str, Scalar], episodes: int) -> None:
        """Trial ``index`` starts (``episodes``: its episodes, stored ones included)."""

    def cell(self, cell_id: str, stored: bool) -> None:
        """A cell is done (``stored``: it was already in the trial's store)."""

    def advance(self, episodes: int) -> None:
        """``episodes`` more episodes are done (called from worker threads)."""


class _Silent:
    def start(self, total_trials: int, done_trials: int) -> None:
        pass

    def trial(self, index: int, params: dict[str, Scalar], episodes: int) -> None:
        pass

    def cell(self, cell_id: str, stored: bool) -> None:
        pass

    def advance(self, episodes: int) -> None:
        pass


class _Advance:
    """A sweep monitor that forwards episodes to a tune monitor."""

    def __init__(self, monitor: TuneMonitor) -> None:
        self.monitor = monitor

    def start(self, total_episodes: int, done_episodes: int) -> None:
        pass

    def cell(self, cell_id: str) -> None:
        pass

    def advance(self, episodes: int) -> None:
        self.monitor.advance(episodes)


@dataclass(frozen=True)
class TrialRecord:
    """One trial as ``trials.csv`` holds it."""

    index: int
    state: str  # complete, pruned or running
    value: float  # the objective (pruned: the last intermediate value; NaN if none)
    cells: int  # cells scored
    params: dict[str, Scalar]
    wall_s: float  # run time of this trial's cells in the last run that touched it


@dataclass(frozen=True)
class TuneOutcome:
    """What a tune left in its folder."""

    root: Path
    trials: tuple[TrialRecord, ...]  # every trial, in order
    best: TrialRecord | None  # the complete trial of lowest value (first on ties)
    ran: int  # trials run (or continued) now


def require_optuna() -> None:
    """Refuse at once, in one line, when the ``[tune]`` extra (Optuna) is not installed."""
    _optuna()


def _optuna() -> Any:
    try:
        import optuna
    except ImportError:
        raise ConfigError(
            "rfseek tune needs Optuna; install the extra: pip install 'rfseek[tune]'"
        ) from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def _sampler(optuna: Any, settings: TuneSettings, seed: int, index: int) -> Any:
    """Trial ``index``'s sampler, seeded from (root seed, index) only."""
    s = int(np.random.SeedSequence([seed, index]).generate_state(1)[0])
    if settings.sampler == "random":
        return optuna.samplers.RandomSampler(seed=s)
    return optuna.samplers.TPESampler(seed=s, n_startup_trials=max(1, settings.startup_trials))


def _pruner(optuna: Any, settings: TuneSettings) -> Any:
    if settings.pruner == "median":
        return optuna.pruners.MedianPruner(n_startup_trials=settings.startup_trials)
    if settings.pruner == "halving":
        return optuna.pruners.SuccessiveHalvingPruner(min_resource=1, reduction_factor=3)
    return optuna.pruners.NopPruner()


def _suggest(trial: Any, config: TuneConfig) -> dict[str, Scalar]:
    values: dict[str, Scalar] = {}
    for name, spec in config.settings.parameters.items():
        kind = config.kinds[name]
        if kind == "categorical":
            values[name] = trial.suggest_categorical(name, spec.choices)
            continue
        assert spec.low is not None and spec.high is not None  # ParameterSpec's check
        if kind == "int":
            values[name] = trial.suggest_int(name, int(spec.low), int(spec.high), log=spec.log)
        else:
            values[name] = trial.suggest_float(
                name, float(spec.low), float(spec.high), log=spec.log
            )
    return values


@contextmanager
def _quiet() -> Iterator[None]:
    """Optuna warns when a resumed trial reports a step again (the value is the same)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*already reported.*")
        warnings.filterwarnings("ignore", category=UserWarning, module=r"optuna\..*")
        yield


def _check_folder(out: Path, config: TuneConfig, resume: bool) -> TuneConfig | None:
    """The refusals before anything is written; the stored config (None: a new tune)."""
    check_output_folder(out, option="--out")
    stored_file = out / TUNE_FILE
    entries = folder_entries(out, ignore=STORE_FILES)
    if entries and not stored_file.is_file():
        shown = ", ".join(entries[:3]) + (", …" if len(entries) > 3 else "")
        raise OutputError(
            f"--out {out}: a non-empty folder that is not an rfseek tune ({shown}); choose a "
            "new or empty folder (nothing was written)"
        )
    if not entries:
        return None
    if not resume:
        raise ConfigError(
            f"--out {out}: holds an earlier tune; continue it with --resume, or choose a new "
            "folder (nothing was overwritten)"
        )
    stored = loads_tune_config(stored_file.read_bytes(), source=str(stored_file))
    diff = _differences(stored, config)
    if diff:
        lines = "\n".join(f"  - {d}" for d in diff)
        raise ConfigError(
            f"--out {out}: its tune config differs from this one (folder → this):\n{lines}\n"
            f"Use a new --out folder for the new config, or resume with the folder's own "
            f"config: {stored_file}"
        )
    return stored


def run_tune(
    config: TuneConfig,
    out: str | Path,
    *,
    trials: int,
    resume: bool = False,
    workers: int | None = None,
    monitor: TuneMonitor | None = None,
) -> TuneOutcome:
    """Run trials until ``trials`` are finished (complete or pruned) in ``out``.

    ``trials`` counts the folder's trials, so a resume with the same number finishes the same
    study and a larger number extends it. On ``KeyboardInterrupt`` (and SIGTERM) the stored
    cells and the study are kept and the interrupt propagates; ``--resume`` continues.
    """
    if not 1 <= trials <= MAX_TRIALS:
        raise ConfigError(f"--trials must be 1 to {MAX_TRIALS}, got {trials}")
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    root = Path(out)
    optuna = _optuna()
    _check_folder(root, config, resume)
    mon: TuneMonitor = monitor if monitor is not None else _Silent()
    ran = 0
    with sigterm_as_interrupt(), folder_lock(root, "tune"), _quiet():
        if _check_folder(root, config, resume) is None:  # again, now that no one writes
            atomic_write_text(root / TUNE_FILE, config.as_toml())
        storage = optuna.storages.RDBStorage(f"sqlite:///{(root / STUDY_FILE).resolve()}")
        study = optuna.create_study(
            study_name=STUDY_NAME, storage=storage, direction="minimize", load_if_exists=True,
            pruner=_pruner(optuna, config.settings),
        )  # fmt: skip
        mon.start(trials, len(_finished(study, optuna)))
        try:
            while True:
                running = study.get_trials(
                    deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)
                )
                finished = _finished(study, optuna)
                if not running and len(finished) >= trials:
                    break
                index = len(finished)
                study.sampler = _sampler(optuna, config.settings, config.base.seed, index)
                if running:  # an interrupted trial: continue it, same parameters
                    trial = optuna.trial.Trial(study, running[0]._trial_id)
                else:
                    if index == 0 and config.settings.include_default:
                        study.enqueue_trial(config.defaults())
                    trial = study.ask()
                trial.set_user_attr("index", index)
                _run_trial(study, trial, index, config, root, workers, mon, optuna)
                ran += 1
        finally:
            records = _records(study, optuna)
            _write_trials_csv(root, config, records)
            best = _best(records)
            if best is not None:
                atomic_write_text(root / BEST_FILE, _best_toml(config, best, len(records)))
    return TuneOutcome(root, tuple(records), best, ran)


def _finished(study: Any, optuna: Any) -> list[Any]:
    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    return list(study.get_trials(deepcopy=False, states=states))


def _run_trial(
    study: Any, trial: Any, index: int, config: TuneConfig, root: Path, workers: int | None,
    mon: TuneMonitor, optuna: Any,
) -> None:  # fmt: skip
    """Run one trial's cells into its store, reporting after each; tell the study the end."""
    values = _suggest(trial, config)
    cfg = config.trial_config(index, values)
    cells = build_cells(cfg)
    folder = root / TRIALS_DIR / f"trial-{index:04d}"
    mon.trial(index, values, cfg.total_episodes)
    start = time.perf_counter()
    scores: list[float] = []
    pruned = False
    with SweepStore.open(folder, cfg, resume=SweepStore.holds_results(folder)) as store:
        try:
            done = store.completed()
            for step, cell in enumerate(cells):
                stored = cell.cell_id in done
                if not stored:
                    rows = run_cell(
                        cell.spec, cfg.episodes, cfg.seed, cell.stream, workers=workers,
                        monitor=_Advance(mon),
                    )  # fmt: skip
                    store.write_cell(cell, rows)
                mon.cell(cell.cell_id, stored)
                scores.append(cell_score(store.cell_summary(cell).summary, cfg.episode.t_max_s))
                trial.report(float(np.mean(scores)), step)
                if step < len(cells) - 1 and trial.should_prune():
                    pruned = True
                    break
            store.write_summary(cells)
            store.finish()
        except BaseException:
            try:
                store.write_summary(cells)
                store.interrupted()
            except (OSError, RfseekError):
                pass
            raise
    trial.set_user_attr("cells", len(scores))
    trial.set_user_attr("wall_s", time.perf_counter() - start)
    if pruned:
        study.tell(trial, state=optuna.trial.TrialState.PRUNED)
    else:
        study.tell(trial, float(np.mean(scores)))


def _records(study: Any, optuna: Any) -> list[TrialRecord]:
    states = {
        optuna.trial.TrialState.COMPLETE: "complete",
        optuna.trial.TrialState.PRUNED: "pruned",
        optuna.trial.TrialState.RUNNING: "running",
    }
    out = []
    for t in study.get_trials(deepcopy=False):
        if t.state not in states or "index" not in t.user_attrs:
            continue
        if t.value is not None:
            value = float(t.value)
        elif t.intermediate_values:
            value = float(t.intermediate_values[max(t.intermediate_values)])
        else:
            value = math.nan
        out.append(
            TrialRecord(
                index=int(t.user_attrs["index"]),
                state=states[t.state],
                value=value,
                cells=int(t.user_attrs.get("cells", len(t.intermediate_values))),
                params=dict(t.params),
                wall_s=float(t.user_attrs.get("wall_s", math.nan)),
            )
        )
    return sorted(out, key=lambda r: r.index)


def _best(records: Sequence[TrialRecord]) -> TrialRecord | None:
    complete = [r for r in records if r.state == "complete"]
    return min(complete, key=lambda r: (r.value, r.index)) if complete else None


def _write_trials_csv(root: Path, config: TuneConfig, records: Sequence[TrialRecord]) -> None:
    names = list(config.settings.parameters)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["trial", "state", "value", "cells", *names, "wall_s"])
    for r in records:
        writer.writerow(
            [r.index, r.state, repr(r.value), r.cells, *(_text(r.params.get(n)) for n in names),
             f"{r.wall_s:.3f}"]
        )  # fmt: skip
    atomic_write_text(root / TRIALS_CSV, buf.getvalue())


def _text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return "" if value is None else str(value)


def confirm_config(
    config: TuneConfig, best: TrialRecord, episodes: int | None = None
) -> SweepConfig:
    """The confirmation sweep: the default and the best setting on the confirm seed."""
    return config.base.with_changes(
        {
            "name": f"{config.base.name[:56]}-confirm",
            "seed": config.confirm_seed,
            "episodes": episodes if episodes is not None else config.base.episodes,
            "navigators": [
                config.navigator_table({}, DEFAULT_LABEL),
                config.navigator_table(dict(best.params), TUNED_LABEL),
            ],
        }
    )


def _best_toml(config: TuneConfig, best: TrialRecord, n_trials: int) -> str:
    from .config_io import dumps_config

    shown = ", ".join(f"{k} = {_text(v)}" for k, v in best.params.items())
    head = (
        f"# rfseek tune: the best of {n_trials} trials is trial {best.index} "
        f"(objective {best.value:.4f}; lower is better): {shown}\n"
        f"# The default ({DEFAULT_LABEL}) and the best ({TUNED_LABEL}) on fresh seeds "
        f"(seed {config.confirm_seed}); confirm with rfseek tune ... --resume --confirm N,\n"
        "# or run it as a sweep: rfseek sweep best.toml --out DIR\n"
    )
    return head + dumps_config(confirm_config(config, best))


# ---------------------------------------------------------------- confirmation


@dataclass(frozen=True)
class CellTest:
    """One cell of the confirmation: the two settings and the tests between them."""

    speed_mps: float
    window_s: float
    default: Summary
    tuned: Summary
    p_value: float  # two-sided Mann–Whitney U on censored times
    p_holm: float  # Holm-adjusted over the cells
    interval: int  # claims.compare(tuned, default): +1 tuned better, −1 worse, 0 cannot tell


@dataclass(frozen=True)
class Confirmation:
    """The best against the default on fresh seeds, cell by cell."""

    cells: tuple[CellTest, ...]
    episodes: int
    seed: int

    @property
    def wins(self) -> int:
        """Cells where the tuned setting is faster (Holm p < 0.05, its median lower)."""
        return sum(c.p_holm < ALPHA and _faster(c.tuned, c.default) for c in self.cells)

    @property
    def losses(self) -> int:
        """Cells where the default is faster (Holm p < 0.05, its median lower)."""
        return sum(c.p_holm < ALPHA and _faster(c.default, c.tuned) for c in self.cells)

    @property
    def significant(self) -> bool:
        """Better somewhere, worse nowhere, at the family-wise 5 % level."""
        return self.wins > 0 and self.losses == 0


def _faster(a: Summary, b: Summary) -> bool:
    return (a.median_time_s, -a.success_rate) < (b.median_time_s, -b.success_rate)


def _censored_times(store: SweepStore, cell: Any) -> np.ndarray:
    result = store.read_cell(cell)
    return np.where(result.success, result.time_s, np.inf)


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of ``p_values`` (same order)."""
    m = len(p_values)
    order = sorted(range(m), key=lambda i: p_values[i])
    adjusted = [0.0] * m
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p_values[i]))
        adjusted[i] = running
    return adjusted


def confirm_best(
    config: TuneConfig,
    out: str | Path,
    episodes: int,
    *,
    workers: int | None = None,
    monitor: Any = None,
) -> Confirmation:
    """Run (or resume) the confirmation sweep into ``out/confirm``; test cell by cell.

    Per cell: a two-sided Mann–Whitney U test on the censored times (a truncated episode is
    +∞, ranked last), Holm-adjusted over the cells, and ``claims.compare``'s disjoint 95 %
    intervals. Writes ``confirm.csv``.
    """
    from scipy import stats

    root = Path(out)
    best = _read_best(root, config)
    cfg = confirm_config(config, best, episodes)
    folder = root / CONFIRM_DIR
    with folder_lock(root, "tune"):
        outcome = run_sweep(cfg, folder, resume=SweepStore.holds_results(folder),
                            workers=workers, monitor=monitor)  # fmt: skip
    cells = build_cells(cfg)
    by_key = {(c.navigator, c.speed_mps, c.window_s): c for c in cells}
    rows = {(r.navigator, r.speed_mps, r.window_s): r for r in outcome.summaries}
    store = SweepStore(folder, cfg)  # read only: the sweep above has finished
    tests: list[tuple[float, float, CellSummary, CellSummary, float]] = []
    for v in cfg.speeds_mps:
        for w in cfg.windows_s:
            a = _censored_times(store, by_key[(DEFAULT_LABEL, v, w)])
            b = _censored_times(store, by_key[(TUNED_LABEL, v, w)])
            if np.all(np.isinf(a)) and np.all(np.isinf(b)):
                p = 1.0
            else:
                p = float(stats.mannwhitneyu(b, a, alternative="two-sided").pvalue)
            tests.append((v, w, rows[(DEFAULT_LABEL, v, w)], rows[(TUNED_LABEL, v, w)], p))
    adjusted = holm([t[4] for t in tests])
    result = Confirmation(
        cells=tuple(
            CellTest(v, w, d.summary, t.summary, p, ph, compare(t, d))
            for (v, w, d, t, p), ph in zip(tests, adjusted, strict=True)
        ),
        episodes=cfg.episodes,
        seed=cfg.seed,
    )
    _write_confirm_csv(root, result)
    return result


def _read_best(root: Path, config: TuneConfig) -> TrialRecord:
    optuna = _optuna()
    if not (root / STUDY_FILE).is_file():
        raise ConfigError(f"--out {root}: no tune here yet; run the trials first")
    study = optuna.load_study(study_name=STUDY_NAME, storage=f"sqlite:///{root / STUDY_FILE}")
    best = _best(_records(study, optuna))
    if best is None:
        raise ConfigError(f"--out {root}: no complete trial yet; run more trials first")
    return best


def _write_confirm_csv(root: Path, result: Confirmation) -> None:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(
        ["speed_mps", "window_s", "default_median_s", "default_success", "tuned_median_s",
         "tuned_success", "mannwhitney_p", "holm_p", "intervals"]
    )  # fmt: skip
    for c in result.cells:
        writer.writerow(
            [repr(c.speed_mps), repr(c.window_s), repr(c.default.median_time_s),
             repr(c.default.success_rate), repr(c.tuned.median_time_s),
             repr(c.tuned.success_rate), repr(c.p_value), repr(c.p_holm), c.interval]
        )  # fmt: skip
    atomic_write_text(root / CONFIRM_CSV, buf.getvalue())
