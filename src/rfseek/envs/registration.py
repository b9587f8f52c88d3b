"""Register ``RfSeek-v0`` with Gymnasium (done on ``import rfseek``; cheap: no env is built)."""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__all__ = ["ENV_ID", "register_envs"]

ENV_ID = "RfSeek-v0"


def register_envs() -> None:
    """Register the single and the vector entry point of ``RfSeek-v0`` (once)."""
    if ENV_ID in registry:
        return
    register(
        id=ENV_ID,
        entry_point="rfseek.envs.rfseek_env:RfSeekEnv",
        vector_entry_point="rfseek.envs.vector:RfSeekVectorEnv",
        # No max_episode_steps: the env truncates by flight time (t_max_s) itself.
        max_episode_steps=None,
        nondeterministic=False,
    )


register_envs()
