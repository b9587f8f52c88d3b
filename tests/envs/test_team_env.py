"""The PettingZoo team environment (envs/team.py): PettingZoo's own tests, and the engine."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test, parallel_seed_test

from rfseek.engine import EpisodeSpec
from rfseek.engine.team import Mission, TeamSpec
from rfseek.envs.team import parallel_env
from rfseek.errors import ConfigError
from rfseek.world import builtin_map

KW = {"plan": "toy", "t_max_s": 120.0, "uavs": 3, "sources": 2}


def test_team_env_passes_pettingzoo_parallel_api_test() -> None:
    parallel_api_test(parallel_env(**KW), num_cycles=200)


def test_team_env_passes_pettingzoo_seed_test() -> None:
    parallel_seed_test(lambda: parallel_env(**KW), num_cycles=100)


def test_team_env_flies_the_engine_missions() -> None:
    env = parallel_env(**KW)
    obs, infos = env.reset(seed=3)
    spec = EpisodeSpec(plan=builtin_map("toy"), t_max_s=120.0)
    mission = Mission(TeamSpec(episode=spec, n_uavs=3, n_sources=2), 3, 0)
    first = mission.fly(None)
    np.testing.assert_array_equal([infos[a]["x_m"] for a in env.agents], first.x_m)
    rng = np.random.default_rng(0)
    while env.agents:
        headings = rng.integers(0, 8, size=3)
        obs, rewards, terms, truncs, infos = env.step(
            {a: int(h) for a, h in zip(env.agents, headings, strict=True)}
        )
        for agent, box in obs.items():
            assert box[1] == np.float32(rewards[agent])  # the box carries the agent's reward
        result = mission.fly(headings)
        np.testing.assert_array_equal([infos[f"uav_{k}"]["x_m"] for k in range(3)], result.x_m)
        np.testing.assert_array_equal(infos["uav_0"]["found"], result.found)
    assert mission.ended
    assert all(terms.values()) == mission.done and all(truncs.values()) == mission.truncated


def test_team_env_refuses_bad_arguments_in_one_line() -> None:
    with pytest.raises(ConfigError, match="--uavs") as info:
        parallel_env(plan="toy", uavs=0)
    assert "\n" not in str(info.value)
    env = parallel_env(**KW)
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="missing uav_2"):
        env.step({"uav_0": 1, "uav_1": 2})


def test_team_env_takes_the_start_rule_of_the_command_line() -> None:
    from rfseek.world.team import floor_starts

    env = parallel_env(plan="toy", t_max_s=60.0, uavs=3, starts="spread")
    env.reset(seed=0)
    assert env._mission is not None and env._mission.world.starts_m == env.team.starts
    assert env.team.starts == floor_starts(builtin_map("toy"), 3)
    assert env.team.start_rule == "spread"
    with pytest.raises(ConfigError, match=r"--starts nope\.csv: cannot read it") as info:
        parallel_env(plan="toy", uavs=2, starts="nope.csv")
    assert "\n" not in str(info.value)
