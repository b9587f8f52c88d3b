"""The team search as a PettingZoo ``ParallelEnv``: one agent per UAV (docs/model.md §10).

``rfseek.envs.team.parallel_env(**kwargs)`` (PettingZoo's convention; needs the ``[team]``
extra) steps ``rfseek.engine.team.Mission``, the mission loop of the engine, so an epoch
here is an epoch of ``rfseek run --uavs K``: the same physics, the same draws.

## Agents

``uav_0`` … ``uav_{K-1}``, all alive until the mission ends (every source found, or T_max).

## Actions

Each agent: ``Discrete(8)``, a heading a·45° counter-clockwise from east (the obstacle rule
may fly another).

## Observation

Each agent: the single environment's box, ``Box`` [P̄ dBm, last reward dB] float32
(``RfSeek-v0`` with ``observation="box"``), of the reading its UAV follows: with per-source
readings the strongest source not yet found at its first epoch, until that one is found, then
the strongest of the rest (``agents.team.FollowedReading``, what independent copies see);
with summed readings the sum.

## Reward

Each agent: the difference of its last two readings of the source it follows [dB] (0 at the
reset and in the epoch it turns to another source).

## Episode end

``terminations`` are all True once every source is found, ``truncations`` all True at T_max;
then ``agents`` is empty. ``infos[agent]`` holds the UAV's position ``x_m``, ``y_m``, the
mission time ``time_s``, its readings ``rss_dbm`` ((R,): per source, or the sum), the
sources ``found`` and ``found_by`` so far, and ``is_success`` at the end.

## Arguments

The single environment's (``plan``, ``speed_mps``, ``window_s``, ``channel``,
``obstacle_rule``, ``stop_margin_m``, ``success``, ``success_radius_m``, ``t_max_s``), and
``uavs`` (2), ``sources`` (1), ``source_motion`` (``still``), ``source_path`` (a CSV file
for ``path``), ``readings`` (``per-source``), ``starts`` (``entry``, ``spread`` or a CSV
file ``x_m,y_m``), validated by the same declarations as the
command line (``params.TeamConfig``).

## Seeding

``reset(seed=s)`` starts mission 0 of root seed ``s`` (the missions of ``rfseek run --seed
s``), each later ``reset()`` the next mission; the random first epoch is flown by ``reset``.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from rfseek.agents.team import FollowedReading
from rfseek.engine.team import Mission, TeamSpec
from rfseek.errors import ConfigError
from rfseek.params import check_team
from rfseek.radio import Channel
from rfseek.world import FloorPlan

from . import config

try:
    from pettingzoo import ParallelEnv
except ImportError as exc:  # pragma: no cover - the [team] extra is missing
    raise ImportError("rfseek.envs.team needs PettingZoo: pip install 'rfseek[team]'") from exc

__all__ = ["TeamParallelEnv", "parallel_env"]


class TeamParallelEnv(ParallelEnv):
    """K UAVs searching M sources, one PettingZoo agent per UAV (see the module doc)."""

    metadata = {"name": "rfseek_team_v0", "render_modes": []}  # noqa: RUF012

    def __init__(
        self,
        plan: str | os.PathLike[str] | FloorPlan = "office-120x75",
        *,
        speed_mps: float = 1.0,
        window_s: float = 1.0,
        channel: Channel | None = None,
        obstacle_rule: str = "redraw",
        stop_margin_m: float = 0.05,
        success: str = "state",
        success_radius_m: float = 5.0,
        t_max_s: float = 3600.0,
        uavs: int = 2,
        sources: int = 1,
        source_motion: str = "still",
        source_path: str | os.PathLike[str] | None = None,
        readings: str = "per-source",
        starts: str | os.PathLike[str] = "entry",
        render_mode: str | None = None,
    ) -> None:
        spec = config.build_spec(
            plan, speed_mps=speed_mps, window_s=window_s, channel=channel,
            obstacle_rule=obstacle_rule, stop_margin_m=stop_margin_m, success=success,
            success_radius_m=success_radius_m, t_max_s=t_max_s, start_m=None, source_m=None,
        )  # fmt: skip
        team = check_team(
            uavs=uavs, sources=sources, source_motion=source_motion, readings=readings,
            source_path=None if source_path is None else str(source_path), starts=str(starts),
        )  # fmt: skip
        if render_mode is not None:
            raise ConfigError(f"render_mode must be None (no rendering yet), got {render_mode!r}")
        self.render_mode = None
        self.team = TeamSpec.from_config(spec, team)
        self.possible_agents = [f"uav_{k}" for k in range(team.uavs)]
        self.agents: list[str] = []
        self._low, self._high = config.box_bounds(spec)
        self._obs_space = spaces.Box(low=self._low, high=self._high, dtype=np.float32)
        self._act_space = spaces.Discrete(8)
        self._root_seed: int | None = None
        self._mission_index = 0
        self._mission: Mission | None = None
        self._follow = FollowedReading(self.team.view)
        self._mean = np.zeros(team.uavs)

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        """The box [P̄ dBm, last reward dB] of one UAV."""
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space[Any]:
        """Eight headings."""
        return self._act_space

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, npt.NDArray[np.float32]], dict[str, dict[str, Any]]]:
        """Start a mission and fly its random first epoch (``options`` are not used)."""
        if seed is not None:
            self._root_seed, self._mission_index = config.check_seed(seed), 0
        elif self._root_seed is None:
            self._root_seed, self._mission_index = config.fresh_root_seed(), 0
        else:
            self._mission_index += 1
        self._mission = Mission(self.team, self._root_seed, self._mission_index)
        self._follow = FollowedReading(self.team.view)
        self.agents = list(self.possible_agents)
        result = self._mission.fly(None)
        obs, _ = self._observe(result)
        infos = self._infos(result)
        if self._mission.ended:  # a source at a start: found in the first epoch
            self.agents = []
        return obs, infos

    def step(self, actions: dict[str, Any]) -> tuple[
        dict[str, npt.NDArray[np.float32]], dict[str, float], dict[str, bool],
        dict[str, bool], dict[str, dict[str, Any]],
    ]:  # fmt: skip
        """Every UAV flies its heading for one epoch."""
        if self._mission is None or not self.agents:
            raise ConfigError("the mission has ended (or never began): call reset() first")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ConfigError(f"step needs one action per agent; missing {', '.join(missing)}")
        headings = np.array([config.check_action(actions[a]) for a in self.agents])
        result = self._mission.fly(headings)
        obs, rewards = self._observe(result)
        done, cut = self._mission.done, self._mission.truncated
        terminations = {a: done for a in self.agents}
        truncations = {a: cut for a in self.agents}
        infos = self._infos(result)
        if done or cut:
            for info in infos.values():
                info["is_success"] = done
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def _observe(self, result: Any) -> tuple[dict[str, npt.NDArray[np.float32]], dict[str, float]]:
        obs, rewards = {}, {}
        for k, agent in enumerate(self.possible_agents):
            r = self._follow.reading(result, k)
            mean = float(result.rss_avg_dbm[k, r])
            reward = 0.0 if result.first else mean - float(self._mean[k])
            turned = self._follow.turn(result, k)
            if turned is not None:  # the next source: a fresh start of its reading
                mean, reward = float(result.rss_avg_dbm[k, turned]), 0.0
            self._mean[k] = mean
            obs[agent] = config.box_observation(mean, reward, self._low, self._high)
            rewards[agent] = float(reward)
        self._follow.done(result)
        return obs, rewards

    def _infos(self, result: Any) -> dict[str, dict[str, Any]]:
        return {
            agent: {
                "x_m": float(result.x_m[k]), "y_m": float(result.y_m[k]),
                "time_s": float(result.time_s), "rss_dbm": np.array(result.rss_avg_dbm[k]),
                "found": np.array(result.found), "found_by": np.array(result.found_by),
                "is_success": False,
            }
            for k, agent in enumerate(self.possible_agents)
        }  # fmt: skip

    def render(self) -> None:
        """No rendering yet (``rfseek fly --uavs K`` draws a mission)."""
        return None

    def close(self) -> None:
        """Nothing to release."""


def parallel_env(**kwargs: Any) -> TeamParallelEnv:
    """A team search environment (PettingZoo's ``parallel_env`` convention)."""
    return TeamParallelEnv(**kwargs)
