"""``RfSeek-v0``: fly a UAV through a floor plan toward a Rayleigh-fading radio source."""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from rfseek.engine.batch import episode_rng
from rfseek.engine.kernel import Epoch, FirstEpoch
from rfseek.engine.kernel import first_step as first_epoch
from rfseek.engine.kernel import step as env_epoch
from rfseek.engine.spec import EpisodeSpec
from rfseek.radio import Channel
from rfseek.radio.site import Site
from rfseek.world import FloorPlan

from . import config

__all__ = ["RfSeekEnv"]

ObsType = int | npt.NDArray[np.float32]


class RfSeekEnv(gym.Env[ObsType, np.int64]):
    """
    ## Description

    A UAV flies at a fixed speed and height through an indoor floor plan toward a radio
    source it cannot see, guided only by the received signal strength (RSS), as in Ciftler,
    Tuncer and Guvenc, *Indoor UAV Navigation to a Rayleigh Fading Source Using Q-Learning*.
    The RSS is P_tx − PL(d) + 10·log10|h|²: 3GPP TR 36.814 path loss and a Rayleigh fading
    field h (a sum of sinusoids over the floor, drawn anew each episode), sampled (at 100 Hz by
    default) and averaged over each decision window T_S. See ``docs/model.md`` for every assumption.

    One step is one decision epoch of the paper: the UAV flies v·T_S along the chosen
    heading (walls permitting, see *Arguments*), sampling the RSS, and reports the window
    average P̄. The physics is the engine's compiled ``rfseek.engine.kernel.epoch``, the
    very function the Monte Carlo engine runs: the environment holds none of its own.

    ## Action Space

    ``Discrete(8)``: heading a·45° counter-clockwise from east.

    | Num | Heading      | Num | Heading      |
    |-----|--------------|-----|--------------|
    | 0   | east (0°)    | 4   | west (180°)  |
    | 1   | north-east   | 5   | south-west   |
    | 2   | north (90°)  | 6   | south (270°) |
    | 3   | north-west   | 7   | south-east   |

    Under the paper's ``redraw`` obstacle rule a heading whose whole segment would touch a
    wall is replaced by a random untried one (``info["heading_flown"]`` says which was flown).

    ## Observation Space

    - ``observation="discrete"`` (default): ``Discrete(10)``, the paper's Table 1 state of
      the window average, 0-based: 0 if P̄ > −40 dBm, 9 if P̄ < −120 dBm, 10 dB bins in
      between (a value on a bin edge goes to the better, lower state).
    - ``observation="box"``: ``Box(2,)`` float32, [P̄ [dBm], last reward [dB]]. P̄ is clipped
      to [P_tx − 200, P_tx + 30] dBm and the reward to ±230 dB (far outside anything the
      channel produces; the info dict carries the unclipped values). The reward entry is 0
      after a reset.

    ## Rewards

    The difference of the last two window averages, r = P̄_k − P̄_(k−1) [dB] (the paper's
    reward): positive when the signal got stronger. Not clipped.

    ## Starting State

    The UAV starts at the floor plan's start (or ``options["start_m"]``). A new fading field
    is drawn, then ``reset`` flies the paper's random first epoch (a uniform heading through
    the obstacle rule) to get the first P̄ and state: that is the first observation, and its
    window counts toward the flight time.

    ## Episode End

    - Termination (the source is found), by ``success``: ``state`` (the paper's rule,
      s = 1, i.e. observation 0, after an epoch) or ``radius`` (a sample within
      ``success_radius_m`` of the source).
    - Truncation: the flight time, reset epoch included, reaches ``t_max_s``. The
      environment truncates by flight time itself and is registered without
      ``max_episode_steps``; an episode has at most ``ceil(t_max_s / window_s) − 1`` steps
      (``EpisodeSpec.max_epochs − 1``). ``gym.make(..., max_episode_steps=k)`` may add a
      shorter step limit on top.
    - If the random first epoch already meets the success rule (a start within one step of
      the source), ``reset``'s info has ``reached_source=True``; the episode goes on.
    - After a step returns ``terminated`` or ``truncated``, ``step`` raises
      ``gymnasium.error.ResetNeeded`` until ``reset``: Gymnasium's ``Env.step`` documents
      that once either flag is set "the user needs to call reset", and its ``OrderEnforcing``
      wrapper raises the same ``ResetNeeded`` for a step before the first reset; flying on
      (and rewarding) past the end would make a learner bootstrap across episodes.

    Actions: an ``int``, a numpy integer scalar or a 0-d integer array in 0–7 (what
    ``Discrete(8).contains`` accepts), but not ``bool``/``np.bool_`` or a float
    (``ConfigError``): see ``rfseek.envs.config.check_action``.

    ## Info

    After ``reset`` and every ``step``: ``x_m``, ``y_m`` (position [m]), ``distance_m`` (true
    distance to the source [m]), ``time_s`` (flight time [s]), ``rss_dbm`` (P̄, unclipped
    [dBm]), ``state`` (0-based Table 1 state), ``samples_dbm`` ((n,) float64, the epoch's RSS
    samples [dBm]), ``heading_chosen``, ``heading_flown``, ``redraws`` (blocked headings
    re-drawn), ``flown_m`` [m], ``reached_source`` (the epoch met the success rule),
    ``is_success`` (the episode ended at the source: ``terminated``; False after ``reset``
    and on a truncation), the key SB3's ``Monitor`` and ``EvalCallback`` read at an episode's
    end.

    ## Arguments

    ```python
    import gymnasium as gym
    import rfseek  # registers RfSeek-v0

    env = gym.make("RfSeek-v0", plan="toy", speed_mps=1.0, window_s=1.0)
    ```

    - ``plan``: a built-in map name (``office-120x75`` (default), ``atrium-80x60``, ``toy``),
      a path to a text grid, or a ``FloorPlan``.
    - ``speed_mps`` (1.0), ``window_s`` (1.0): UAV speed [m/s] and averaging window T_S [s].
    - ``channel``: an ``rfseek.radio.Channel`` (default: the paper preset).
    - ``obstacle_rule``: ``redraw`` (the paper) or ``stop`` (fly the chosen heading up to
      ``stop_margin_m`` (0.05 m) short of the first wall).
    - ``success``: ``state`` (default) or ``radius``; ``success_radius_m`` (5.0) [m].
    - ``t_max_s`` (3600.0): flight-time limit [s]; must exceed one window.
    - ``observation``: ``discrete`` (default) or ``box``.
    - ``start_m``, ``source_m``: (x, y) [m] replacing the plan's (free, inside, connected).
    - ``render_mode``: ``None``, ``rgb_array`` (map and RSS trace) or ``ansi`` (text).

    ``reset(options=...)`` takes ``start_m`` and/or ``source_m`` for that episode only.

    ## Seeding

    ``reset(seed=s)`` starts episode 0 of root seed ``s``; each later ``reset()`` without a
    seed starts the next episode. Episode k draws everything (fading field first, then the
    first heading, obstacle re-draws and any iid fading) from ``episode_rng(s, k)``, the
    generator of episode k of ``rfseek.engine.run_batch(spec, ..., seed=s)``, in the engine's
    order; ``env.np_random`` is that generator. The engine's agents also draw their headings
    from it: a user who draws headings from ``env.np_random`` as an engine agent does (e.g.
    the random walk's ``rng.integers(0, 8)`` in compiled code) gets that engine episode to
    the last bit.

    ## Version History

    - v0: initial version (paper preset, Table 1 states, window-average difference reward).
    """

    # Gymnasium declares ``metadata`` a plain class attribute; a ClassVar would clash with it.
    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "ansi"], "render_fps": 4}  # noqa: RUF012

    def __init__(
        self,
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
    ) -> None:
        self._base_spec = config.build_spec(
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
        self.observation_space = config.observation_space(observation, self._base_spec)
        self.action_space = config.action_space()
        self.render_mode = config.check_render_mode(render_mode, self.metadata["render_modes"])
        self._box_low, self._box_high = config.box_bounds(self._base_spec)
        self._base_params = self._base_spec.kernel_params()
        self._episode_spec = self._base_spec
        self._params = self._base_params
        self._root_seed: int | None = None
        self._episode = 0
        self._table = np.zeros((4, 0))
        self._site: Site | None = None
        self._scratch = np.zeros((4, 0))
        self._samples = np.zeros(self._base_spec.n_samples)
        self._started = False
        self._ended: str | None = None  # "terminated" or "truncated" once the episode is over
        self._x = self._y = self._t = self._mean = self._reward = 0.0
        self._state = 0
        self._path: list[tuple[float, float]] = []
        self._epoch_t: list[float] = []
        self._epoch_rss: list[float] = []
        self._sample_chunks: list[npt.NDArray[np.float64]] = []

    @property
    def episode_spec(self) -> EpisodeSpec:
        """The engine's spec of the current episode (its plan has any reset options applied)."""
        return self._episode_spec

    @property
    def episode_index(self) -> int:
        """Index k of the current episode under its root seed (0 after ``reset(seed=...)``)."""
        return self._episode

    @property
    def root_seed(self) -> int | None:
        """The root seed of the current run of episodes (None before the first reset)."""
        return self._root_seed

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        """Draw a new fading field and fly the random first epoch (see the class doc)."""
        plan = config.reset_plan(self._base_spec.plan, options)  # refuse bad options first
        if seed is not None:
            seed = config.check_seed(seed)
        super().reset(seed=seed)
        if seed is not None:
            self._root_seed, self._episode = int(seed), 0
        elif self._root_seed is None:
            self._root_seed, self._episode = config.fresh_root_seed(), 0
        else:
            self._episode += 1
        if plan is self._base_spec.plan:
            self._episode_spec, self._params = self._base_spec, self._base_params
        else:
            self._episode_spec = dataclasses.replace(self._base_spec, plan=plan)
            self._params = self._episode_spec.kernel_params()
        rng = episode_rng(self._root_seed, self._episode)
        self._np_random = rng
        self._table, self._site = self._episode_spec.draw_channel(rng)
        self._scratch = np.empty((4, self._table.shape[1]))
        samples = np.empty(self._episode_spec.n_samples)
        e = FirstEpoch._make(
            first_epoch(self._params, self._table, self._site, rng, self._scratch, samples)
        )
        self._started = True
        self._ended = None
        self._x, self._y, self._t, self._mean = e.x_m, e.y_m, e.time_s, e.rss_avg_dbm
        self._state, self._reward = e.state, 0.0
        self._path = [self._episode_spec.plan.start_m, (e.x_m, e.y_m)]
        self._epoch_t, self._epoch_rss = [e.time_s], [e.rss_avg_dbm]
        self._sample_chunks = [samples] if self.render_mode == "rgb_array" else []
        self._samples = samples
        info = self._info(
            e.heading_chosen, e.heading_flown, e.flown_m, e.redraws, bool(e.terminated)
        )
        info["is_success"] = False  # the episode goes on after reset, whatever it reached
        return self._observation(), info

    def step(
        self, action: np.int64 | int
    ) -> tuple[ObsType, SupportsFloat, bool, bool, dict[str, Any]]:
        """Fly one epoch with heading ``action`` (0–7); see the class doc for the return."""
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        if self._ended is not None:
            raise gym.error.ResetNeeded(
                f"the episode has ended ({self._ended} at t = {self._t:.2f} s); call reset() "
                "before step(): Gymnasium's Env.step says that once terminated or truncated "
                "is returned 'the user needs to call reset'"
            )
        chosen = config.check_action(action)
        samples = np.empty(self._episode_spec.n_samples)
        e = Epoch._make(env_epoch(
            self._params, self._table, self._site, self.np_random, self._scratch,
            self._x, self._y, self._t, self._mean, chosen, samples,
        ))  # fmt: skip
        self._x, self._y, self._t, self._mean = e.x_m, e.y_m, e.time_s, e.rss_avg_dbm
        self._state, self._reward = e.state, float(e.reward_db)
        terminated, truncated = e.terminated, e.truncated
        self._samples = samples
        self._path.append((e.x_m, e.y_m))
        self._epoch_t.append(e.time_s)
        self._epoch_rss.append(e.rss_avg_dbm)
        if self.render_mode == "rgb_array":
            self._sample_chunks.append(samples)
        if terminated or truncated:
            self._ended = "terminated" if terminated else "truncated"
        info = self._info(chosen, e.heading_flown, e.flown_m, e.redraws, bool(terminated))
        info["is_success"] = bool(terminated)
        return self._observation(), self._reward, bool(terminated), bool(truncated), info

    def render(self) -> npt.NDArray[np.uint8] | str | None:
        """An RGB frame (``rgb_array``) or a text summary (``ansi``) of the episode so far."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() was called without a render_mode; pass render_mode='rgb_array' or "
                "'ansi' to gym.make('RfSeek-v0', ...)"
            )
            return None
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before render()")
        from . import render

        plan = self._episode_spec.plan
        path = np.asarray(self._path, dtype=np.float64)
        if self.render_mode == "ansi":
            return f"{self._status()}\n{render.ansi_map(plan, path, (self._x, self._y))}\n"
        n = self._episode_spec.n_samples
        samples = np.concatenate(self._sample_chunks) if self._sample_chunks else np.empty(0)
        times = self._episode_spec.window_s * np.arange(1, samples.shape[0] + 1) / n
        radius = self._episode_spec.success_radius_m
        return render.rgb_frame(
            plan, path, self._epoch_t, self._epoch_rss, times, samples,
            goal_radius_m=radius if self._episode_spec.success == "radius" else None,
            title=self._status(short=True),
        )  # fmt: skip

    def _distance_m(self) -> float:
        sx, sy = self._episode_spec.plan.source_m
        return math.hypot(self._x - sx, self._y - sy)

    def _observation(self) -> ObsType:
        if self.observation_kind == "discrete":
            return int(self._state)
        return config.box_observation(self._mean, self._reward, self._box_low, self._box_high)

    def _info(
        self, chosen: int, flown_heading: int, flown_m: float, redraws: int, reached: bool
    ) -> dict[str, Any]:
        return {
            "x_m": float(self._x),
            "y_m": float(self._y),
            "distance_m": self._distance_m(),
            "time_s": float(self._t),
            "rss_dbm": float(self._mean),
            "state": int(self._state),
            "samples_dbm": self._samples.copy(),
            "heading_chosen": int(chosen),
            "heading_flown": int(flown_heading),
            "redraws": int(redraws),
            "flown_m": float(flown_m),
            "reached_source": bool(reached),
        }

    def _status(self, *, short: bool = False) -> str:
        if short:
            return (
                f"t = {self._t:.1f} s, d = {self._distance_m():.1f} m, "
                f"P̄ = {self._mean:.1f} dBm, s = {self._state + 1}"
            )
        return (
            f"t = {self._t:.2f} s  ({len(self._path) - 2} steps)  "
            f"position ({self._x:.2f}, {self._y:.2f}) m  distance {self._distance_m():.2f} m\n"
            f"P̄ = {self._mean:.2f} dBm  state s = {self._state + 1} (obs {self._state})  "
            f"last reward {self._reward:+.2f} dB"
        )
