"""RfSeek-v0: the same world as the engine, Gymnasium's checker, episode end, options, render."""

from __future__ import annotations

import subprocess
import sys
import warnings
from typing import Any

import gymnasium as gym
import numba
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rfseek  # noqa: F401  (registers RfSeek-v0)
from rfseek.engine import LOG_COLUMNS, EpisodeSpec, episode_rng, epoch, run_one
from rfseek.envs import RfSeekEnv
from rfseek.errors import ConfigError, MapError
from rfseek.radio import Channel, Fading
from rfseek.world import builtin_map, point_free


@numba.njit(cache=True)
def _random_heading(rng: np.random.Generator) -> int:
    """The random walk's choice, drawn exactly as ``run_episode`` draws it."""
    return int(rng.integers(0, 8))


def _toy_env(**kwargs: Any) -> RfSeekEnv:
    return RfSeekEnv("toy", **kwargs)


def _run_env_as_random_walk(env: RfSeekEnv, seed: int) -> dict[str, np.ndarray]:
    """Fly one episode whose headings the random walk draws from the env's own generator."""
    _, info = env.reset(seed=seed)
    rows = [info]
    rewards = [0.0]
    terminated = truncated = False
    while not (terminated or truncated):
        action = _random_heading(env.np_random)
        _, reward, terminated, truncated, info = env.step(action)
        assert info["heading_chosen"] == action
        rows.append(info)
        rewards.append(float(reward))
    return {
        "x_m": np.array([r["x_m"] for r in rows]),
        "y_m": np.array([r["y_m"] for r in rows]),
        "time_s": np.array([r["time_s"] for r in rows]),
        "rss_avg_dbm": np.array([r["rss_dbm"] for r in rows]),
        "state": np.array([r["state"] + 1 for r in rows], dtype=float),
        "heading_chosen": np.array([r["heading_chosen"] for r in rows], dtype=float),
        "heading_flown": np.array([r["heading_flown"] for r in rows], dtype=float),
        "redraws": np.array([r["redraws"] for r in rows], dtype=float),
        "flown_m": np.array([r["flown_m"] for r in rows]),
        "reward_db": np.array(rewards),
        "samples_dbm": np.concatenate([r["samples_dbm"] for r in rows]),
        "terminated": np.array(terminated),
    }


@pytest.mark.parametrize(
    ("obstacle_rule", "success", "channel"),
    [
        ("redraw", "state", None),
        ("redraw", "radius", None),
        ("stop", "radius", None),
        ("redraw", "radius", Channel(fading=Fading(generator="iid"))),
        ("stop", "state", Channel(fading=Fading(domain="temporal"))),
    ],
)
def test_env_reproduces_engine_episode_bit_for_bit(
    obstacle_rule: str, success: str, channel: Channel | None
) -> None:
    # The engine's random walk draws its heading from the episode generator before each
    # epoch; the env's user here does the same draw on env.np_random (the env's episode
    # generator). So both consume one stream identically — fading field, first heading,
    # headings, obstacle re-draws, iid draws — and must agree to the last bit on every epoch,
    # including the step at which the episode ends.
    env = _toy_env(
        speed_mps=2.0, window_s=1.0, obstacle_rule=obstacle_rule, success=success,
        channel=channel, t_max_s=400.0,
    )  # fmt: skip
    for seed in (3, 11):
        got = _run_env_as_random_walk(env, seed)
        out, trace = run_one(env.episode_spec, seed)
        assert out[2] > 1, "pick a seed whose episode outlives its first epoch"
        assert len(got["x_m"]) == out[2]
        for name in (c for c in LOG_COLUMNS if c != "alpha"):  # the env reports all but α
            np.testing.assert_array_equal(got[name], trace.column(name), err_msg=name)
        np.testing.assert_array_equal(got["samples_dbm"], trace.samples_dbm)
        assert bool(got["terminated"]) == out[1]
        assert got["time_s"][-1] == out[0]
    assert trace.column("redraws").sum() > 0 or obstacle_rule == "stop"


def test_env_step_matches_direct_epoch_calls_for_scripted_headings() -> None:
    # A user's own headings (not drawn from the generator): replay them through the engine's
    # epoch kernel by hand, on the same generator stream, and compare every step.
    env = RfSeekEnv("toy", speed_mps=1.5, window_s=0.5, t_max_s=100.0)
    script = [0, 0, 2, 2, 4, 7, 1, 1, 6, 3, 5, 0, 2]
    _, info0 = env.reset(seed=42)
    got = [env.step(a) for a in script]

    spec = env.episode_spec
    p = spec.kernel_params()
    rng = episode_rng(42, 0)
    table = spec.channel.fading.draw(rng).table
    scratch = np.empty((4, table.shape[1]))
    samples = np.empty(spec.n_samples)
    first = int(_random_heading(rng))
    x, y, _, _, _, mean, _ = epoch(p, table, None, rng, scratch, p.start_x_m, p.start_y_m,
                                   0.0, first, samples)  # fmt: skip
    assert (x, y, mean) == (info0["x_m"], info0["y_m"], info0["rss_dbm"])
    t = spec.window_s
    for a, (_, reward, terminated, truncated, info) in zip(script, got, strict=True):
        x, y, flown_heading, _, redraws, mean_next, _ = epoch(
            p, table, None, rng, scratch, x, y, t, a, samples
        )
        t += spec.window_s
        assert (info["x_m"], info["y_m"]) == (x, y)
        assert (info["heading_flown"], info["redraws"]) == (flown_heading, redraws)
        assert info["rss_dbm"] == mean_next and reward == mean_next - mean
        np.testing.assert_array_equal(info["samples_dbm"], samples)
        assert info["time_s"] == pytest.approx(t)
        assert not truncated
        mean = mean_next
        if terminated:
            break


