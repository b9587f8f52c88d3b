"""Stable-Baselines3 on RfSeek-v0: its env checker, seeded training, and learning on the toy map.

A trained policy is judged by the engine's censored statistics (``rfseek.engine.summarize``:
truncated episodes ranked last, never counted at T_max), on the same episodes as the floor.
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import pytest

from rfseek.agents import make_agent
from rfseek.engine import run_batch, summarize
from rfseek.envs import RfSeekEnv
from rfseek.errors import ConfigError
from rfseek.experiments.config import RunConfig, validate_run

sb3 = pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")

from rfseek.agents.sb3_policy import load_policy  # noqa: E402
from rfseek.cli.train import world_record  # noqa: E402
from rfseek.envs.sb3 import TrainConfig, train_policy, validate_train  # noqa: E402


def _train(world: RunConfig, train: TrainConfig, path: Path, seed: int | None = None) -> None:
    """``rfseek train``'s call: the world's spec, its seed and its record."""
    seed = world.seed if seed is None else seed
    train_policy(world.build_spec(), train, path, seed=seed, world=world_record(world))


@pytest.mark.parametrize("observation", ["discrete", "box"])
def test_sb3_env_checker_passes_without_warnings(observation: str) -> None:
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(RfSeekEnv("toy", observation=observation), warn=True)


def _parameters(path: Path, algo: str) -> dict[str, torch.Tensor]:
    cls = {"ppo": sb3.PPO, "dqn": sb3.DQN}[algo]
    return {k: v.clone() for k, v in cls.load(path, device="cpu").policy.state_dict().items()}


@pytest.mark.parametrize(("algo", "steps"), [("ppo", 512), ("dqn", 1200)])
def test_train_policy_same_seed_gives_the_same_policy(
    tmp_path: Path, algo: str, steps: int
) -> None:
    """On the CPU with one torch thread (train_policy's default), as issue 14 asks."""
    train = validate_train({"algo": algo, "timesteps": steps, "n_envs": 2})
    params = {}
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        world = validate_run({"map": {"name": "toy"}, "episode": {"t_max_s": 60.0}, "seed": seed})
        _train(world, train, tmp_path / f"{name}.zip")
        params[name] = _parameters(tmp_path / f"{name}.zip", algo)
    assert params["a"].keys() == params["c"].keys()
    assert all(torch.equal(params["a"][k], params["b"][k]) for k in params["a"])
    assert not all(torch.equal(params["a"][k], params["c"][k]) for k in params["a"])


def test_train_policy_refuses_in_one_line(tmp_path: Path) -> None:
    train = validate_train({"timesteps": 10})
    world = validate_run({"map": {"name": "toy"}})
    with pytest.raises(ConfigError, match=r"must end in \.zip"):
        _train(world, train, tmp_path / "policy.bin")
    with pytest.raises(ConfigError, match="--seed 4294967296"):
        _train(world, train, tmp_path / "p.zip", seed=2**32)
    with pytest.raises(ConfigError, match="--timesteps") as info:
        validate_train({"timesteps": 0}, names={"timesteps": "--timesteps"})
    assert "\n" not in str(info.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_sb3_dqn_beats_random_walk_on_toy_map(tmp_path: Path) -> None:
    world = validate_run({"map": {"name": "toy"}, "episode": {"t_max_s": 200.0}, "seed": 0})
    train = validate_train({"algo": "dqn", "timesteps": 20_000, "n_envs": 4})
    _train(world, train, tmp_path / "dqn.zip")
    spec = world.build_spec()
    learned = summarize(
        run_batch(dataclasses.replace(spec, agent=load_policy(str(tmp_path / "dqn.zip"))),
                  40, 10_000, workers=1)
    )  # fmt: skip
    floor = summarize(
        run_batch(dataclasses.replace(spec, agent=make_agent("random-walk")), 40, 10_000)
    )
    # Random walk: about 10 % success within 200 s, so its censored median is "> T_max"
    # (inf); DQN after 20 000 steps finds the source in nearly every episode.
    assert learned.success_rate >= floor.success_rate + 0.5
    assert floor.median_time_s == float("inf")
    assert learned.median_time_s < 0.5 * spec.t_max_s
