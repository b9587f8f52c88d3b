"""``Sb3VecEnv``: SB3's VecEnv over the native vector env, against SB3's own DummyVecEnv."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from rfseek.envs import RfSeekEnv
from rfseek.errors import ConfigError

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

from rfseek.envs.sb3_vec import Sb3VecEnv

# Short episodes (T_max 30 s, the source 6 m down the toy map's corridor from the start): a
# random walk both finds it and times out within 300 steps.
KW: dict[str, Any] = {"plan": "toy", "source_m": (8.0, 1.75), "t_max_s": 30.0}


def _pair(n: int, **kw: Any) -> tuple[Sb3VecEnv, DummyVecEnv]:
    args = {**KW, **kw}
    return Sb3VecEnv(n, **args), DummyVecEnv([lambda: RfSeekEnv(**args) for _ in range(n)])


def _same_info(a: dict[str, Any], b: dict[str, Any]) -> None:
    assert set(a) == set(b)
    for key in a:
        assert type(a[key]) is type(b[key]), key
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("observation", ["discrete", "box"])
def test_sb3_vec_matches_dummy_vec_env_bit_for_bit(observation: str) -> None:
    ours, theirs = _pair(3, observation=observation)
    ours.seed(7)
    theirs.seed(7)
    obs_a, obs_b = ours.reset(), theirs.reset()
    np.testing.assert_array_equal(obs_a, obs_b)
    assert obs_a.dtype == obs_b.dtype and obs_a.shape == obs_b.shape
    for a, b in zip(ours.reset_infos, theirs.reset_infos, strict=True):
        _same_info(a, b)
    rng = np.random.default_rng(0)
    ended = truncated = 0
    for _ in range(300):
        actions = rng.integers(0, 8, 3)
        obs_a, rew_a, done_a, info_a = ours.step(actions)
        obs_b, rew_b, done_b, info_b = theirs.step(actions)
        np.testing.assert_array_equal(obs_a, obs_b)
        np.testing.assert_array_equal(rew_a, rew_b)
        assert rew_a.dtype == rew_b.dtype == np.float32
        np.testing.assert_array_equal(done_a, done_b)
        for a, b in zip(info_a, info_b, strict=True):
            _same_info(a, b)  # terminal_observation and TimeLimit.truncated included
        for a, b in zip(ours.reset_infos, theirs.reset_infos, strict=True):
            _same_info(a, b)
        ended += int(done_a.sum())
        truncated += sum(info["TimeLimit.truncated"] for info in info_a)
    # Both endings occurred: the same-step autoreset was compared after each.
    assert ended > truncated > 0


def test_sb3_vec_autoreset_same_step_with_terminal_observation() -> None:
    env = Sb3VecEnv(2, **KW)
    env.seed(1)
    env.reset()
    rng = np.random.default_rng(3)
    for _ in range(200):
        obs, _, dones, infos = env.step(rng.integers(0, 8, 2))
        for i in np.flatnonzero(dones):
            info = infos[i]
            assert "terminal_observation" in info
            assert info["TimeLimit.truncated"] is (not info["is_success"])
            # The returned observation is the next episode's first one (its reset info).
            assert obs[i] == env.reset_infos[i]["state"]
            assert env.reset_infos[i]["time_s"] == 1.0
            return
        assert all("terminal_observation" not in info for info in infos)
    pytest.fail("no episode ended in 200 steps")


def test_sb3_vec_seed_gives_sub_env_i_root_seed_plus_i() -> None:
    env = Sb3VecEnv(2, **KW)
    assert env.seed(40) == [40, 41]
    first = env.reset()
    single = RfSeekEnv(**KW)
    for i in range(2):
        obs, _ = single.reset(seed=40 + i)
        assert first[i] == obs
    assert env.native._roots == [40, 41]
    env.reset()  # seeds are used once: the next reset starts the next episodes
    assert env.native._roots == [40, 41] and env.native._episodes == [1, 1]


def test_sb3_vec_refuses_options_and_per_env_attributes() -> None:
    env = Sb3VecEnv(2, **KW)
    assert env.get_attr("render_mode") == [None, None]
    assert env.env_is_wrapped(VecMonitor) == [False, False]
    with pytest.raises(ConfigError, match="one compiled environment"):
        env.set_attr("t_max_s", 10.0)
    with pytest.raises(ConfigError, match="one compiled environment"):
        env.env_method("render")
    env.set_options({"start_m": (2.0, 2.0)})
    with pytest.raises(ConfigError, match="no reset options"):
        env.reset()


def test_sb3_vec_monitor_counts_episodes_and_is_success() -> None:
    env = VecMonitor(Sb3VecEnv(2, **KW))
    env.seed(0)
    env.reset()
    rng = np.random.default_rng(4)
    episodes = []
    for _ in range(200):
        infos = env.step(rng.integers(0, 8, 2))[3]
        episodes += [info for info in infos if "episode" in info]
    assert {info["is_success"] for info in episodes} == {True, False}
    for info in episodes:
        assert 1 <= info["episode"]["l"] <= 29  # at most ceil(30 / 1) − 1 steps
        assert info["is_success"] is not info["TimeLimit.truncated"]
        if not info["is_success"]:
            assert info["episode"]["l"] == 29  # truncated: ran the whole flight time
