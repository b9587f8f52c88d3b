"""``info["is_success"]`` (SB3's Monitor/EvalCallback key) in the single and the vector env.

No Stable-Baselines3 needed: the key is the env's own.
"""

from __future__ import annotations

import math

import numpy as np

from rfseek.envs import RfSeekEnv, RfSeekVectorEnv


def _toward_source(env: RfSeekEnv, info: dict[str, float]) -> int:
    """The heading (of eight) nearest the bearing to the source: a cheat that finds it."""
    sx, sy = env.episode_spec.plan.source_m
    bearing = math.atan2(sy - info["y_m"], sx - info["x_m"])
    return round(bearing / (math.pi / 4)) % 8


def test_env_is_success_is_terminated_and_false_after_reset() -> None:
    # Source 6 m down the open corridor from the start: flying at it terminates.
    near = RfSeekEnv("toy", source_m=(8.0, 1.75), t_max_s=200.0)
    # T_max of two windows: the one step after reset truncates (the source is 18 m away).
    short = RfSeekEnv("toy", t_max_s=2.0)
    seen = {"terminated": 0, "truncated": 0}
    for env in (near, short):
        for k in range(3):
            _, info = env.reset(seed=5) if k == 0 else env.reset()
            assert info["is_success"] is False
            terminated = truncated = False
            while not (terminated or truncated):
                _, _, terminated, truncated, info = env.step(_toward_source(env, info))
                assert info["is_success"] is terminated
            seen["terminated" if terminated else "truncated"] += 1
    assert seen == {"terminated": 3, "truncated": 3}


def test_vector_env_is_success_is_terminations_with_its_mask() -> None:
    env = RfSeekVectorEnv(4, "toy", source_m=(8.0, 1.75), t_max_s=40.0)
    _, info = env.reset(seed=3)
    assert info["is_success"].dtype == np.bool_ and not info["is_success"].any()
    assert info["_is_success"].all()
    rng = np.random.default_rng(2)
    successes = 0
    for _ in range(400):
        _, _, terminated, _, info = env.step(rng.integers(0, 8, 4))
        np.testing.assert_array_equal(info["is_success"], terminated)
        successes += int(terminated.sum())
    assert successes > 0
