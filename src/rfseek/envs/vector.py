"""The native vector environment of ``RfSeek-v0``: every sub-environment in one compiled loop."""

from __future__ import annotations

import itertools
import math
import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numba.typed import List as TypedList

from rfseek.engine.batch import episode_rng
from rfseek.engine.spec import EpisodeSpec
from rfseek.errors import ConfigError
from rfseek.radio import Channel
from rfseek.radio.site import Site
from rfseek.world import FloorPlan

from . import config
from .kernels import step_batch

__all__ = ["RfSeekVectorEnv"]

# (observations, rewards (n,), terminations (n,), truncations (n,), infos)
VecStep = tuple[
    Any, npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict[str, Any]
]

INFO_KEYS = (
    "x_m",
    "y_m",
    "distance_m",
    "time_s",
    "rss_dbm",
    "state",
    "samples_dbm",
    "heading_chosen",
    "heading_flown",
    "redraws",
    "flown_m",
    "reached_source",
    "is_success",
)


class RfSeekVectorEnv(VectorEnv[Any, npt.NDArray[np.int64], Any]):
    """``num_envs`` independent ``RfSeek-v0`` episodes stepped together by one compiled loop.

    Created by ``gymnasium.make_vec("RfSeek-v0", num_envs=n,
    vectorization_mode="vector_entry_point", **kwargs)`` with the single environment's
    keyword arguments (see ``RfSeekEnv``; ``render_mode`` must be None). Each step calls
    ``rfseek.envs.kernels.step_batch``, which runs the engine's ``epoch`` kernel for every
    sub-environment: no physics of its own, and no Python per sub-environment except at
    episode starts (drawing a fading field).

    Spaces: ``single_action_space`` ``Discrete(8)``, ``action_space`` ``MultiDiscrete([8] * n)``;
    observations as the single env's, batched (``MultiDiscrete([10] * n)`` int64 or a
    ``(n, 2)`` float32 box). Rewards float64 (n,), terminations and truncations bool (n,).

    Info: the single env's keys, each an array with a leading ``num_envs`` axis
    (``samples_dbm`` is (n, samples per window)), with Gymnasium's ``_key`` masks (all True:
    every sub-environment reports every key at every step).

    Autoreset: ``AutoresetMode.NEXT_STEP`` (Gymnasium's default, as ``SyncVectorEnv``): the
    step after a sub-environment terminates or truncates ignores its action and starts its
    next episode instead, returning the new episode's first observation and info with reward
    0 and neither flag set.

    Seeding, exactly as ``SyncVectorEnv`` over the single env: ``reset(seed=s)`` gives
    sub-environment i root seed ``s + i`` (a list gives one seed each), and its k-th episode
    since then is ``RfSeekEnv``'s episode k under root ``s + i`` (``episode_rng(s + i, k)``),
    autoresets included; so this and ``SyncVectorEnv`` give the same numbers to the last bit.
    ``reset`` takes ``options={"reset_mask": mask}`` (a bool (n,) array) to reset only some
    sub-environments; per-episode ``start_m``/``source_m`` options are not supported (give
    them to the constructor).

    ``workers`` (default 1): threads that step contiguous chunks of sub-environments in
    parallel (the compiled loop releases the GIL). Results do not depend on it: each
    sub-environment only ever touches its own generator, fading field and state.

    Actions: an integer array of shape (n,) with values 0–7 (bool and float arrays refused).

    Pickling and ``copy.deepcopy`` (``AsyncVectorEnv`` and training libraries pickle envs):
    the compiled state (numba typed lists of generators, the thread pool, the kernel's
    parameter record) is dropped by ``__getstate__`` and rebuilt by ``__setstate__`` from the
    plain state (the generators themselves, the fading tables, positions, clocks), so a copy
    steps on exactly as the original would, to the last bit.
    """

    # Gymnasium declares ``metadata`` a plain class attribute; a ClassVar would clash with it.
    metadata: dict[str, Any] = {  # noqa: RUF012
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        plan: str | os.PathLike[str] | FloorPlan = "office-120x75",
        *,
        speed_mps: float = 1.0,
        window_s: float = 1.0,
        channel: Channel | None = None,
        obstacle_rule: str = "redraw",
        stop_margin_m: float = 0.05,
        success: str = "state",
        success_radius_m: float = 5.0,
        t_max_s: float = 3600.0,
        observation: str = "discrete",
        start_m: tuple[float, float] | None = None,
        source_m: tuple[float, float] | None = None,
        render_mode: str | None = None,
        workers: int = 1,
    ) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int | np.integer) or workers < 1:
            raise ConfigError(f"workers must be a positive integer, got {workers!r}")
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
            raise ConfigError(f"num_envs must be a positive integer, got {num_envs!r}")
        if num_envs < 1:
            raise ConfigError(f"num_envs must be a positive integer, got {num_envs!r}")
        if render_mode is not None:
            raise ConfigError(
                "the native vector env does not render; use render_mode=None, or "
                "make_vec(..., vectorization_mode='sync') to render each sub-environment"
            )
        self.num_envs = int(num_envs)
        self.render_mode = None
        self._spec = config.build_spec(
            plan,
            speed_mps=speed_mps,
            window_s=window_s,
            channel=channel,
            obstacle_rule=obstacle_rule,
            stop_margin_m=stop_margin_m,
            success=success,
            success_radius_m=success_radius_m,
            t_max_s=t_max_s,
            start_m=start_m,
            source_m=source_m,
        )
        self.observation_kind = observation
        self.single_observation_space = config.observation_space(observation, self._spec)
        self.single_action_space = config.action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._box_low, self._box_high = config.box_bounds(self._spec)
        n = self.num_envs
        table0, site0 = self._spec.draw_channel(np.random.default_rng(0))
        self._n_waves = table0.shape[1]
        self._tables = np.zeros((n, *table0.shape))  # (n_envs, 4, M) fading fields
        # Each sub-environment's site (walls, shadowing), or None for a channel without one.
        self._site_refs: list[Site] | None = None if site0 is None else [site0] * n
        self._roots: list[int | None] = [None] * n  # root seed of each sub-environment
        self._episodes = [0] * n  # index of its current episode under that root
        self._rng_refs: list[np.random.Generator] = [np.random.default_rng(0)] * n
        # Contiguous chunks of sub-environments, one per worker thread, each with its own
        # typed list of generators and its own scratch: no two threads share anything.
        bounds = np.linspace(0, n, min(int(workers), n) + 1).round().astype(int)
        self._chunks = [(int(lo), int(hi)) for lo, hi in itertools.pairwise(bounds)]
        self._chunk_of = np.repeat(np.arange(len(self._chunks)), np.diff(bounds))
        self._build_compiled_state()
        # Per sub-environment state, (n_envs,) each.
        self._x = np.zeros(n)
        self._y = np.zeros(n)
        self._t = np.zeros(n)
        self._mean = np.zeros(n)
        self._state = np.zeros(n, dtype=np.int64)
        self._reward = np.zeros(n)  # last reward [dB], 0 after an episode start
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._started = False

    @property
    def episode_spec(self) -> EpisodeSpec:
        """The engine's spec every sub-environment runs."""
        return self._spec

    # Compiled or thread state: not picklable, rebuilt from the plain state on unpickling.
    _COMPILED = ("_params", "_chunk_rngs", "_chunk_sites", "_chunk_scratch", "_pool")

    def _build_compiled_state(self) -> None:
        self._params = self._spec.kernel_params()
        self._chunk_rngs = [TypedList(self._rng_refs[lo:hi]) for lo, hi in self._chunks]
        sites = self._site_refs
        self._chunk_sites = [
            None if sites is None else TypedList(sites[lo:hi]) for lo, hi in self._chunks
        ]
        self._chunk_scratch = [np.empty((4, self._n_waves)) for _ in self._chunks]
        self._pool = ThreadPoolExecutor(len(self._chunks)) if len(self._chunks) > 1 else None

    def __getstate__(self) -> dict[str, Any]:
        """The plain state (generators, tables, positions, clocks), without compiled parts."""
        return {k: v for k, v in self.__dict__.items() if k not in self._COMPILED}

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore the plain state and rebuild the typed lists, scratch, pool and params."""
        self.__dict__.update(state)
        self._build_compiled_state()

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[Any, dict[str, Any]]:
        """Start a new episode in every sub-environment (or those in ``options["reset_mask"]``)."""
        n = self.num_envs
        mask = np.ones(n, dtype=np.bool_)
        if options:
            extra = sorted(set(options) - {"reset_mask"})
            if extra:
                raise ConfigError(
                    f"the vector env takes only the reset option 'reset_mask', got "
                    f"{', '.join(map(repr, extra))}; give start_m/source_m to the constructor"
                )
            mask = np.asarray(options["reset_mask"])
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ConfigError(
                    f"reset_mask must be a bool array of shape ({n},) with a True value"
                )
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool | np.bool_):
            first = config.check_seed(seed)
            config.check_seed(first + n - 1, f"seed + num_envs - 1 (sub-environment {n - 1})")
            super().reset(seed=first)
            seeds = [first + i for i in range(n)]
        else:
            if isinstance(seed, bool | np.bool_ | str | bytes):
                raise ConfigError(f"seed must be an integer or a list of them, got {seed!r}")
            seeds = list(seed)
            if len(seeds) != n:
                raise ConfigError(f"reset got {len(seeds)} seeds for {n} sub-environments")
            seeds = [None if s is None else config.check_seed(s, f"seed[{i}]")
                     for i, s in enumerate(seeds)]  # fmt: skip
        if not self._started and not mask.all():
            raise ConfigError("the first reset must reset every sub-environment")
        for i in np.flatnonzero(mask):
            self._new_episode(int(i), seeds[i])
        self._started = True
        self._autoreset[mask] = False
        obs, _, _, _, info = self._run(np.zeros(n, dtype=np.int64), active=mask, restart=mask)
        return obs, info

    def step(self, actions: npt.ArrayLike) -> VecStep:
        """Step every sub-environment (NEXT_STEP autoreset: see the class doc)."""
        if not self._started:
            raise ResetNeeded("call reset() before step()")
        a = np.asarray(actions)
        if a.shape != (self.num_envs,) or not np.issubdtype(a.dtype, np.integer):
            raise ConfigError(
                f"actions must be an integer array of shape ({self.num_envs},) (not bool or "
                f"float), got {a.dtype} {a.shape}"
            )
        if a.min() < 0 or a.max() > 7:
            raise ConfigError(
                f"actions must be headings 0..7, got values {int(a.min())}..{int(a.max())}"
            )
        restart = self._autoreset.copy()
        for i in np.flatnonzero(restart):  # Python per sub-environment only at episode starts
            self._new_episode(int(i), None)
        active = np.ones(self.num_envs, dtype=np.bool_)
        obs, reward, terminated, truncated, info = self._run(a.astype(np.int64), active, restart)
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        """Stop the worker threads."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def _new_episode(self, i: int, seed: int | None) -> None:
        """Sub-environment i's next episode generator and fading field (as RfSeekEnv.reset)."""
        root = self._roots[i]
        if seed is not None:
            root, self._episodes[i] = int(seed), 0
        elif root is None:
            root, self._episodes[i] = config.fresh_root_seed(), 0
        else:
            self._episodes[i] += 1
        self._roots[i] = root
        rng = episode_rng(root, self._episodes[i])
        self._tables[i], site = self._spec.draw_channel(rng)
        self._rng_refs[i] = rng  # keeps the generator alive beside the typed list's handle
        c = int(self._chunk_of[i])
        self._chunk_rngs[c][i - self._chunks[c][0]] = rng
        if self._site_refs is not None and site is not None:
            self._site_refs[i] = site
            self._chunk_sites[c][i - self._chunks[c][0]] = site  # type: ignore[index]

    def _run(
        self,
        actions: npt.NDArray[np.int64],
        active: npt.NDArray[np.bool_],
        restart: npt.NDArray[np.bool_],
    ) -> VecStep:
        n = self.num_envs
        samples = np.zeros((n, self._spec.n_samples))
        chosen = np.zeros(n, dtype=np.int64)
        flown_heading = np.zeros(n, dtype=np.int64)
        flown = np.zeros(n)
        redraws = np.zeros(n, dtype=np.int64)
        reward = np.zeros(n)
        terminated = np.zeros(n, dtype=np.bool_)
        truncated = np.zeros(n, dtype=np.bool_)
        reached = np.zeros(n, dtype=np.bool_)

        def run_chunk(c: int) -> None:
            lo, hi = self._chunks[c]
            step_batch(
                self._params, self._tables[lo:hi], self._chunk_sites[c], self._chunk_rngs[c],
                self._chunk_scratch[c],
                actions[lo:hi], active[lo:hi], restart[lo:hi], self._x[lo:hi], self._y[lo:hi],
                self._t[lo:hi], self._mean[lo:hi], self._state[lo:hi], samples[lo:hi],
                chosen[lo:hi], flown_heading[lo:hi], flown[lo:hi], redraws[lo:hi],
                reward[lo:hi], terminated[lo:hi], truncated[lo:hi], reached[lo:hi],
            )  # fmt: skip

        if self._pool is None:
            run_chunk(0)
        else:  # the compiled loop releases the GIL: chunks run in parallel
            for _ in self._pool.map(run_chunk, range(len(self._chunks))):
                pass
        self._reward[active] = reward[active]
        sx, sy = self._spec.plan.source_m
        info: dict[str, Any] = {
            "x_m": self._x.copy(),
            "y_m": self._y.copy(),
            # math.hypot, as the single env: np.hypot may differ from it in the last bit
            "distance_m": np.array(
                [math.hypot(x - sx, y - sy) for x, y in zip(self._x, self._y, strict=True)]
            ),
            "time_s": self._t.copy(),
            "rss_dbm": self._mean.copy(),
            "state": self._state.copy(),
            "samples_dbm": samples,
            "heading_chosen": chosen,
            "heading_flown": flown_heading,
            "redraws": redraws,
            "flown_m": flown,
            "reached_source": reached,
            "is_success": terminated.copy(),  # the episode ended at the source (SB3's key)
        }
        for key in INFO_KEYS:
            info[f"_{key}"] = active.copy()
        if self.observation_kind == "discrete":
            obs: Any = self._state.copy()
        else:
            obs = config.box_observation(self._mean, self._reward, self._box_low, self._box_high)
        return obs, reward, terminated, truncated, info
