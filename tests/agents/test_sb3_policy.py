"""The trained-policy navigator (``load_policy``) through the engine's API."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import pickle
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rfseek.engine import EpisodeSpec, run_batch
from rfseek.envs import RfSeekEnv
from rfseek.errors import ConfigError
from rfseek.experiments.config import validate_run
from rfseek.world import load_map

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

from rfseek.agents import sb3_policy
from rfseek.agents.base import PythonAgent
from rfseek.agents.sb3_policy import (
    META_ENTRY,
    PolicyWorldWarning,
    Sb3Policy,
    load_policy,
    world_differences,
)
from rfseek.cli.train import world_record
from rfseek.envs.sb3 import train_policy, validate_train

WORLD = {"map": {"name": "toy"}, "episode": {"t_max_s": 60.0}, "seed": 3}


@pytest.fixture(scope="module")
def policies(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A tiny PPO on the box observation and a tiny DQN on the Table 1 state (toy map)."""
    folder = tmp_path_factory.mktemp("policies")
    world = validate_run(WORLD)
    out = {}
    for algo, observation, steps in (("ppo", "box", 512), ("dqn", "discrete", 300)):
        path = folder / f"{algo}-toy.zip"
        train = validate_train(
            {"algo": algo, "timesteps": steps, "n_envs": 2, "observation": observation}
        )
        train_policy(world.build_spec(), train, path, seed=world.seed, world=world_record(world))
        out[algo] = path
    return out


def _toy_spec(agent: Any, **changes: Any) -> EpisodeSpec:
    return EpisodeSpec(plan=load_map("toy"), agent=agent, t_max_s=60.0, **changes)


def test_load_policy_is_a_frozen_picklable_python_agent(policies: dict[str, Path]) -> None:
    agent = load_policy(str(policies["ppo"]))
    assert isinstance(agent, PythonAgent) and isinstance(agent, Sb3Policy)
    assert (agent.algo, agent.observation, agent.label) == ("ppo", "box", "ppo-toy")
    assert Path(agent.path).is_absolute()
    with pytest.raises(dataclasses.FrozenInstanceError):
        agent.path = "other.zip"  # type: ignore[misc]
    assert pickle.loads(pickle.dumps(agent)) == agent  # worker processes get the record


@pytest.mark.parametrize("algo", ["ppo", "dqn"])
def test_sb3_navigator_flies_the_envs_episode_to_the_last_bit(
    policies: dict[str, Path], algo: str
) -> None:
    """The engine's episodes of a policy are the env's episodes under model.predict."""
    agent = load_policy(str(policies[algo]))
    result = run_batch(_toy_spec(agent), 4, 11, workers=1)
    model = sb3_policy._model(agent.path, agent.algo)
    env = RfSeekEnv("toy", t_max_s=60.0, observation=agent.observation)
    for k in range(4):
        obs, info = env.reset(seed=11) if k == 0 else env.reset()
        terminated = truncated = False
        steps = 0
        while not (terminated or truncated):
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(int(action))
            steps += 1
        assert result.time_s[k] == info["time_s"]
        assert bool(result.success[k]) is terminated
        assert result.epochs[k] == steps + 1  # the random first epoch counts


def test_sb3_navigator_discrete_headings_are_predict_per_state(
    policies: dict[str, Path],
) -> None:
    agent = load_policy(str(policies["dqn"]))
    model = sb3_policy._model(agent.path, agent.algo)
    table = sb3_policy._state_headings(agent.path, model)
    assert table == tuple(int(model.predict(s, deterministic=True)[0]) for s in range(10))


