"""Train a Stable-Baselines3 policy on ``RfSeek-v0`` and save it with its world (``sb3`` extra).

The library face of ``rfseek train``: ``TrainConfig`` (algorithm, steps, sub-environments,
observation: the one declaration of these parameters, which the command reads) and
``train_policy(spec, train, out, seed=..., world=...)``, which trains PPO or DQN on the native
vector env through ``Sb3VecEnv`` and writes an SB3 model file with rfseek's entry
(``rfseek.agents.sb3_policy``): the algorithm, observation, hyper-parameters, world and
versions it was trained with. Fly it with ``rfseek.agents.sb3_policy.load_policy`` like any
navigator; its statistics are the engine's (``rfseek.engine.summarize``: truncated episodes
censored, never counted at T_max).

Seeding: ``seed`` seeds SB3 (``set_random_seed``: Python, numpy and torch) and the
environments (sub-environment i has root seed ``seed + i``). Torch runs on the CPU with
``torch_threads`` threads (default 1) during training, so the same seed gives the same policy
on the same machine and library versions.
"""

from __future__ import annotations

import contextlib
import datetime
import os
import platform
import time
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError

from rfseek.agents.sb3_policy import check_sb3_installed, view_record, write_policy_meta
from rfseek.engine.spec import EpisodeSpec
from rfseek.errors import ConfigError
from rfseek.outputs import atomic_path
from rfseek.params import Record, bounded, describe_error

__all__ = [
    "HYPERPARAMETERS",
    "MAX_SB3_SEED",
    "MAX_TIMESTEPS",
    "TrainConfig",
    "TrainResult",
    "train_policy",
    "validate_train",
]

MAX_TIMESTEPS = 100_000_000  # epochs over all sub-environments (days on a laptop)
MAX_N_ENVS = 256
MAX_SB3_SEED = 2**32 - 1  # SB3 seeds numpy's legacy generator, which takes 32 bits

# The hyper-parameters of each algorithm (SB3's defaults where not listed): small MLPs for a
# 10-state or 2-number observation; γ = 0.95 weighs about 20 epochs ahead.
HYPERPARAMETERS: dict[str, dict[str, Any]] = {
    "ppo": {
        "learning_rate": 3e-4,
        "n_steps": 256,
        "batch_size": 256,
        "n_epochs": 4,
        "gamma": 0.95,
        "ent_coef": 0.01,
        "policy_kwargs": {"net_arch": [64, 64]},
    },
    "dqn": {
        "learning_rate": 1e-3,
        "buffer_size": 100_000,
        "learning_starts": 1000,
        "exploration_fraction": 0.3,
        "exploration_final_eps": 0.05,
        "target_update_interval": 500,
        "gamma": 0.95,
        "policy_kwargs": {"net_arch": [64, 64]},
    },
}


class TrainConfig(Record):
    """How a policy is trained (its world is an ``EpisodeSpec``, from a ``RunConfig``)."""

    algo: Literal["ppo", "dqn"] = Field("ppo", description="SB3 algorithm")
    timesteps: int = bounded(
        "training epochs over all sub-environments", "", 1, MAX_TIMESTEPS, lo_open=False,
        default=100_000,
    )  # fmt: skip
    n_envs: int = bounded(
        "sub-environments of the native vector env", "", 1, MAX_N_ENVS, lo_open=False, default=8
    )
    observation: Literal["discrete", "box"] = Field(
        "discrete", description="observation: discrete (Table 1 state) or box ([P̄, reward])"
    )


def validate_train(data: dict[str, Any], names: dict[str, str] | None = None) -> TrainConfig:
    """``data`` as a ``TrainConfig``; every problem in one line (options named by ``names``)."""
    try:
        return TrainConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(
            "; ".join(describe_error(e, TrainConfig, names or {}) for e in exc.errors())
        ) from None


class TrainResult(Record):
    """What ``train_policy`` wrote: the file, its steps and the wall time training took."""

    path: str
    timesteps: int
    wall_s: float  # training only, not loading or saving [s]
    episodes: int  # episodes finished during training
    success_rate: float | None  # over the last (up to 100) of them


