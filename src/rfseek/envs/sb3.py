"""Train a Stable-Baselines3 agent on ``RfSeek-v0`` and compare it with the random walk.

Needs the ``sb3`` extra (``stable-baselines3`` and ``torch``; install a CPU torch wheel first).
Example::

    python -m rfseek.envs.sb3 --plan toy --timesteps 20000

trains DQN on the toy map (Table 1 states, the paper's reward) and prints the mean flight
time and success rate of the greedy policy against the random walk on the same episodes.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

import numpy as np

from .rfseek_env import RfSeekEnv

__all__ = ["Evaluation", "evaluate", "greedy_policy", "main", "random_walk_policy", "train_dqn"]

EVAL_SEED = 10_000  # root seed of the evaluation episodes (training uses others)


@dataclass(frozen=True)
class Evaluation:
    """Outcomes of evaluation episodes (arrays of shape (n_episodes,))."""

    time_s: np.ndarray  # flight time at success, or T_max when truncated [s]
    success: np.ndarray  # bool: terminated at the source

    @property
    def mean_time_s(self) -> float:
        """Mean flight time, truncated episodes counted at T_max [s] (a lower bound)."""
        return float(self.time_s.mean())

    @property
    def success_rate(self) -> float:
        """Fraction of episodes that found the source."""
        return float(self.success.mean())


def random_walk_policy(seed: int = 0) -> Any:
    """A uniform heading each step, drawn from its own generator (the random-walk floor)."""
    rng = np.random.default_rng(seed)
    return lambda _obs: int(rng.integers(0, 8))


def evaluate(env: RfSeekEnv, policy: Any, n_episodes: int, seed: int = EVAL_SEED) -> Evaluation:
    """Fly episodes 0..n−1 of root ``seed`` with ``policy(obs) -> heading``."""
    times = np.empty(n_episodes)
    success = np.zeros(n_episodes, dtype=np.bool_)
    obs, info = env.reset(seed=seed)
    for k in range(n_episodes):
        if k:
            obs, info = env.reset()
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(policy(obs))
        times[k], success[k] = info["time_s"], terminated
    return Evaluation(time_s=times, success=success)


def train_dqn(env: RfSeekEnv, timesteps: int, seed: int = 0, **dqn_kwargs: Any) -> Any:
    """A DQN (Stable-Baselines3) trained on ``env`` for ``timesteps`` steps; returns the model."""
    from stable_baselines3 import DQN

    options: dict[str, Any] = {
        "learning_starts": 1000,
        "exploration_fraction": 0.3,
        "exploration_final_eps": 0.05,
        "target_update_interval": 500,
        "gamma": 0.95,
        "learning_rate": 1e-3,
        "policy_kwargs": {"net_arch": [64, 64]},
        "verbose": 0,
    }
    options.update(dqn_kwargs)
    env.reset(seed=seed)
    model = DQN("MlpPolicy", env, seed=seed, **options)
    model.learn(total_timesteps=timesteps)
    return model


def greedy_policy(model: Any) -> Any:
    """The trained model's greedy heading for an observation."""
    return lambda obs: int(model.predict(obs, deterministic=True)[0])


def main(argv: list[str] | None = None) -> None:
    """Train DQN and print it against the random walk."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", default="toy")
    parser.add_argument("--timesteps", type=int, default=20_000)
    parser.add_argument("--t-max-s", type=float, default=200.0)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(1)  # a tiny MLP: one thread is fastest
    env = RfSeekEnv(args.plan, t_max_s=args.t_max_s)
    model = train_dqn(env, args.timesteps, seed=args.seed)
    for name, policy in (("dqn", greedy_policy(model)), ("random-walk", random_walk_policy())):
        result = evaluate(env, policy, args.episodes)
        print(
            f"{name:12s} mean time {result.mean_time_s:7.1f} s  "
            f"success {100 * result.success_rate:5.1f} %"
        )


if __name__ == "__main__":
    main()