def test_sb3_navigator_loads_the_model_once_per_process(
    policies: dict[str, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    agent = load_policy(str(policies["dqn"]))
    sb3_policy._model(agent.path, agent.algo)  # loaded (and cached) here
    from stable_baselines3 import DQN

    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("loaded again")

    monkeypatch.setattr(DQN, "load", refuse)
    run_batch(_toy_spec(agent), 3, 0, workers=1)  # three navigators, no second load


def test_sb3_navigator_warns_once_in_another_world(policies: dict[str, Path]) -> None:
    agent = load_policy(str(policies["dqn"]))
    same = _toy_spec(agent)
    assert world_differences(agent, same.navigator_view) == []
    other = _toy_spec(agent, speed_mps=2.0)
    assert world_differences(agent, other.navigator_view) == ["speed [m/s] 1 → 2"]
    office = EpisodeSpec(plan=load_map("office-120x75"), agent=agent, t_max_s=60.0)
    diffs = world_differences(agent, office.navigator_view)
    assert any(d.startswith("map size [cells]") for d in diffs)
    assert any(d.startswith("start [m]") for d in diffs)
    sb3_policy._WARNED.clear()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run_batch(same, 2, 0, workers=1)
        assert caught == []
        run_batch(other, 3, 0, workers=1)
    messages = [str(w.message) for w in caught if issubclass(w.category, PolicyWorldWarning)]
    assert messages == [
        "policy dqn-toy flies a world it was not trained in (speed [m/s] 1 → 2): its results "
        "measure how it generalises"
    ]


def test_sb3_navigator_box_observation_uses_the_worlds_p_tx(policies: dict[str, Path]) -> None:
    agent = load_policy(str(policies["ppo"]))
    spec = _toy_spec(agent)
    nav = agent.navigator(spec.navigator_view, np.random.default_rng(0))
    from rfseek.agents.base import EpochResult

    result = EpochResult(
        time_s=1.0, x_m=1.0, y_m=1.0, heading_chosen=0, heading_flown=0, flown_m=1.0,
        redraws=0, rss_avg_dbm=-500.0, state=9, reward_db=3.5, samples_dbm=np.zeros(100),
        first=True,
    )  # fmt: skip
    nav.observe(result, np.random.default_rng(0))
    # P̄ clipped to P_tx − 200 dBm, as RfSeekEnv's box (P_tx = 0 dBm here).
    np.testing.assert_array_equal(nav._obs, np.array([-200.0, 3.5], dtype=np.float32))
    assert 0 <= nav.choose(np.random.default_rng(0)) < 8


def test_load_policy_refuses_what_is_not_an_rfseek_policy(
    policies: dict[str, Path], tmp_path: Path
) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        load_policy(str(tmp_path / "missing.zip"))
    text = tmp_path / "notes.zip"
    text.write_text("not a zip")
    with pytest.raises(ConfigError, match="not a policy file"):
        load_policy(str(text))
    bare = tmp_path / "bare.zip"
    with zipfile.ZipFile(policies["dqn"]) as src, zipfile.ZipFile(bare, "w") as dst:
        for name in src.namelist():
            if name != META_ENTRY:
                dst.writestr(name, src.read(name))
    with pytest.raises(ConfigError, match="not an rfseek policy"):
        load_policy(str(bare))
    meta = json.loads(zipfile.ZipFile(policies["dqn"]).read(META_ENTRY))
    for change, needle in (({"version": 99}, "format version 99"),
                           ({"algo": "a2c"}, "algo 'a2c'")):  # fmt: skip
        odd = tmp_path / f"odd-{needle.split()[0]}.zip"
        with zipfile.ZipFile(bare) as src, zipfile.ZipFile(odd, "w") as dst:
            for name in src.namelist():
                dst.writestr(name, src.read(name))
            dst.writestr(META_ENTRY, json.dumps({**meta, **change}))
        with pytest.raises(ConfigError, match=needle) as info:
            load_policy(str(odd))
        assert "\n" not in str(info.value)


def test_load_policy_without_sb3_names_the_extra(
    policies: dict[str, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    real = importlib.util.find_spec

    def without_sb3(name: str, *args: Any) -> Any:
        return None if name == "stable_baselines3" else real(name, *args)

    monkeypatch.setattr(importlib.util, "find_spec", without_sb3)
    with pytest.raises(ConfigError, match=r"rfseek\[sb3\]") as info:
        load_policy(str(policies["ppo"]))
    assert "stable_baselines3" in str(info.value) and "\n" not in str(info.value)


@pytest.mark.slow
def test_sb3_navigator_same_episodes_in_worker_processes(policies: dict[str, Path]) -> None:
    agent = load_policy(str(policies["ppo"]))
    one = run_batch(_toy_spec(agent), 6, 5, workers=1)
    two = run_batch(_toy_spec(agent), 6, 5, workers=2)  # processes: each loads the model
    np.testing.assert_array_equal(one.time_s, two.time_s)
    np.testing.assert_array_equal(one.success, two.success)