def test_env_passes_gymnasium_env_checker_without_warnings() -> None:
    for observation in ("discrete", "box"):
        env = gym.make("RfSeek-v0", plan="toy", observation=observation)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped)
        env.close()


def test_env_registered_under_both_ids() -> None:
    for env_id in ("RfSeek-v0", "rfseek:RfSeek-v0"):
        env = gym.make(env_id, plan="toy")
        assert isinstance(env.unwrapped, RfSeekEnv)
        assert env.spec is not None and env.spec.max_episode_steps is None
        env.close()


def test_env_import_of_rfseek_stays_cheap() -> None:
    # Registration happens on import; matplotlib and the env modules (numba kernels) load later.
    code = (
        "import sys, rfseek, gymnasium; "
        "assert 'RfSeek-v0' in gymnasium.registry; "
        "heavy = [m for m in ('matplotlib', 'rfseek.envs.rfseek_env', 'rfseek.envs.vector') "
        "if m in sys.modules]; "
        "assert not heavy, heavy"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_env_spaces_and_observation_types() -> None:
    env = _toy_env()
    assert env.action_space == gym.spaces.Discrete(8)
    assert env.observation_space == gym.spaces.Discrete(10)
    obs, info = env.reset(seed=0)
    assert isinstance(obs, int) and obs == info["state"]
    box = _toy_env(observation="box")
    assert isinstance(box.observation_space, gym.spaces.Box)
    assert box.observation_space.shape == (2,) and box.observation_space.dtype == np.float32
    first, info = box.reset(seed=0)
    assert isinstance(first, np.ndarray)
    assert first.dtype == np.float32 and first in box.observation_space
    assert first[0] == np.float32(info["rss_dbm"]) and first[1] == 0.0
    after, reward, *_ = box.step(2)
    assert isinstance(after, np.ndarray) and after[1] == np.float32(reward)
    assert np.all(np.isfinite(box.observation_space.low))
    assert np.all(np.isfinite(box.observation_space.high))


def test_env_box_observation_is_clipped_into_its_bounds() -> None:
    from rfseek.envs.config import box_observation

    env = _toy_env(observation="box")
    low, high = env.observation_space.low, env.observation_space.high  # type: ignore[attr-defined]
    obs = box_observation(np.array([-1e6, 1e6]), np.array([1e6, -1e6]), low, high)
    np.testing.assert_array_equal(obs, [[low[0], high[1]], [high[0], low[1]]])


def test_env_info_keys_and_units() -> None:
    env = _toy_env(speed_mps=2.0, window_s=0.5)
    _, info = env.reset(seed=5)
    keys = {
        "x_m", "y_m", "distance_m", "time_s", "rss_dbm", "state", "samples_dbm",
        "heading_chosen", "heading_flown", "redraws", "flown_m", "reached_source", "is_success",
    }  # fmt: skip
    assert set(info) == keys
    assert info["time_s"] == 0.5 and info["samples_dbm"].shape == (50,)
    assert info["rss_dbm"] == pytest.approx(info["samples_dbm"].mean(), abs=1e-9)
    _, _, _, _, info = env.step(0)
    sx, sy = env.episode_spec.plan.source_m
    assert info["distance_m"] == pytest.approx(np.hypot(info["x_m"] - sx, info["y_m"] - sy))
    assert info["time_s"] == 1.0 and 0.0 <= info["flown_m"] <= 1.0


def test_env_truncates_at_t_max_by_flight_time() -> None:
    env = _toy_env(window_s=0.5, t_max_s=3.0, success="radius", success_radius_m=0.01)
    env.reset(seed=1)
    flags = [env.step(0)[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]
    assert env.episode_spec.max_epochs - 1 == 5


def test_env_terminates_at_source_by_radius_rule() -> None:
    env = _toy_env(success="radius", success_radius_m=5.0, t_max_s=60.0)
    _, info = env.reset(seed=2, options={"start_m": (17.75, 1.75)})
    assert not info["reached_source"]
    for _ in range(12):
        _, _, terminated, truncated, info = env.step(2)  # north, toward the source
        if terminated:
            break
    assert terminated and not truncated
    assert info["reached_source"] and info["distance_m"] <= 5.0


def test_env_reset_seed_then_reset_gives_the_engine_episode_sequence() -> None:
    env = _toy_env()
    firsts = []
    _, info = env.reset(seed=7)
    firsts.append((info["x_m"], info["y_m"], info["rss_dbm"]))
    for _ in range(2):
        _, info = env.reset()
        firsts.append((info["x_m"], info["y_m"], info["rss_dbm"]))
    assert env.episode_index == 2 and env.root_seed == 7
    for k, first in enumerate(firsts):
        _, trace = run_one(env.episode_spec, 7, index=k)
        row = trace.log[0]
        names = ("x_m", "y_m", "rss_avg_dbm")
        assert first == tuple(row[LOG_COLUMNS.index(n)] for n in names)
    _, again = env.reset(seed=7)
    assert (again["x_m"], again["y_m"], again["rss_dbm"]) == firsts[0]


def test_env_reset_without_seed_differs_between_envs() -> None:
    a, b = _toy_env(), _toy_env()
    assert a.reset()[1]["rss_dbm"] != b.reset()[1]["rss_dbm"]


def test_env_reset_options_move_start_and_source_for_one_episode() -> None:
    env = _toy_env()
    _, info = env.reset(seed=0, options={"start_m": (10.25, 1.75), "source_m": (2.25, 10.25)})
    assert env.episode_spec.plan.source_m == (2.25, 10.25)
    assert np.hypot(info["x_m"] - 10.25, info["y_m"] - 1.75) <= 1.0 + 1e-12
    sx, sy = 2.25, 10.25
    assert info["distance_m"] == pytest.approx(np.hypot(info["x_m"] - sx, info["y_m"] - sy))
    env.reset()
    assert env.episode_spec.plan == builtin_map("toy")


@pytest.mark.parametrize(
    ("options", "error", "words"),
    [
        ({"start_m": (5.0, 5.0)}, MapError, "wall"),  # inside the block
        ({"source_m": (25.0, 5.0)}, MapError, "inside the map"),
        ({"start_m": "here"}, ConfigError, "pair"),
        ({"goal_m": (1.0, 1.0)}, ConfigError, "unknown reset option"),
    ],
)
def test_env_reset_options_are_validated(
    options: dict[str, Any], error: type[Exception], words: str
) -> None:
    env = _toy_env()
    with pytest.raises(error, match=words):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"observation": "image"}, "observation"),
        ({"render_mode": "human"}, "render_mode"),
        ({"window_s": 2.0, "t_max_s": 2.0}, "longer than one window"),
        ({"speed_mps": -1.0}, "speed_mps"),
        ({"obstacle_rule": "bounce"}, "obstacle_rule"),
        ({"start_m": (0.0, 0.0)}, "constructor start_m"),
    ],
)
def test_env_constructor_rejects_bad_arguments(kwargs: dict[str, Any], words: str) -> None:
    with pytest.raises(ValueError, match=words):
        _toy_env(**kwargs)


