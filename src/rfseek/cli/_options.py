"""Options shared by the commands that build an episode (``run``, ``bench``, ``fly``)."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Annotated, Any

import typer

from rfseek.agents import agent_names, make_agent
from rfseek.engine import EpisodeSpec
from rfseek.errors import ConfigError
from rfseek.radio import Channel, Fading, PathLoss
from rfseek.world import FloorPlan, load_map

MapOpt = Annotated[str, typer.Option("--map", help="Built-in map name or a .txt/.png file.")]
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
AgentOpt = Annotated[str, typer.Option("--agent", help=f"Navigator: {', '.join(agent_names())}.")]
SpeedOpt = Annotated[float, typer.Option("--speed-mps", help="UAV speed v [m/s].")]
WindowOpt = Annotated[float, typer.Option("--window-s", help="Averaging window T_S [s].")]
SeedOpt = Annotated[int, typer.Option("--seed", help="Root seed of the episodes.")]
EpsOpt = Annotated[float | None, typer.Option("--epsilon", help="ε of ε-greedy.")]
GammaOpt = Annotated[float | None, typer.Option("--gamma", help="Discount factor γ.")]
AlphaOpt = Annotated[float | None, typer.Option("--alpha", help="Fixed learning rate α.")]
PtxOpt = Annotated[float, typer.Option("--p-tx-dbm", help="Transmit power [dBm].")]
PlOpt = Annotated[
    str,
    typer.Option("--pathloss", help="3gpp-36.814, free-space, max-3gpp-fs or log-distance."),
]
GenOpt = Annotated[str, typer.Option("--generator", help="Fading: sos, iid or none.")]
DomainOpt = Annotated[str, typer.Option("--domain", help="Fading domain: spatial or temporal.")]
NsOpt = Annotated[int, typer.Option("--n-sinusoids", help="Sinusoids of the SoS generator.")]
KOpt = Annotated[float, typer.Option("--k-factor", help="Rician K (0 = Rayleigh).")]
RateOpt = Annotated[float, typer.Option("--sample-rate-hz", help="RSS sample rate [Hz].")]
AvgOpt = Annotated[str, typer.Option("--average", help="Window average: db or linear.")]
RuleOpt = Annotated[
    str, typer.Option("--obstacle-rule", help="redraw (the paper) or stop (fly to the wall).")
]
SuccessOpt = Annotated[
    str, typer.Option("--success", help="state (s = 1, the paper) or radius (within r_v).")
]
RadiusOpt = Annotated[float, typer.Option("--success-radius-m", help="r_v [m].")]
TmaxOpt = Annotated[float, typer.Option("--t-max-s", help="Flight-time limit T_max [s].")]
OutOpt = Annotated[Path, typer.Option("--out", help="Output file.")]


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


def spec_options(values: dict[str, object]) -> dict[str, Any]:
    """The keyword arguments of ``build_spec`` picked from a command's ``locals()``."""
    names = inspect.signature(build_spec).parameters
    return {k: v for k, v in values.items() if k in names}


def build_spec(
    *,
    map_name: str,
    cell_m: float | None,
    start: str | None = None,
    source: str | None = None,
    agent: str,
    speed_mps: float,
    window_s: float,
    epsilon: float | None,
    gamma: float | None,
    alpha: float | None,
    p_tx_dbm: float,
    pathloss: str,
    generator: str,
    domain: str,
    n_sinusoids: int,
    k_factor: float,
    sample_rate_hz: float,
    average: str,
    obstacle_rule: str,
    success: str,
    success_radius_m: float,
    t_max_s: float,
) -> EpisodeSpec:
    """Validate the options and build the episode record (errors name the option)."""
    overrides: dict[str, object] = {}
    for name, value in (("epsilon", epsilon), ("gamma", gamma), ("alpha", alpha)):
        if value is not None:
            overrides[name] = value
    if alpha is not None and agent == "q-varying":
        overrides["learning_rate"] = "fixed"
    plan = load_plan(map_name, cell_m, start, source)
    channel = Channel(
        p_tx_dbm=p_tx_dbm,
        pathloss=PathLoss(model=pathloss),
        fading=Fading(
            generator=generator, domain=domain, n_sinusoids=n_sinusoids, k_factor=k_factor
        ),
        sample_rate_hz=sample_rate_hz,
        average=average,
    )
    return EpisodeSpec(
        plan=plan,
        agent=make_agent(agent, **overrides),
        channel=channel,
        speed_mps=speed_mps,
        window_s=window_s,
        obstacle_rule=obstacle_rule,
        success=success,
        success_radius_m=success_radius_m,
        t_max_s=t_max_s,
    )
