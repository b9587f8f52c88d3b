"""The sweep config's schema: pydantic records, their checks and messages, what they build.

``validate_config``/``validate_run`` turn a parsed document into a checked record, every problem
in one ``ConfigError`` (the messages come from ``rfseek.params.describe_error``); the loaders of
TOML text are in ``config_io``, the grid of cells in ``cells``, the differences in
``config_diff``. ``rfseek.experiments.config`` re-exports all of them.
"""

from __future__ import annotations

import difflib
from typing import Annotated, Any, Literal

from pydantic import (
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from rfseek.agents import AGENTS, TabularAgent, make_agent
from rfseek.agents.plugins import agent_parameters, check_agent_spec, default_label
from rfseek.engine import EpisodeSpec
from rfseek.errors import ConfigError, RfseekError
from rfseek.params import (
    MAX_SAMPLE_RATE_HZ,
    MAX_SINUSOIDS,
    MIN_SINUSOIDS,
    EpisodeConfig,
    describe_error,
    episode_memory_problem,
    sampling_problems,
    sensitivity_field,
)
from rfseek.params import Episodes as _Episodes
from rfseek.params import Record as _Record
from rfseek.params import Seed as _Seed
from rfseek.params import Speed as _Speed
from rfseek.params import Window as _Window
from rfseek.params import bounded as _bounded
from rfseek.radio import Channel, Fading, PathLoss
from rfseek.radio.building import Building
from rfseek.world import FloorPlan, load_map

MAX_CONFIG_BYTES = 1 << 20  # a config file larger than 1 MiB is refused unread
LABEL_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9._+-]{0,63}$"


class MapConfig(_Record):
    """Which floor plan: a built-in name or a file (docs/model.md §1)."""

    name: str = Field(
        "office-120x75", min_length=1, max_length=4096, description="built-in map or file"
    )
    cell_m: float | None = _bounded("cell size of a map file", "m", 0.0, 10.0, default=None)
    start_m: list[float] | None = Field(
        None, min_length=2, max_length=2, description="UAV start [x, y] of an image map [m]"
    )
    source_m: list[float] | None = Field(
        None,
        min_length=2,
        max_length=2,
        description="source [x, y] [m]: required for an image map, moves any other map's",
    )

    @field_validator("name")
    @classmethod
    def _printable(cls, value: str) -> str:
        if not value.isprintable():
            raise ValueError("map name must be printable text (no control characters)")
        return value


