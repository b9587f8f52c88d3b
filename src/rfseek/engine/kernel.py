"""The one epoch kernel and the episode loop (docs/model.md §3–§5), compiled with numba.

One decision epoch: the learner picks a heading; the whole segment of length v·T_S is checked
against the floor plan; a blocked heading is re-drawn among those not yet tried (or, with the
``stop`` rule, flown up to the wall); the UAV flies, samples the RSS n times and averages it.
``epoch`` is that physics, written once; ``step`` adds the episode's bookkeeping (clock,
Table 1 state, reward, termination, truncation) and ``first_step`` the random first epoch.
The batch engine's ``run_episode``, the Python navigators' loop and the Gymnasium
environments all step through these two.

With ``NUMBA_DISABLE_JIT=1`` all of this runs as plain Python on the same Generator draws:
the readable reference.

The epoch's kernels here, and the sensing, geometry and learner kernels they call, are
compiled with numba's ``_nrt=False``: no reference counting of their array arguments (an
atomic increment and decrement per array and call otherwise, the larger part of an epoch's
overhead). Such a kernel must neither allocate nor return an array (the caller would free
it early or never): ``run_episode`` allocates the episode's scratch and hands it to
``_episode_loop``, and random integers come from ``rfseek.draws.draw_index`` (numba's
``Generator.integers`` allocates an array per draw).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek._compiled import uncounted, uncounted_inline
from rfseek.agents.tabular import KIND_Q, epsilon_greedy, q_update, rss_state
from rfseek.draws import draw_index
from rfseek.radio.sensing import Sensor, rotor_scratch, sense_window
from rfseek.radio.site import Site
from rfseek.world.geometry import (
    HEADING_UX,
    HEADING_UY,
    N_HEADINGS,
    free_distance,
    segment_blocked,
)

ALL_TRIED = (1 << N_HEADINGS) - 1
TIME_EPS_S = 1e-9

SUCCESS_STATE = 0  # the paper's rule: s = 1 after an epoch
SUCCESS_RADIUS = 1  # within r_v of the source at any sample

# Columns of the optional per-epoch log (rows = epochs).
LOG_COLUMNS = (
    "time_s",
    "x_m",
    "y_m",
    "heading_chosen",
    "heading_flown",
    "redraws",
    "flown_m",
    "rss_avg_dbm",
    "state",
    "reward_db",
    "alpha",
)


class EpisodeParams(NamedTuple):
    """Everything the kernel needs about one episode, in plain numbers and arrays."""

    walls: npt.NDArray[np.bool_]  # (ny, nx), True = wall, row 0 = south edge
    cell_m: float
    start_x_m: float
    start_y_m: float
    source_x_m: float
    source_y_m: float
    pathloss_lines: npt.NDArray[np.float64]  # PathLoss.lines
    p_tx_dbm: float
    generator: int  # FadingField.generator_code
    iid_sigma: float
    temporal: bool
    linear_average: bool
    n_samples: int  # per window
    speed_mps: float
    window_s: float
    stop_rule: bool  # False: the paper's re-draw rule; True: fly up to the first wall
    stop_margin_m: float
    agent_kind: int
    n_states: int  # rows of Q: 10 (Table 1) or 1 (single state)
    epsilon: float
    gamma: float
    alpha_by_state: npt.NDArray[np.float64]  # (10,) α for the new Table 1 state
    state_edges_dbm: npt.NDArray[np.float64]  # (9,)
    success_rule: int
    success_radius_m: float
    t_max_s: float


class FirstEpoch(NamedTuple):
    """What ``first_step`` returns, by name (the random first epoch)."""

    heading_chosen: int
    x_m: float
    y_m: float
    heading_flown: int
    flown_m: float
    redraws: int
    rss_avg_dbm: float
    time_s: float
    state: int  # 0-based
    terminated: bool
    truncated: bool


class Epoch(NamedTuple):
    """What ``step`` returns, by name (one epoch on a chosen heading)."""

    x_m: float
    y_m: float
    heading_flown: int
    flown_m: float
    redraws: int
    rss_avg_dbm: float
    time_s: float
    state: int  # 0-based
    reward_db: float
    terminated: bool
    truncated: bool


class EpisodeOutcome(NamedTuple):
    """What ``run_episode`` returns, by name (one episode's outcome).

    The compiled functions return plain tuples in these orders; Python code wraps them
    (``EpisodeOutcome._make(run_episode(...))``) and reads them by name.
    """

    time_s: float  # at success, or at truncation
    success: bool  # terminated (False: truncated at T_max)
    epochs: int
    metres_flown: float
    redraws: int
    final_distance_m: float
    state1_time_s: float  # first time P̄ reached Table 1's s = 1 (NaN: never in the episode)


@nb.njit(cache=True, nogil=True)
def episode_scratch(table: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The sensor's work space for one episode on ``table``, with its per-heading rotor cache
    (``radio.sensing_kernels.rotor_scratch``): allocate one per episode, never share it."""
    return rotor_scratch(table.shape[1], N_HEADINGS)


@uncounted_inline
def resolve_heading(
    p: EpisodeParams, x: float, y: float, chosen: int, rng: np.random.Generator
) -> tuple[int, float, int]:
    """Apply the obstacle rule to a chosen heading: (heading flown, metres flown, re-draws)."""
    length = p.speed_mps * p.window_s
    if p.stop_rule:
        reach = free_distance(
            p.walls, p.cell_m, x, y, HEADING_UX[chosen], HEADING_UY[chosen],
            length + p.stop_margin_m,
        )  # fmt: skip
        return chosen, max(0.0, min(length, reach - p.stop_margin_m)), 0
    a = chosen
    tried = 0
    redraws = 0
    while True:
        x1 = x + length * HEADING_UX[a]
        y1 = y + length * HEADING_UY[a]
        if not segment_blocked(p.walls, p.cell_m, x, y, x1, y1):
            return a, length, redraws
        tried |= 1 << a
        if tried == ALL_TRIED:
            break
        # A uniformly random heading among those not yet tried.
        left = 0
        for b in range(N_HEADINGS):
            if not (tried >> b) & 1:
                left += 1
        pick = draw_index(rng, left)
        for b in range(N_HEADINGS):
            if not (tried >> b) & 1:
                if pick == 0:
                    a = b
                    break
                pick -= 1
        redraws += 1
    # All eight blocked: fly the first chosen heading up to the wall, a margin short of it.
    reach = free_distance(
        p.walls, p.cell_m, x, y, HEADING_UX[chosen], HEADING_UY[chosen],
        length + p.stop_margin_m,
    )  # fmt: skip
    return chosen, max(0.0, min(length, reach - p.stop_margin_m)), redraws


@uncounted_inline
def epoch(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    scratch: npt.NDArray[np.float64],
    x: float,
    y: float,
    t_s: float,
    chosen: int,
    samples_out: npt.NDArray[np.float64],
) -> tuple[float, float, int, float, int, float, float]:
    """One decision epoch from (x, y) at time t_s with the chosen heading.

    ``table`` (4, M) and ``site`` are the episode's drawn channel: its fading waves and its
    site terms (walls, shadowing: ``radio/site.py``), or None — the paper's channel, for
    which numba compiles the sensor without any site term. ``scratch`` is (4, M) work space for
    the phasors, or the episode's ``episode_scratch`` (which also caches the rotors per
    heading). Returns (x', y', heading flown, metres flown, re-draws, window-averaged RSS
    [dBm], smallest squared sample distance to the source [m²]). The epoch always lasts
    ``p.window_s``.
    """
    a, flown, redraws = resolve_heading(p, x, y, chosen, rng)
    ux = HEADING_UX[a]
    uy = HEADING_UY[a]
    sensor = Sensor(
        p.pathloss_lines, p.p_tx_dbm, p.generator, p.iid_sigma, p.temporal, p.linear_average
    )
    mean = sense_window(
        sensor, table, rng, site, scratch, p.source_x_m, p.source_y_m, x, y, t_s, ux, uy, flown,
        p.speed_mps, p.window_s, p.n_samples, samples_out, a,
    )  # fmt: skip
    min_d2 = closest_sample_d2(p, x, y, ux, uy, flown)
    return x + flown * ux, y + flown * uy, a, flown, redraws, mean, min_d2


@uncounted_inline
def closest_sample_d2(
    p: EpisodeParams, x: float, y: float, ux: float, uy: float, flown: float
) -> float:
    """Smallest squared distance [m²] from the source to the epoch's samples.

    Sample i = 1..n lies min(i·step, flown) along the heading (``sense_window``'s points).
    The squared distance is convex along the ray, so over the moving samples its minimum is
    at the integer next to the source's projection, and the hover samples share one point.
    """
    n = p.n_samples
    step = p.speed_mps * p.window_s / n
    n_move = n if step * n <= flown else int(flown / step)
    sx = p.source_x_m - x
    sy = p.source_y_m - y
    best = math.inf
    if n_move >= 1:
        k = math.floor((sx * ux + sy * uy) / step)
        for i in (k, k + 1):
            i = min(max(i, 1), n_move)
            dx = i * step * ux - sx
            dy = i * step * uy - sy
            best = min(best, dx * dx + dy * dy)
    if n_move < n:
        dx = flown * ux - sx
        dy = flown * uy - sy
        best = min(best, dx * dx + dy * dy)
    return best


@uncounted_inline
def reached_source(p: EpisodeParams, state: int, min_d2: float) -> bool:
    """Termination (success): s = 1 (paper) or a sample within r_v of the source."""
    if p.success_rule == SUCCESS_STATE:
        return state == 0
    return min_d2 <= p.success_radius_m * p.success_radius_m


@uncounted_inline
def step(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    scratch: npt.NDArray[np.float64],
    x: float,
    y: float,
    t_s: float,
    mean_dbm: float,
    chosen: int,
    samples_out: npt.NDArray[np.float64],
) -> tuple[float, float, int, float, int, float, float, int, float, bool, bool]:
    """One decision step: the epoch, then the clock, the state, the reward and the episode end.

    From (x, y) at t_s with last average ``mean_dbm`` [dBm], flying the chosen heading.
    Returns (x' [m], y' [m], heading flown, metres flown, re-draws, new average P̄' [dBm],
    t' [s], state s' (0-based Table 1), reward P̄' − P̄ [dB], terminated, truncated).
    Every episode loop (compiled, Python navigators, the Gymnasium envs) steps through here.
    """
    x1, y1, a, flown, redraws, mean, min_d2 = epoch(
        p, table, site, rng, scratch, x, y, t_s, chosen, samples_out
    )
    t1 = t_s + p.window_s
    s = rss_state(mean, p.state_edges_dbm)
    terminated = reached_source(p, s, min_d2)
    truncated = (not terminated) and t1 >= p.t_max_s - TIME_EPS_S
    return x1, y1, a, flown, redraws, mean, t1, s, mean - mean_dbm, terminated, truncated


@uncounted_inline
def first_step(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    scratch: npt.NDArray[np.float64],
    samples_out: npt.NDArray[np.float64],
) -> tuple[int, float, float, int, float, int, float, float, int, bool, bool]:
    """The random first epoch from the start (docs/model.md §4): it gives the first P̄ and s.

    Returns (heading chosen, x' [m], y' [m], heading flown, metres flown, re-draws,
    P̄ [dBm], t' [s], state s (0-based), terminated, truncated).
    """
    chosen = draw_index(rng, N_HEADINGS)
    x1, y1, a, flown, redraws, mean, t1, s, _, terminated, truncated = step(
        p,
        table,
        site,
        rng,
        scratch,
        p.start_x_m,
        p.start_y_m,
        0.0,
        0.0,
        chosen,
        samples_out,
    )
    return chosen, x1, y1, a, flown, redraws, mean, t1, s, terminated, truncated


@uncounted_inline
def _log_epoch(
    log: npt.NDArray[np.float64],
    k: int,
    t: float,
    x: float,
    y: float,
    chosen: int,
    flown_heading: int,
    redraws: int,
    flown: float,
    mean: float,
    state: int,
    reward: float,
    alpha: float,
) -> None:
    if k < log.shape[0]:
        row = log[k]
        row[0] = t
        row[1] = x
        row[2] = y
        row[3] = chosen
        row[4] = flown_heading
        row[5] = redraws
        row[6] = flown
        row[7] = mean
        row[8] = state + 1
        row[9] = reward
        row[10] = alpha


@nb.njit(cache=True, nogil=True)
def run_episode(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    q: npt.NDArray[np.float64],
    log: npt.NDArray[np.float64],
    samples_out: npt.NDArray[np.float64],
) -> tuple[float, bool, int, float, int, float, float]:
    """One episode, from the random first epoch to success or T_max (Algorithm 1).

    ``q`` (n_states, 8) is learned in place. ``log`` (epochs, len(LOG_COLUMNS)) and
    ``samples_out`` (epochs·n,) are filled while they have room (pass empty arrays to keep
    nothing). Returns (flight time [s], terminated, epochs, metres flown, re-draws, final
    distance to the source [m], first time [s] of s = 1 or NaN): ``EpisodeOutcome``'s
    order; not terminated means truncated at T_max. The s = 1 time is only recorded: under
    the paper's rule it is the success time, under the radius rule the paper's event.
    """
    return _episode_loop(p, table, site, rng, q, log, samples_out, episode_scratch(table))


@uncounted
def _episode_loop(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    q: npt.NDArray[np.float64],
    log: npt.NDArray[np.float64],
    samples_out: npt.NDArray[np.float64],
    scratch: npt.NDArray[np.float64],
) -> tuple[float, bool, int, float, int, float, float]:
    """``run_episode``'s loop, on the episode's sensor ``scratch``."""
    n = p.n_samples
    first, x, y, a, flown, redraws, mean, t, s, terminated, truncated = first_step(
        p, table, site, rng, scratch, samples_out[0:n]
    )
    epochs = 1
    metres = flown
    total_redraws = redraws
    state1_t = t if s == 0 else math.nan
    _log_epoch(log, 0, t, x, y, first, a, redraws, flown, mean, s, 0.0, 0.0)
    while not (terminated or truncated):
        row = s if p.n_states > 1 else 0
        if p.agent_kind == KIND_Q:
            chosen = epsilon_greedy(q[row], p.epsilon, rng)
        else:
            chosen = draw_index(rng, N_HEADINGS)
        offset = epochs * n
        x, y, a, flown, redraws, mean, t, s_next, reward, terminated, truncated = step(
            p,
            table,
            site,
            rng,
            scratch,
            x,
            y,
            t,
            mean,
            chosen,
            samples_out[offset : offset + n],
        )
        alpha = p.alpha_by_state[s_next]
        if p.agent_kind == KIND_Q:
            row_next = s_next if p.n_states > 1 else 0
            # Truncation is not termination: the update still bootstraps at T_max.
            q_update(q, row, a, reward, row_next, alpha, p.gamma, terminated)
        _log_epoch(log, epochs, t, x, y, chosen, a, redraws, flown, mean, s_next, reward, alpha)
        epochs += 1
        metres += flown
        total_redraws += redraws
        if s_next == 0 and math.isnan(state1_t):
            state1_t = t
        s = s_next
    final = math.hypot(x - p.source_x_m, y - p.source_y_m)
    return t, terminated, epochs, metres, total_redraws, final, state1_t