@contextlib.contextmanager
def _torch_threads(n: int) -> Iterator[None]:
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def train_policy(
    spec: EpisodeSpec,
    train: TrainConfig,
    out: str | os.PathLike[str],
    *,
    seed: int,
    world: Mapping[str, Any],
    progress: Callable[[int, int, float | None], None] | None = None,
    torch_threads: int = 1,
) -> TrainResult:
    """Train ``train.algo`` in ``spec``'s world for ``train.timesteps`` epochs; write ``out``.

    ``spec`` gives the world (its agent is unused); ``world`` is the same world as the data of
    ``rfseek.experiments.config.RunConfig`` (``rfseek.cli.train.world_record``), stored in the
    file so the world can be rebuilt from it. ``out`` must end in ``.zip`` and is written
    atomically (``rfseek.outputs``; the caller checks overwriting). ``progress(steps_done,
    episodes_done, success_rate)`` is called after every vector step (success rate over the
    last 100 finished episodes, None before one).
    """
    check_sb3_installed("rfseek train")
    if Path(out).suffix != ".zip":
        raise ConfigError(f"--out {os.fspath(out)!r}: a policy file must end in .zip")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SB3_SEED:
        raise ConfigError(
            f"--seed {seed}: training seeds SB3, which takes 0 … {MAX_SB3_SEED} "
            "(numpy's legacy generator); pick a smaller seed"
        )
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecMonitor

    from .sb3_vec import Sb3VecEnv

    env = VecMonitor(
        Sb3VecEnv(
            train.n_envs,
            plan=spec.plan,
            speed_mps=spec.speed_mps,
            window_s=spec.window_s,
            channel=spec.channel,
            obstacle_rule=spec.obstacle_rule,
            stop_margin_m=spec.stop_margin_m,
            success=spec.success,
            success_radius_m=spec.success_radius_m,
            t_max_s=spec.t_max_s,
            observation=train.observation,
        )
    )
    hyper = HYPERPARAMETERS[train.algo]
    counts = {"episodes": 0}

    class Progress(BaseCallback):
        def _on_step(self) -> bool:
            counts["episodes"] += int(self.locals["dones"].sum())
            if progress is not None:
                progress(self.num_timesteps, counts["episodes"], _success_rate(self.model))
            return True

    with _torch_threads(torch_threads):
        cls = {"ppo": PPO, "dqn": DQN}[train.algo]
        model = cls("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **hyper)
        start = time.perf_counter()
        model.learn(total_timesteps=train.timesteps, callback=Progress())
        wall_s = time.perf_counter() - start
    env.close()
    rate = _success_rate(model)
    meta = {
        "algo": train.algo,
        "observation": train.observation,
        "timesteps": int(model.num_timesteps),
        "n_envs": train.n_envs,
        "seed": seed,
        "hyperparameters": hyper,
        "world": dict(world),
        "view": view_record(spec.navigator_view),
        "training": {
            "wall_s": round(wall_s, 3),
            "episodes": counts["episodes"],
            "success_rate_last_100": rate,
            "torch_threads": torch_threads,
            "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "versions": _versions(),
        },
    }
    with atomic_path(out) as tmp:
        model.save(tmp)
        write_policy_meta(tmp, meta)
    return TrainResult(
        path=os.fspath(out),
        timesteps=int(model.num_timesteps),
        wall_s=wall_s,
        episodes=counts["episodes"],
        success_rate=rate,
    )


def _success_rate(model: Any) -> float | None:
    """Share of successes over SB3's last (up to 100) finished episodes (``is_success``)."""
    buffer = getattr(model, "ep_success_buffer", None)
    if not buffer:
        return None
    return float(sum(bool(x) for x in buffer) / len(buffer))


def _versions() -> dict[str, str]:
    import stable_baselines3
    import torch

    from rfseek import __version__

    return {
        "rfseek": __version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "python": platform.python_version(),
    }
