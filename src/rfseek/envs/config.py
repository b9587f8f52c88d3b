"""What the single and the vector environment share: their episode spec, spaces and options."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from rfseek.agents.observation import (
    RSS_ABOVE_TX_DB,
    RSS_BELOW_TX_DB,
    box_bounds_for_power,
    box_observation,
)
from rfseek.agents.tabular import TabularAgent
from rfseek.engine.kernel import N_HEADINGS, TIME_EPS_S
from rfseek.engine.spec import EpisodeSpec
from rfseek.errors import ConfigError, RfseekError, check_choice
from rfseek.params import (
    MAX_SEED,
    validate_env_kwargs,
)
from rfseek.radio import Channel
from rfseek.world import FloorPlan, load_map

__all__ = [
    "N_STATES",
    "OBSERVATIONS",
    "RESET_OPTIONS",
    "RSS_ABOVE_TX_DB",
    "RSS_BELOW_TX_DB",
    "action_space",
    "box_bounds",
    "box_bounds_for_power",
    "box_observation",
    "build_spec",
    "check_action",
    "check_render_mode",
    "check_seed",
    "fresh_root_seed",
    "observation_space",
    "plan_with_endpoints",
    "reset_plan",
]

OBSERVATIONS = ("discrete", "box")
N_STATES = 10  # Table 1 states s = 1..10, observed 0-based
RESET_OPTIONS = ("start_m", "source_m")


def build_spec(
    plan: str | os.PathLike[str] | FloorPlan,
    *,
    speed_mps: float,
    window_s: float,
    channel: Channel | None,
    obstacle_rule: str,
    stop_margin_m: float,
    success: str,
    success_radius_m: float,
    t_max_s: float,
    start_m: tuple[float, float] | None,
    source_m: tuple[float, float] | None,
) -> EpisodeSpec:
    """The episode spec an environment runs; its agent fields are unused (the user is the agent).

    The keyword arguments are checked against the schema (``rfseek.params``): the same bounds
    as ``rfseek run`` and a sweep config.
    """
    validate_env_kwargs(
        speed_mps=speed_mps, window_s=window_s, obstacle_rule=obstacle_rule,
        stop_margin_m=stop_margin_m, success=success, success_radius_m=success_radius_m,
        t_max_s=t_max_s,
    )  # fmt: skip
    if isinstance(plan, FloorPlan):
        floor = plan
    elif isinstance(plan, str | os.PathLike):
        floor = load_map(plan)
    else:
        raise ConfigError(
            f"plan must be a built-in map name, a path to a map file or a FloorPlan, "
            f"got {type(plan).__name__}"
        )
    floor = plan_with_endpoints(floor, start_m, source_m, what="constructor")
    if channel is not None and not isinstance(channel, Channel):
        raise ConfigError(f"channel must be an rfseek.radio.Channel, got {type(channel).__name__}")
    spec = EpisodeSpec(
        plan=floor,
        agent=TabularAgent(kind="random-walk"),  # unused: the env's user is the agent
        channel=channel if channel is not None else Channel(),
        speed_mps=speed_mps,
        window_s=window_s,
        obstacle_rule=obstacle_rule,
        stop_margin_m=stop_margin_m,
        success=success,
        success_radius_m=success_radius_m,
        t_max_s=t_max_s,
    )
    if not spec.window_s < spec.t_max_s - TIME_EPS_S:
        raise ConfigError(
            f"t_max_s ({spec.t_max_s} s) must be longer than one window ({spec.window_s} s): "
            "the reset flies the first window, so no step would be left; raise t_max_s"
        )
    return spec


def check_seed(seed: object, what: str = "seed") -> int:
    """A root seed in the one range 0 … 2^63 − 1 (as ``rfseek run --seed`` and a sweep config)."""
    if isinstance(seed, bool | np.bool_) or not isinstance(seed, int | np.integer):
        raise ConfigError(f"{what} must be an integer 0 … {MAX_SEED}, got {seed!r}")
    if not 0 <= int(seed) <= MAX_SEED:
        raise ConfigError(f"{what} = {int(seed)}: out of range; allowed 0 ≤ seed ≤ {MAX_SEED}")
    return int(seed)


def check_action(action: object, n: int = N_HEADINGS) -> int:
    """``action`` as a heading 0 … n − 1, or ``ConfigError``.

    Accepted, as ``gymnasium.spaces.Discrete.contains`` accepts them: a Python ``int``, a
    numpy integer scalar (``np.int64(3)``, ``np.uint8(7)``: the dtype is only storage, the
    value is a valid heading) or a 0-d integer array. Refused, unlike ``Discrete.contains``:
    ``bool`` and ``np.bool_`` (``True`` is an ``int`` in Python, but a heading given as a truth
    value is a bug in the caller), and floats (``3.0``), which Discrete refuses too.
    """
    if isinstance(action, bool | np.bool_):
        raise ConfigError(f"action must be an integer heading 0..{n - 1}, got the bool {action!r}")
    if isinstance(action, int):
        value = action
    elif isinstance(action, np.generic | np.ndarray) and (
        np.issubdtype(action.dtype, np.integer) and action.shape == ()
    ):
        value = int(action)
    else:
        raise ConfigError(
            f"action must be an integer heading 0..{n - 1}, got {action!r} "
            f"({type(action).__name__})"
        )
    if not 0 <= value < n:
        raise ConfigError(f"action must be a heading 0..{n - 1}, got {value}")
    return value


def plan_with_endpoints(
    plan: FloorPlan,
    start_m: object | None,
    source_m: object | None,
    *,
    what: str,
) -> FloorPlan:
    """``plan`` with its start and/or source moved, checked by FloorPlan (free, inside, linked)."""
    if start_m is None and source_m is None:
        return plan
    changes: dict[str, Any] = {}
    if start_m is not None:
        changes["start_m"] = start_m
    if source_m is not None:
        changes["source_m"] = source_m
    try:
        return dataclasses.replace(plan, **changes)
    except RfseekError as exc:
        raise type(exc)(f"{what} {', '.join(changes)}: {exc}") from None


def reset_plan(plan: FloorPlan, options: Mapping[str, Any] | None) -> FloorPlan:
    """The floor plan of one episode: ``plan`` with ``options`` ``start_m``/``source_m`` applied."""
    if not options:
        return plan
    if not isinstance(options, Mapping):
        raise ConfigError(f"reset options must be a dict, got {type(options).__name__}")
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise ConfigError(
            f"unknown reset option(s) {', '.join(map(repr, unknown))}; "
            f"valid: {', '.join(RESET_OPTIONS)} (each an (x, y) pair [m])"
        )
    return plan_with_endpoints(
        plan, options.get("start_m"), options.get("source_m"), what="reset option"
    )


def action_space() -> spaces.Discrete:
    """Eight headings a·45° counter-clockwise from east."""
    return spaces.Discrete(N_HEADINGS)


def box_bounds(spec: EpisodeSpec) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """Bounds of the box observation [P̄ dBm, last reward dB], shape (2,) each."""
    return box_bounds_for_power(spec.channel.p_tx_dbm)


def observation_space(observation: str, spec: EpisodeSpec) -> spaces.Space[Any]:
    """``Discrete(10)`` (Table 1 state, 0-based) or ``Box`` [P̄ dBm, last reward dB] float32."""
    check_choice("observation", observation, OBSERVATIONS)
    if observation == "discrete":
        return spaces.Discrete(N_STATES)
    low, high = box_bounds(spec)
    return spaces.Box(low=low, high=high, dtype=np.float32)


def check_render_mode(render_mode: str | None, modes: list[str]) -> str | None:
    """``render_mode`` if it is None or one of ``modes``, else ConfigError."""
    if render_mode is not None and render_mode not in modes:
        raise ConfigError(
            f"render_mode must be None or one of {', '.join(modes)}; got {render_mode!r}"
        )
    return render_mode


def fresh_root_seed() -> int:
    """A root seed from the operating system's entropy (for a reset without a seed)."""
    return int(np.random.SeedSequence().entropy) % (1 << 63)  # type: ignore[arg-type]
