"""Gymnasium faces on the engine: ``RfSeek-v0`` and its native vector environment.

``import rfseek`` registers ``RfSeek-v0``; the environment classes load (with numba and the
compiled kernels) only when first used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .registration import ENV_ID, register_envs

if TYPE_CHECKING:
    from .rfseek_env import RfSeekEnv
    from .vector import RfSeekVectorEnv

__all__ = ["ENV_ID", "RfSeekEnv", "RfSeekVectorEnv", "register_envs"]


def __getattr__(name: str) -> Any:
    if name == "RfSeekEnv":
        from .rfseek_env import RfSeekEnv

        return RfSeekEnv
    if name == "RfSeekVectorEnv":
        from .vector import RfSeekVectorEnv

        return RfSeekVectorEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
