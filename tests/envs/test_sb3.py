"""Stable-Baselines3 on RfSeek-v0: its env checker, and DQN learning beats the random walk."""

from __future__ import annotations

import warnings
from collections.abc import Iterator

import pytest

from rfseek.envs import RfSeekEnv

sb3 = pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")


@pytest.fixture
def one_torch_thread() -> Iterator[None]:
    """A tiny MLP trains fastest on one thread (and does not fight xdist for the cores)."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.mark.parametrize("observation", ["discrete", "box"])
def test_sb3_env_checker_passes_without_warnings(observation: str) -> None:
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(RfSeekEnv("toy", observation=observation), warn=True)


@pytest.mark.slow
@pytest.mark.usefixtures("one_torch_thread")
def test_sb3_dqn_beats_random_walk_on_toy_map() -> None:
    from rfseek.envs.sb3 import evaluate, greedy_policy, random_walk_policy, train_dqn

    env = RfSeekEnv("toy", t_max_s=200.0)
    model = train_dqn(env, timesteps=8000, seed=0)
    learned = evaluate(env, greedy_policy(model), n_episodes=20)
    floor = evaluate(env, random_walk_policy(), n_episodes=20)
    # Random walk: about 10 % success within 200 s, mean time ~ 198 s; DQN after 8000 steps
    # finds the source in nearly every episode, in ~40–55 s (seeds 0–3).
    assert learned.success_rate >= floor.success_rate + 0.5
    assert learned.mean_time_s < 0.5 * floor.mean_time_s