class ChannelConfig(_Record):
    """The radio channel and how it is sampled (docs/model.md §2)."""

    p_tx_dbm: float = _bounded(
        "transmit power P_tx", "dBm", -200.0, 100.0, lo_open=False, default=0.0
    )
    pathloss: Literal[
        "3gpp-36.814", "free-space", "max-3gpp-fs", "log-distance",
        "cost231-multiwall", "winner2-a1", "3gpp-38.901-inh", "itu-p1238",
    ] = Field("3gpp-36.814", description="path-loss model (indoor: the last four)")  # fmt: skip
    pathloss_exponent: float = _bounded("log-distance exponent n", "", 0.0, 10.0, default=3.0)
    ref_distance_m: float = _bounded("log-distance reference d0", "m", 0.0, 1000.0, default=1.0)
    ref_loss_db: float | None = _bounded(
        "log-distance PL(d0)", "dB", -100.0, 300.0, lo_open=False, default=None
    )
    min_distance_m: float = _bounded("distance clamp", "m", 0.0, 1000.0, default=1.0)
    carrier_hz: float = _bounded("carrier f_c", "Hz", 1e6, 1e12, lo_open=False, default=2.4e9)
    generator: Literal["sos", "iid", "none"] = Field("sos", description="fading generator")
    domain: Literal["spatial", "temporal"] = Field("spatial", description="fading domain")
    n_sinusoids: int = _bounded(
        "sinusoids N of sos", "", MIN_SINUSOIDS, MAX_SINUSOIDS, lo_open=False, default=32
    )
    k_factor: float = _bounded("Rician K", "", 0.0, 1e6, lo_open=False, default=0.0)
    los_angle_rad: float = _bounded("LOS arrival angle", "rad", -7.0, 7.0, default=0.0)
    sample_rate_hz: float = _bounded(
        "RSS sample rate f_rss", "Hz", 0.0, MAX_SAMPLE_RATE_HZ, default=100.0
    )
    average: Literal["db", "linear"] = Field("db", description="window average")
    sensitivity_dbm: float | None = sensitivity_field()
    # The building (radio/building.py): None = the model's default.
    wall_loss_heavy_db: float | None = _bounded(
        "loss per heavy wall crossed", "dB", 0.0, 200.0, lo_open=False, default=None
    )
    wall_loss_light_db: float | None = _bounded(
        "loss per light wall crossed", "dB", 0.0, 200.0, lo_open=False, default=None
    )
    wall_loss_glass_db: float | None = _bounded(
        "loss per glass wall crossed", "dB", 0.0, 200.0, lo_open=False, default=None
    )
    wall_loss_door_db: float | None = _bounded(
        "loss per closed door crossed", "dB", 0.0, 200.0, lo_open=False, default=None
    )
    shadowing_db: float | None = _bounded(
        "shadowing σ (default: the model's per LOS/NLOS; 0 = none)", "dB", 0.0, 30.0,
        lo_open=False, default=None,
    )  # fmt: skip
    shadowing_corr_m: float | None = _bounded(
        "shadowing decorrelation distance d_corr (default: the model's)", "m", 0.0, 1000.0,
        default=None,
    )  # fmt: skip
    los_fading: bool = Field(
        True, description="Rician with the model's K where LOS, Rayleigh where NLOS"
    )
    radio_map: str | None = Field(
        None, min_length=1, description="radio map file (.npz grid or .csv survey)"
    )
    los_rule: Literal["geometric", "probability"] = Field(
        "geometric",
        description="LOS per cell: geometric (no wall crossed) or probability (38.901 InH "
        "Pr_LOS, drawn per episode)",
    )

    @field_validator("los_rule")
    @classmethod
    def _los_rule_fits(cls, value: str, info: ValidationInfo) -> str:
        pathloss, radio_map = info.data.get("pathloss"), info.data.get("radio_map")
        if value == "probability" and pathloss != "3gpp-38.901-inh":
            raise ValueError(
                f"draws 3GPP TR 38.901 InH's LOS probability, so it needs pathloss "
                f"3gpp-38.901-inh (--pathloss), got {pathloss!r}; or use los_rule geometric"
            )
        if value == "probability" and radio_map is not None:
            raise ValueError(
                "draws the LOS of a path-loss model, and a radio map holds its own: drop "
                "radio_map (--radio-map), or use los_rule geometric"
            )
        return value

    def build(self) -> Channel:
        """The engine's channel record."""
        pathloss = PathLoss(
            model=self.pathloss,
            carrier_hz=self.carrier_hz,
            exponent=self.pathloss_exponent,
            ref_distance_m=self.ref_distance_m,
            ref_loss_db=self.ref_loss_db,
            min_distance_m=self.min_distance_m,
        )
        fading = Fading(
            generator=self.generator,
            domain=self.domain,
            n_sinusoids=self.n_sinusoids,
            k_factor=self.k_factor,
            los_angle_rad=self.los_angle_rad,
            carrier_hz=self.carrier_hz,
        )
        losses = {
            name: value
            for name, value in (
                ("heavy", self.wall_loss_heavy_db), ("light", self.wall_loss_light_db),
                ("glass", self.wall_loss_glass_db), ("door", self.wall_loss_door_db),
            )
            if value is not None
        }  # fmt: skip
        building = Building(
            wall_loss_db=losses,
            shadowing_db=self.shadowing_db,
            shadowing_corr_m=self.shadowing_corr_m,
            los_fading=self.los_fading,
            radio_map=self.radio_map,
            los_rule=self.los_rule,
        )
        return Channel(
            p_tx_dbm=self.p_tx_dbm,
            pathloss=pathloss,
            fading=fading,
            sample_rate_hz=self.sample_rate_hz,
            average=self.average,
            building=building,
            sensitivity_dbm=self.sensitivity_dbm,
        )


