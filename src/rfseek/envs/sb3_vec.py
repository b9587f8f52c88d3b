"""Stable-Baselines3's ``VecEnv`` over the native vector environment (needs the ``sb3`` extra).

SB3 does not take Gymnasium vector environments: it has its own ``VecEnv`` interface
(``reset() -> obs``, ``step_async``/``step_wait`` returning ``(obs, rewards, dones, infos)``,
one info dict per sub-environment) and resets a finished sub-environment *in the same step*,
putting its last observation in ``info["terminal_observation"]``. ``Sb3VecEnv`` gives that
interface to ``RfSeekVectorEnv``, whose one compiled call steps every sub-environment, so SB3
trains on the engine's own physics without a Python loop over episodes.

Same numbers as SB3's ``DummyVecEnv`` over ``RfSeekEnv`` (tested bit for bit on the same
seeds and actions): ``seed(s)`` then ``reset()`` gives sub-environment i root seed ``s + i``;
a finished sub-environment starts the next episode under its root, as ``RfSeekEnv.reset()``
without a seed does. Rewards are float32 and dones bool (``terminated or truncated``), as
``DummyVecEnv``'s; each info dict holds the single env's keys (``is_success`` among them) as
Python scalars, plus ``TimeLimit.truncated`` (truncated and not terminated) and, where the
episode ended, ``terminal_observation``. ``reset_infos`` holds each sub-environment's last
reset info.

The sub-environments are one compiled environment, not separate objects: ``get_attr`` answers
with the vector environment's attribute for every index, and ``set_attr``/``env_method``
are refused (build a new environment instead).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from rfseek.errors import ConfigError

from .vector import INFO_KEYS, RfSeekVectorEnv

__all__ = ["Sb3VecEnv"]


class Sb3VecEnv(VecEnv):
    """``num_envs`` ``RfSeek-v0`` episodes as one SB3 ``VecEnv`` (same-step autoreset).

    Takes the keyword arguments of ``RfSeekVectorEnv`` (the single env's, plus ``workers``;
    ``render_mode`` must be None). ``native`` is the vector environment underneath.
    """

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        self.native = RfSeekVectorEnv(num_envs, **kwargs)
        super().__init__(
            self.native.num_envs,
            self.native.single_observation_space,
            self.native.single_action_space,
        )
        self._actions: npt.NDArray[np.int64] | None = None

    def reset(self) -> VecEnvObs:
        """Start every sub-environment's next episode (with the seeds of ``seed``, if set)."""
        if any(self._options):
            raise ConfigError(
                "the SB3 vector env takes no reset options; give start_m/source_m to the "
                "constructor"
            )
        seeds = list(self._seeds)
        obs, info = self.native.reset(seed=None if all(s is None for s in seeds) else seeds)
        self.reset_infos = [self._one_info(info, i) for i in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: npt.NDArray[Any]) -> None:
        """Keep the actions (one heading 0–7 per sub-environment) for ``step_wait``."""
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        """Step every sub-environment; a finished one starts its next episode at once."""
        if self._actions is None:
            raise ConfigError("step_wait() without step_async(actions); call step(actions)")
        actions, self._actions = self._actions, None
        if actions.shape == (self.num_envs, 1):  # SB3 may hand discrete actions as a column
            actions = actions[:, 0]
        obs, reward, terminated, truncated, info = self.native.step(actions)
        dones = terminated | truncated
        infos = [self._one_info(info, i) for i in range(self.num_envs)]
        for i in range(self.num_envs):
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        if dones.any():
            obs = obs.copy()
            ended = [int(i) for i in np.flatnonzero(dones)]
            for i in ended:
                # As the single env returns it: an int state or a (2,) float32 box.
                last = obs[i]
                infos[i]["terminal_observation"] = last.item() if obs.ndim == 1 else last.copy()
            # The native env would restart them on the next step (NEXT_STEP); SB3 wants the
            # next episode's first observation now: reset just those sub-environments.
            new_obs, new_info = self.native.reset(options={"reset_mask": dones})
            for i in ended:
                obs[i] = new_obs[i]
                self.reset_infos[i] = self._one_info(new_info, i)
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        """Stop the vector env's worker threads."""
        self.native.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The vector env's attribute, once per index (its sub-environments share it)."""
        value = getattr(self.native, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Refused: the sub-environments are one compiled environment."""
        raise ConfigError(
            f"cannot set {attr_name!r} on sub-environments of the native vector env (they "
            "are one compiled environment); build a new env with the setting instead"
        )

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Refused: the sub-environments are not separate objects."""
        raise ConfigError(
            f"cannot call {method_name!r} on sub-environments of the native vector env (they "
            "are one compiled environment); use DummyVecEnv over RfSeekEnv for that"
        )

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """No sub-environment is wrapped (wrap this VecEnv with ``VecMonitor`` instead)."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """The native vector env does not render."""
        return [None for _ in range(self.num_envs)]

    @staticmethod
    def _one_info(info: dict[str, Any], i: int) -> dict[str, Any]:
        """Sub-environment i's info as the single env's dict (Python scalars, arrays copied)."""
        out: dict[str, Any] = {}
        for key in INFO_KEYS:
            value = info[key][i]
            out[key] = value.copy() if isinstance(value, np.ndarray) else value.item()
        return out
