"""The episode specification: a frozen, validated record of one Monte Carlo cell."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import numpy.typing as npt

from rfseek.agents import TabularAgent
from rfseek.agents.base import PythonAgent
from rfseek.agents.view import OBSTACLE_RULES, NavigatorView, WallGrid
from rfseek.errors import ConfigError, check_choice, check_positive
from rfseek.params import check_episode
from rfseek.radio import Channel
from rfseek.radio.site import Site
from rfseek.world import FloorPlan, shortest_flight

from .kernel import SUCCESS_RADIUS, SUCCESS_STATE, EpisodeParams
from .site import SiteFields, build_site

SUCCESS_RULES = ("state", "radius")


@dataclass(frozen=True)
class EpisodeSpec:
    """One navigator flying one map at one speed and window (docs/model.md §3–§5).

    Args:
        plan: the floor plan (start and source included).
        agent: the navigator's parameters: a ``TabularAgent`` (runs inside the compiled
            episode loop) or a ``PythonAgent`` (runs in ``engine.pyloop`` on the same kernel).
        channel: the radio channel and how it is sampled.
        speed_mps: UAV speed v [m/s].
        window_s: averaging window T_S = one decision epoch [s].
        obstacle_rule: ``redraw`` (the paper: a blocked heading is re-drawn among the untried;
            all eight blocked → fly the first up to the wall) or ``stop`` (always fly the
            chosen heading, stopping short of the first wall).
        stop_margin_m: how far short of a wall the UAV stops [m].
        success: ``state`` (the paper: s = 1 after an epoch) or ``radius`` (a sample within
            ``success_radius_m`` of the source).
        success_radius_m: r_v [m]; also the radius of the oracle's goal disc.
        t_max_s: flight-time limit T_max; reaching it truncates the episode [s] (*assumed*).
    """

    plan: FloorPlan
    agent: TabularAgent | PythonAgent = field(default_factory=TabularAgent)
    channel: Channel = field(default_factory=Channel)
    speed_mps: float = 1.0
    window_s: float = 1.0
    obstacle_rule: str = "redraw"
    stop_margin_m: float = 0.05
    success: str = "state"
    success_radius_m: float = 5.0
    t_max_s: float = 3600.0

    def __post_init__(self) -> None:
        check_positive("speed_mps", self.speed_mps, "m/s")
        check_positive("window_s", self.window_s, "s")
        check_choice("obstacle_rule", self.obstacle_rule, OBSTACLE_RULES)
        check_positive("stop_margin_m", self.stop_margin_m, "m")
        check_choice("success", self.success, SUCCESS_RULES)
        check_positive("success_radius_m", self.success_radius_m, "m")
        check_positive("t_max_s", self.t_max_s, "s")
        if self.window_s > self.t_max_s:
            raise ConfigError(
                f"window_s ({self.window_s} s) is longer than t_max_s ({self.t_max_s} s): "
                "no decision could be made; shorten the window or raise t_max_s"
            )
        check_episode(  # the one schema's bounds (rfseek.params), as configs and the CLI
            speed_mps=self.speed_mps, window_s=self.window_s, obstacle_rule=self.obstacle_rule,
            stop_margin_m=self.stop_margin_m, success=self.success,
            success_radius_m=self.success_radius_m, t_max_s=self.t_max_s,
            sample_rate_hz=self.channel.sample_rate_hz,
            n_sinusoids=self.channel.fading.n_sinusoids,
        )  # fmt: skip
        if self.stop_margin_m >= 0.5 * self.plan.cell_m:
            raise ConfigError(
                f"stop_margin_m ({self.stop_margin_m} m) must be below half a cell "
                f"({0.5 * self.plan.cell_m} m)"
            )

    @property
    def compiled(self) -> bool:
        """True if the navigator runs inside the compiled episode loop."""
        return isinstance(self.agent, TabularAgent)

    @property
    def agent_label(self) -> str:
        """The navigator's short name."""
        return self.agent.label

    @property
    def q_rows(self) -> int:
        """Rows of the per-episode Q-table record (0 for navigators without one)."""
        return self.agent.n_states if isinstance(self.agent, TabularAgent) else 0

    @property
    def step_m(self) -> float:
        """Length of one full epoch's flight v·T_S [m]."""
        return self.speed_mps * self.window_s

    @property
    def n_samples(self) -> int:
        """RSS samples per window."""
        return self.channel.samples_per_window(self.window_s)

    @property
    def max_epochs(self) -> int:
        """Epochs until T_max."""
        return math.ceil(self.t_max_s / self.window_s - 1e-9)

    @cached_property
    def oracle_length_m(self) -> float:
        """Shortest feasible flight from the start to within r_v of the source [m]."""
        return float(shortest_flight(self.plan, goal_radius_m=self.success_radius_m).length_m)

    @cached_property
    def navigator_view(self) -> NavigatorView:
        """What a Python navigator may know of this episode: no source position, no oracle."""
        plan = self.plan
        return NavigatorView(
            grid=WallGrid(walls=plan.walls, cell_m=plan.cell_m),
            start_m=plan.start_m,
            channel=self.channel,
            speed_mps=self.speed_mps,
            window_s=self.window_s,
            n_samples=self.n_samples,
            obstacle_rule=self.obstacle_rule,
            stop_margin_m=self.stop_margin_m,
            t_max_s=self.t_max_s,
            success_radius_m=self.success_radius_m if self.success == "radius" else None,
        )

    @property
    def oracle_time_s(self) -> float:
        """The oracle's flight time at this speed: the lower bound on convergence time [s]."""
        return self.oracle_length_m / self.speed_mps

    @cached_property
    def site(self) -> SiteFields:
        """The site fields of this plan and channel (computed once, then cached)."""
        return build_site(self.plan, self.channel)

    def draw_channel(self, rng: np.random.Generator) -> tuple[npt.NDArray[np.float64], Site | None]:
        """One episode's channel draw from ``rng``: the fading table (4, M), then its site
        (the cell's fields and this episode's shadowing; None for a channel without one)."""
        table = self.site.fading.draw(rng).table
        return table, self.site.episode_site(rng)

    def kernel_params(self) -> EpisodeParams:
        """The record in the plain numbers and arrays the compiled kernel takes."""
        ch, fd = self.channel, self.channel.fading
        # Python navigators ignore the learner fields; they get the defaults.
        ag = self.agent if isinstance(self.agent, TabularAgent) else TabularAgent()
        return EpisodeParams(
            walls=np.ascontiguousarray(self.plan.walls, dtype=np.bool_),
            cell_m=float(self.plan.cell_m),
            start_x_m=float(self.plan.start_m[0]),
            start_y_m=float(self.plan.start_m[1]),
            source_x_m=float(self.plan.source_m[0]),
            source_y_m=float(self.plan.source_m[1]),
            pathloss_lines=self.site.lines,
            p_tx_dbm=float(ch.p_tx_dbm),
            generator=fd.generator_code,
            iid_sigma=self.site.fading.iid_sigma,
            temporal=fd.domain == "temporal",
            linear_average=ch.average == "linear",
            n_samples=int(self.n_samples),
            speed_mps=float(self.speed_mps),
            window_s=float(self.window_s),
            stop_rule=self.obstacle_rule == "stop",
            stop_margin_m=float(self.stop_margin_m),
            agent_kind=ag.kind_code,
            n_states=ag.n_states,
            epsilon=float(ag.epsilon),
            gamma=float(ag.gamma),
            alpha_by_state=ag.alpha_by_state,
            state_edges_dbm=ag.edges,
            success_rule=SUCCESS_STATE if self.success == "state" else SUCCESS_RADIUS,
            success_radius_m=float(self.success_radius_m),
            t_max_s=float(self.t_max_s),
        )
