"""The native vector env: the same numbers as SyncVectorEnv, autoreset, seeding, shapes."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import rfseek  # noqa: F401  (registers RfSeek-v0)
from rfseek.engine import LOG_COLUMNS, run_one
from rfseek.envs import RfSeekVectorEnv
from rfseek.errors import ConfigError

# Short episodes on the toy map, so that truncations, terminations and autoresets all happen.
SHORT = {"plan": "toy", "speed_mps": 2.0, "t_max_s": 12.0, "success": "radius"}


def _native(n: int, **kwargs: Any) -> RfSeekVectorEnv:
    env = gym.make_vec("RfSeek-v0", num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    assert isinstance(env, RfSeekVectorEnv)
    return env


def _sync(n: int, **kwargs: Any) -> SyncVectorEnv:
    env = gym.make_vec("RfSeek-v0", num_envs=n, vectorization_mode="sync", **kwargs)
    assert isinstance(env, SyncVectorEnv)
    return env


def _assert_same(a: tuple[Any, ...], b: tuple[Any, ...]) -> None:
    *arrays_a, info_a = a
    *arrays_b, info_b = b
    for x, y in zip(arrays_a, arrays_b, strict=True):
        np.testing.assert_array_equal(x, y)
        assert np.asarray(x).dtype == np.asarray(y).dtype
    assert set(info_a) == set(info_b)
    for key in info_a:
        np.testing.assert_array_equal(info_a[key], info_b[key], err_msg=key)
        assert info_a[key].dtype == info_b[key].dtype, key


@pytest.mark.parametrize("observation", ["discrete", "box"])
def test_vector_matches_sync_vector_env_bit_for_bit(observation: str) -> None:
    # SyncVectorEnv over the single env seeds sub-env i with s + i and autoresets it on the
    # next step; the native env promises exactly that, so every number must agree, through
    # terminations, truncations and several autoresets.
    n = 5
    native, sync = (
        _native(n, observation=observation, **SHORT),
        _sync(n, observation=observation, **SHORT),
    )
    _assert_same(native.reset(seed=10), sync.reset(seed=10))
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(40):
        actions = rng.integers(0, 8, size=n)
        got, want = native.step(actions), sync.step(actions)
        _assert_same(got, want)
        ends += int(np.sum(got[2] | got[3]))
    assert ends >= n  # every sub-env ended at least once on average
    native.close()
    sync.close()


def test_vector_results_do_not_depend_on_worker_threads() -> None:
    n = 7
    one, three = _native(n, workers=1, **SHORT), _native(n, workers=3, **SHORT)
    _assert_same(one.reset(seed=4), three.reset(seed=4))
    rng = np.random.default_rng(2)
    for _ in range(30):
        actions = rng.integers(0, 8, size=n)
        _assert_same(one.step(actions), three.step(actions))
    one.close()
    three.close()
    three.close()  # closing twice is allowed


def test_vector_spaces_metadata_and_shapes() -> None:
    env = _native(3, plan="toy")
    assert env.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert env.single_action_space == gym.spaces.Discrete(8)
    assert env.action_space == gym.spaces.MultiDiscrete([8, 8, 8])
    assert env.single_observation_space == gym.spaces.Discrete(10)
    obs, info = env.reset(seed=0)
    assert obs.shape == (3,) and obs.dtype == np.int64 and obs in env.observation_space
    assert info["samples_dbm"].shape == (3, 100) and info["_samples_dbm"].all()
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs in env.observation_space
    assert reward.shape == terminated.shape == truncated.shape == (3,)
    assert reward.dtype == np.float64 and terminated.dtype == truncated.dtype == np.bool_
    box = _native(4, plan="toy", observation="box")
    obs, _ = box.reset(seed=0)
    assert obs.shape == (4, 2) and obs.dtype == np.float32 and obs in box.observation_space


def test_vector_sub_env_episodes_are_the_engine_episodes() -> None:
    # Sub-env i after reset(seed=s) runs episodes 0, 1, ... of root s + i; its first epochs
    # (the only part the actions cannot change) are the engine's.
    env = _native(3, **SHORT)
    _, info = env.reset(seed=20)
    firsts = [[(info["x_m"][i], info["rss_dbm"][i])] for i in range(3)]
    for _ in range(30):
        _, _, _, _, info = env.step(np.zeros(3, dtype=np.int64))
        for j in np.flatnonzero(info["time_s"] == env.episode_spec.window_s):
            firsts[j].append((info["x_m"][j], info["rss_dbm"][j]))
    for i, episodes in enumerate(firsts):
        assert len(episodes) >= 2
        for k, first in enumerate(episodes):
            _, trace = run_one(env.episode_spec, 20 + i, index=k)
            row = trace.log[0]
            assert first == (row[LOG_COLUMNS.index("x_m")], row[LOG_COLUMNS.index("rss_avg_dbm")])


def test_vector_autoreset_is_next_step() -> None:
    env = _native(2, plan="toy", window_s=1.0, t_max_s=3.0, success="radius",
                  success_radius_m=0.01)  # fmt: skip
    env.reset(seed=0)
    actions = np.array([0, 4])
    for _ in range(2):
        _, _, terminated, truncated, _ = env.step(actions)
    assert truncated.all() and not terminated.any()
    obs, reward, terminated, truncated, info = env.step(actions)
    assert (reward == 0.0).all() and not terminated.any() and not truncated.any()
    assert (info["time_s"] == 1.0).all()  # the new episode's random first epoch
    np.testing.assert_array_equal(obs, info["state"])


def test_vector_seeding_is_deterministic() -> None:
    env = _native(4, **SHORT)
    actions = np.random.default_rng(1).integers(0, 8, size=(15, 4))

    def run(seed: int | list[int | None]) -> list[np.ndarray]:
        out = [env.reset(seed=seed)[1]["rss_dbm"]]
        out += [env.step(a)[1] for a in actions]
        return out

    first, second = run(5), run(5)
    for x, y in zip(first, second, strict=True):
        np.testing.assert_array_equal(x, y)
    listed = run([5, 6, 7, 8])
    for x, y in zip(first, listed, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(run(6)[0], first[0])
    unseeded = [_native(2, plan="toy").reset()[1]["rss_dbm"] for _ in range(2)]
    assert not np.array_equal(unseeded[0], unseeded[1])


def test_vector_reset_mask_resets_only_some_sub_envs() -> None:
    env = _native(3, plan="toy")
    env.reset(seed=0)
    obs, _, _, _, before = env.step(np.array([0, 0, 0]))
    mask = np.array([False, True, False])
    obs2, info = env.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(info["_x_m"], mask)
    assert info["time_s"][1] == 1.0
    assert obs2[0] == obs[0] and obs2[2] == obs[2]
    _, _, _, _, after = env.step(np.array([0, 0, 0]))
    assert after["time_s"][0] == before["time_s"][0] + 1.0 and after["time_s"][1] == 2.0


@pytest.mark.parametrize(
    ("call", "words"),
    [
        (lambda e: e.step(np.array([0, 1])), "shape"),
        (lambda e: e.step(np.array([0, 1, 9])), "0..7"),
        (lambda e: e.step(np.array([0.0, 1.0, 2.0])), "integer"),
        (lambda e: e.reset(options={"start_m": (1.0, 1.0)}), "constructor"),
        (lambda e: e.reset(seed=[1, 2]), "seeds"),
    ],
)
def test_vector_rejects_bad_calls(call: Any, words: str) -> None:
    env = _native(3, plan="toy")
    env.reset(seed=0)
    with pytest.raises(ConfigError, match=words):
        call(env)


def test_vector_rejects_bad_construction() -> None:
    with pytest.raises(ConfigError, match="num_envs"):
        RfSeekVectorEnv(0, "toy")
    with pytest.raises(ConfigError, match="workers"):
        RfSeekVectorEnv(2, "toy", workers=0)
    with pytest.raises(ConfigError, match="render"):
        RfSeekVectorEnv(2, "toy", render_mode="rgb_array")
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        RfSeekVectorEnv(2, "toy").step(np.array([0, 0]))