_Prob = Annotated[
    float | None, _bounded("a probability or rate", "", 0.0, 1.0, lo_open=False, default=None)
]


class NavigatorConfig(_Record):
    """One navigator: its name, a label, and overrides of its parameters.

    The name is a built-in's, an installed navigator's (entry point ``rfseek.navigators``),
    ``package.module:factory`` or ``scheme:rest`` (``agents/plugins.py``, docs/model.md
    §4.10); it is what a stored sweep records.
    """

    name: str = Field(
        min_length=1,
        max_length=1024,
        description="navigator: built-in or installed name, or package.module:factory",
    )
    label: str | None = Field(
        None, pattern=LABEL_PATTERN, description="unique label: letters, digits, . _ + -"
    )
    kind: Literal["q", "random-walk"] | None = Field(None, description="learner kind")
    states: Literal["table1", "single"] | None = Field(None, description="state set")
    learning_rate: Literal["fixed", "varying"] | None = Field(
        None, description="learning-rate schedule (alpha given: fixed)"
    )
    epsilon: _Prob = Field(None, description="ε of ε-greedy: 0 ≤ x ≤ 1")
    gamma: _Prob = Field(None, description="discount factor γ: 0 ≤ x ≤ 1")
    alpha: _Prob = Field(
        None, description="fixed learning rate α: 0 ≤ x ≤ 1 (sets learning_rate = fixed)"
    )
    alpha_worst: _Prob = Field(None, description="varying α at s' = 10: 0 ≤ x ≤ 1")
    alpha_best: _Prob = Field(None, description="varying α at s' = 1: 0 ≤ x ≤ 1")
    state_edges_dbm: list[float] | None = Field(
        None, min_length=9, max_length=9, description="nine descending Table 1 edges [dBm]"
    )
    params: dict[str, float | int | str | bool] | None = Field(
        None,
        max_length=64,
        description="other parameters of the agent record (e.g. n_trees of texplore)",
    )

    @field_validator("name")
    @classmethod
    def _registered(cls, value: str) -> str:
        try:
            check_agent_spec(value)
        except ConfigError as exc:
            text = str(exc).removeprefix(f"navigator {value!r}: ")  # the path names it
            raise ValueError(text.replace("unknown agent", "unknown navigator", 1)) from None
        return value

    @model_validator(mode="after")
    def _alpha_is_fixed(self) -> NavigatorConfig:
        if self.alpha is not None and self.learning_rate == "varying":
            raise ValueError(
                f"alpha = {self.alpha} is the fixed learning rate, but learning_rate = "
                "'varying': drop alpha (the varying schedule is alpha_worst … alpha_best) "
                "or set learning_rate = 'fixed'"
            )
        return self

    @property
    def resolved_label(self) -> str:
        """The label, or the name when none is given (``package.module:factory`` made file-name
        safe: ``package.module-factory``, ``plugins.default_label``)."""
        return self.label if self.label is not None else default_label(self.name)

    def overrides(self) -> dict[str, object]:
        """The agent parameters this table sets."""
        out: dict[str, object] = {}
        for key in ("kind", "states", "learning_rate", "epsilon", "gamma"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        for key in ("alpha", "alpha_worst", "alpha_best"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        if self.alpha is not None and isinstance(AGENTS.get(self.name), TabularAgent):
            out["learning_rate"] = "fixed"  # alpha is the fixed rate, on the CLI and in a config
        if self.state_edges_dbm is not None:
            out["state_edges_dbm"] = tuple(self.state_edges_dbm)
        out.update(self.params or {})
        return out


MAX_CELLS_PER_SWEEP = 10_000


class SweepConfig(_Record):
    """A whole sweep: navigators × speeds × windows, ``episodes`` each, from one root seed."""

    name: str = Field("sweep", pattern=LABEL_PATTERN, description="sweep label")
    episodes: _Episodes
    seed: _Seed = 0
    speeds_mps: list[_Speed] = Field(min_length=1, max_length=64, description="UAV speeds [m/s]")
    windows_s: list[_Window] = Field(
        min_length=1, max_length=64, description="averaging windows T_S [s]"
    )
    map: MapConfig = Field(default_factory=lambda: MapConfig.model_validate({}))
    channel: ChannelConfig = Field(default_factory=lambda: ChannelConfig.model_validate({}))
    episode: EpisodeConfig = Field(default_factory=lambda: EpisodeConfig.model_validate({}))
    navigators: list[NavigatorConfig] = Field(
        min_length=1, max_length=64, description="navigator tables"
    )

    @field_validator("speeds_mps", "windows_s")
    @classmethod
    def _distinct(cls, values: list[float]) -> list[float]:
        if len(set(values)) != len(values):
            raise ValueError(f"values must be distinct, got {values}")
        return values

    @field_validator("navigators")
    @classmethod
    def _unique_labels(cls, navs: list[NavigatorConfig]) -> list[NavigatorConfig]:
        labels = [n.resolved_label for n in navs]
        doubled = sorted({x for x in labels if labels.count(x) > 1})
        if doubled:
            raise ValueError(
                f"navigator labels must be unique; {', '.join(doubled)} appear twice: "
                "give each navigator table its own label = '...'"
            )
        return navs

    @property
    def n_cells(self) -> int:
        """Navigators × speeds × windows."""
        return len(self.navigators) * len(self.speeds_mps) * len(self.windows_s)

    @property
    def total_episodes(self) -> int:
        """Episodes over the whole sweep."""
        return self.n_cells * self.episodes

    def with_changes(self, changes: dict[str, Any]) -> SweepConfig:
        """A validated copy with keys changed; dotted keys reach into tables (``episode.x``)."""
        data = self.model_dump()
        for key, value in changes.items():
            *parents, leaf = key.split(".")
            node = data
            for p in parents:
                node = node[p]
            node[leaf] = value
        return validate_config(data, source="overrides")


def _navigator_default() -> NavigatorConfig:
    return NavigatorConfig.model_validate({"name": "q-varying"})


class RunConfig(_Record):
    """One navigator on one map at one speed and window: ``rfseek run``/``fly``'s parameters.

    The command line's options are generated from these fields (``rfseek.cli._options``): the
    nested tables are the sweep config's, so every bound is the same in both doors.
    """

    map: MapConfig = Field(default_factory=lambda: MapConfig.model_validate({}))
    channel: ChannelConfig = Field(default_factory=lambda: ChannelConfig.model_validate({}))
    episode: EpisodeConfig = Field(default_factory=lambda: EpisodeConfig.model_validate({}))
    navigator: NavigatorConfig = Field(default_factory=_navigator_default)
    speed_mps: _Speed = 1.0
    window_s: _Window = 1.0
    seed: _Seed = 0
    episodes: _Episodes = 100

    def build_spec(self) -> EpisodeSpec:
        """The engine's episode record (loads the map; errors are ``ConfigError``)."""
        plan = _load_plan(self.map)
        nav = self.navigator
        _check_params(0, nav)
        try:
            channel = self.channel.build()
            agent = make_agent(nav.name, **nav.overrides())
            ep = self.episode
            return EpisodeSpec(
                plan=plan,
                agent=agent,
                channel=channel,
                speed_mps=self.speed_mps,
                window_s=self.window_s,
                obstacle_rule=ep.obstacle_rule,
                stop_margin_m=ep.stop_margin_m,
                success=ep.success,
                success_radius_m=ep.success_radius_m,
                t_max_s=ep.t_max_s,
            )
        except RfseekError:
            raise
        except (ValueError, TypeError, OverflowError) as exc:
            raise ConfigError(str(exc)) from exc


def _load_plan(cfg: MapConfig) -> FloorPlan:
    start = tuple(cfg.start_m) if cfg.start_m is not None else None
    source = tuple(cfg.source_m) if cfg.source_m is not None else None
    try:
        return load_map(cfg.name, cfg.cell_m, start_m=start, source_m=source)  # type: ignore[arg-type]
    except RfseekError as exc:
        if source is not None and f"source {source}" in str(exc):  # the moved source's fault
            raise ConfigError(
                f"map.source_m = {list(source)} (--source-m) on {cfg.name!r}: {exc}"
            ) from exc
        raise ConfigError(f"map.name = {cfg.name!r}: {exc}") from exc
    except (OSError, ValueError) as exc:
        raise ConfigError(f"map.name = {cfg.name!r}: cannot read it ({exc})") from exc


def _check_params(k: int, nav: NavigatorConfig) -> None:
    """Refuse parameters the agent record (or a plugin's factory) does not have, naming the
    closest one."""
    params = agent_parameters(nav.name)
    if params is None:  # a factory that takes any keyword
        return
    valid = list(params)
    for key in nav.params or {}:
        if key not in valid:
            close = difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(
                f"navigators[{k}].params.{key}: {nav.name} has no such parameter{hint} "
                f"(valid: {', '.join(valid)})"
            )


def validate_config(data: Any, *, source: str = "config") -> SweepConfig:
    """A parsed TOML document as a checked config; every problem in one ``ConfigError``."""
    try:
        config = SweepConfig.model_validate(data)
    except ValidationError as exc:
        problems = [describe_error(e, SweepConfig) for e in exc.errors()]
        head = f"{source}: {len(problems)} problem{'s' if len(problems) != 1 else ''}:"
        raise ConfigError("\n".join([head, *(f"  - {p}" for p in problems)])) from None
    except RecursionError:
        raise ConfigError(f"{source}: nested too deeply to be a sweep config") from None
    problems = [
        p
        for k, w in enumerate(config.windows_s)
        for p in sampling_problems(config.channel.sample_rate_hz, w, f"windows_s[{k}]")
    ]
    memory = episode_memory_problem(config.episodes, "episodes")
    problems += [memory] if memory else []
    if problems:
        head = f"{source}: {len(problems)} problem{'s' if len(problems) != 1 else ''}:"
        raise ConfigError("\n".join([head, *(f"  - {p}" for p in problems)]))
    if config.n_cells > MAX_CELLS_PER_SWEEP:
        raise ConfigError(
            f"{source}: {config.n_cells} cells (navigators × speeds × windows) is more than "
            f"{MAX_CELLS_PER_SWEEP}; split the sweep"
        )
    return config


def validate_run(
    data: Any, *, names: dict[str, str] | None = None, windowed: bool = True
) -> RunConfig:
    """One run's parameters checked against the schema; every problem in one ``ConfigError``.

    ``names`` maps dotted field paths (``channel.n_sinusoids``) to what the user typed
    (``--n-sinusoids``), so the message names the option; problems are joined on one line.
    ``windowed=False`` skips the checks that tie the window to the sample rate (for a
    command without windows, such as ``rss-trace``).
    """
    names = names or {}
    try:
        config = RunConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(
            "; ".join(describe_error(e, RunConfig, names) for e in exc.errors())
        ) from None
    where = names.get("window_s", "window_s")
    problems = (
        sampling_problems(config.channel.sample_rate_hz, config.window_s, where) if windowed else []
    )
    memory = episode_memory_problem(config.episodes, names.get("episodes", "episodes"))
    problems += [memory] if memory else []
    if problems:
        raise ConfigError("; ".join(problems))
    return config