def test_env_accepts_a_floor_plan_and_rejects_other_plans() -> None:
    env = RfSeekEnv(builtin_map("toy"))
    assert env.episode_spec.plan.name == "toy"
    with pytest.raises(ConfigError, match="plan must be"):
        RfSeekEnv(3)  # type: ignore[arg-type]


def test_env_step_rejects_bad_actions_and_step_before_reset() -> None:
    env = _toy_env()
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)
    env.reset(seed=0)
    for bad in (8, -1, 1.5):
        with pytest.raises(ConfigError, match="heading"):
            env.step(bad)  # type: ignore[arg-type]


def test_env_never_leaves_free_space_under_random_headings() -> None:
    env = _toy_env(speed_mps=3.0, window_s=1.0, t_max_s=400.0, success="radius",
                   success_radius_m=0.01)  # fmt: skip
    walls, cell = env.episode_spec.plan.walls, env.episode_spec.plan.cell_m
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(300):
        _, _, terminated, truncated, info = env.step(int(rng.integers(0, 8)))
        assert point_free(walls, cell, info["x_m"], info["y_m"])
        if terminated or truncated:
            env.reset()


def test_env_render_rgb_array_shows_a_frame_of_fixed_size() -> None:
    env = gym.make("RfSeek-v0", plan="toy", render_mode="rgb_array", success="radius")
    env.reset(seed=0)
    first = env.render()
    for a in (0, 0, 2):
        env.step(a)
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.shape == first.shape  # type: ignore[union-attr]
    assert frame.std() > 0
    env.close()


def test_env_render_ansi_summarises_position_and_state() -> None:
    env = RfSeekEnv("toy", render_mode="ansi")
    env.reset(seed=0)
    env.step(0)
    text = env.render()
    assert isinstance(text, str)
    assert "position" in text and "state s =" in text and "dBm" in text
    for char in "#SUT":
        assert char in text


def test_env_render_without_mode_warns_and_returns_none() -> None:
    env = RfSeekEnv("toy")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_env_runs_office_preset_episode_steps() -> None:
    env = gym.make("RfSeek-v0")
    _, info = env.reset(seed=0)
    spec: EpisodeSpec = env.unwrapped.episode_spec  # type: ignore[attr-defined]
    assert spec.plan.name == "office-120x75" and info["samples_dbm"].shape == (100,)
    for _ in range(20):
        env.step(env.action_space.sample())
    env.close()
