"""Compiled episode loops of the model-based navigators, for batches on threads.

``engine.pyloop`` runs any ``Navigator`` in Python around the compiled epoch kernel; it holds
the GIL between kernel calls, so its batches need processes. For the built-in navigators
whose per-epoch work is compiled (``agents/_compiled.py``), the loops here run the whole
episode in numba (``nogil``): the same first epoch, the same ``step`` calls and the same
navigator arithmetic on the same draws in the same order as ``run_python_episode`` with the
navigator's Python class, so every ``EpisodeOutcome`` field is identical, bit for bit
(``tests/engine/test_navloop.py``), and a batch runs on threads like the tabular learners.

``compiled_runner(spec)`` picks the loop for a spec's navigator, or None (plugins,
subclasses, ``bayes-robust``, the map-free variants: they stay on ``pyloop``).
"""

from __future__ import annotations

import collections
import math
import threading
from collections.abc import Callable

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.agents._compiled import (
    feasible_moves,
    gradient_choose,
    gradient_observe,
    texplore_fit,
)
from rfseek.agents._compiled_bayes import (
    field_at,
    map_hypothesis,
    mean_pathloss_db,
    saturation_holds,
    ufunc_loops,
)
from rfseek.agents._lazy_bayes import (
    lazy_applies,
    lazy_map,
    lazy_reading_bounds,
    lazy_state,
    lazy_sync,
)
from rfseek.agents.bayes import BayesAgent, BayesNavigator, fade_stats_db
from rfseek.agents.gradient import GradientAgent
from rfseek.agents.texplore import TexploreAgent
from rfseek.agents.texplore_plan import ucb_table, uct_plan_with
from rfseek.agents.texplore_trees import N_ACTIONS
from rfseek.agents.view import NavigatorView
from rfseek.draws import draw_index, stream_jumps
from rfseek.radio.site import Site
from rfseek.world.distance import (
    cached_field,
    dijkstra_scratch,
    free_cells,
    grid_dijkstra_into,
    store_field,
)
from rfseek.world.geometry import HEADING_UX, HEADING_UY

from .kernel import EpisodeParams, episode_scratch, first_step, step
from .spec import EpisodeSpec

__all__ = ["CompiledRunner", "compiled_runner", "run_gradient_episode", "run_texplore_episode"]

# (params, fading table, site, rng) -> the EpisodeOutcome tuple
CompiledRunner = Callable[
    [EpisodeParams, npt.NDArray[np.float64], Site | None, np.random.Generator],
    tuple[float, bool, int, float, int, float, float],
]


@nb.njit(cache=True, nogil=True)
def run_gradient_episode(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    smoothing: float,
    hysteresis_db: float,
    settle_epochs: int,
) -> tuple[float, bool, int, float, int, float, float]:
    """One episode of ``gradient`` (``GradientNavigator``), as ``run_python_episode``."""
    scratch = episode_scratch(table)
    window = np.empty(p.n_samples)
    step_m = p.speed_mps * p.window_s
    state = np.zeros(4)
    chosen, x, y, a, flown, redraws, mean, t, s, terminated, truncated = first_step(
        p, table, site, rng, scratch, window
    )
    state1_t = t if s == 0 else math.nan
    reward = 0.0
    epochs, metres, total_redraws = 0, 0.0, 0
    while True:
        gradient_observe(state, a, reward, epochs == 0, smoothing, hysteresis_db)
        epochs += 1
        metres += flown
        total_redraws += redraws
        if terminated or truncated:
            break
        chosen = gradient_choose(
            state, p.walls, p.cell_m, x, y, step_m, p.stop_rule, p.stop_margin_m,
            settle_epochs, rng,
        )  # fmt: skip
        x, y, t, s, terminated, truncated, a, flown, redraws, mean, reward = _step(
            p, table, site, rng, scratch, x, y, t, mean, chosen, window
        )
        if s == 0 and math.isnan(state1_t):
            state1_t = t
    final = math.hypot(x - p.source_x_m, y - p.source_y_m)
    return t, terminated, epochs, metres, total_redraws, final, state1_t


@nb.njit(cache=True, nogil=True)
def _step(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    scratch: npt.NDArray[np.float64],
    x: float,
    y: float,
    t: float,
    mean: float,
    chosen: int,
    window: npt.NDArray[np.float64],
) -> tuple[float, float, float, int, bool, bool, int, float, int, float, float]:
    """``kernel.step`` reordered: (x, y, t, s, terminated, truncated, a, flown, redraws, P̄, r)."""
    x1, y1, a, flown, redraws, mean1, t1, s, reward, terminated, truncated = step(
        p, table, site, rng, scratch, x, y, t, mean, chosen, window
    )
    return x1, y1, t1, s, terminated, truncated, a, flown, redraws, mean1, reward


@nb.njit(cache=True, nogil=True)
def run_texplore_episode(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    n_states: int,
    n_trees: int,
    sample_prob: float,
    gamma: float,
    reward_bound_db: float,
    horizon: float,
    n_rollouts: int,
    max_depth: int,
    uct_lambda: float,
    refit_every: int,
    memory: int,
    split_fraction: float,
    min_leaf: int,
    jumps: bool,
) -> tuple[float, bool, int, float, int, float, float]:
    """One episode of ``texplore`` (``TexploreNavigator``), as ``run_python_episode``.

    ``reward_bound_db`` NaN: R_b from the model's range of rewards times ``horizon``
    (Σ_(d<D) γ^d, computed by the caller as ``TexploreNavigator.reward_bound`` does).
    ``jumps``: ``stream_jumps(rng)``, for the planner (``uct_plan_with``).
    """
    scratch = episode_scratch(table)
    window = np.empty(p.n_samples)
    # The last ``memory`` experiences, oldest first, are rows start .. start + n_exp − 1 of
    # buffers twice as long: forgetting moves start, and the window is copied back to row 0
    # only when it reaches the end (once per ``memory`` epochs, not a shift every epoch).
    x_exp = np.zeros((2 * memory, 2), dtype=np.int64)
    r_exp = np.zeros(2 * memory)
    ds_exp = np.zeros(2 * memory, dtype=np.int64)
    member = np.zeros((2 * memory, n_trees), dtype=np.bool_)
    start = 0
    n_exp = 0
    reward_model = np.zeros((n_states, N_ACTIONS))
    next_cdf = np.zeros((n_states, N_ACTIONS, n_states))
    for s0 in range(n_states):  # the stay model: reward 0, the state does not change
        for a0 in range(N_ACTIONS):
            for k in range(s0, n_states):
                next_cdf[s0, a0, k] = 1.0
    since_fit = 0
    s_model = 0
    bonus = ucb_table(n_rollouts)
    chosen, x, y, a, flown, redraws, mean, t, s, terminated, truncated = first_step(
        p, table, site, rng, scratch, window
    )
    state1_t = t if s == 0 else math.nan
    reward = 0.0
    epochs, metres, total_redraws = 0, 0.0, 0
    while True:
        s_next = 0 if n_states == 1 else s
        if epochs > 0:  # TexploreNavigator.observe
            if n_exp == memory:  # forget the oldest experience
                start += 1
                n_exp -= 1
            if start + n_exp == 2 * memory:  # the window to the front
                for i in range(n_exp):
                    x_exp[i, 0] = x_exp[start + i, 0]
                    x_exp[i, 1] = x_exp[start + i, 1]
                    r_exp[i] = r_exp[start + i]
                    ds_exp[i] = ds_exp[start + i]
                    for j in range(n_trees):
                        member[i, j] = member[start + i, j]
                start = 0
            row = start + n_exp
            x_exp[row, 0] = s_model
            x_exp[row, 1] = a
            r_exp[row] = reward
            ds_exp[row] = s_next - s_model
            for j in range(n_trees):
                member[row, j] = rng.random() < sample_prob
            n_exp += 1
            since_fit += 1
            if since_fit >= refit_every:
                since_fit = 0
                texplore_fit(
                    x_exp[start:], r_exp[start:], ds_exp[start:], member[start:], n_exp,
                    n_states, min_leaf, split_fraction, rng, reward_model, next_cdf,
                )  # fmt: skip
        s_model = s_next
        epochs += 1
        metres += flown
        total_redraws += redraws
        if terminated or truncated:
            break
        if math.isnan(reward_bound_db):  # TexploreNavigator.reward_bound
            bound = max((reward_model.max() - reward_model.min()) * horizon, 1e-9)
        else:
            bound = reward_bound_db
        q = uct_plan_with(
            reward_model, next_cdf, s_model, n_rollouts, max_depth, gamma, bound, uct_lambda,
            rng, bonus, jumps,
        )  # fmt: skip
        top = q.max() - 1e-12
        n_best = 0
        for k in range(N_ACTIONS):
            if q[k] >= top:
                n_best += 1
        pick = draw_index(rng, n_best)  # none drawn for one best
        for k in range(N_ACTIONS):
            if q[k] >= top:
                if pick == 0:
                    chosen = k
                    break
                pick -= 1
        x, y, t, s, terminated, truncated, a, flown, redraws, mean, reward = _step(
            p, table, site, rng, scratch, x, y, t, mean, chosen, window
        )
        if s == 0 and math.isnan(state1_t):
            state1_t = t
    final = math.hypot(x - p.source_x_m, y - p.source_y_m)
    return t, terminated, epochs, metres, total_redraws, final, state1_t


# -- bayes -------------------------------------------------------------------------------

# What the compiled Bayesian loop asks Python for (under the GIL, in an objmode block): the
# cached geodesic field to a target cell (the loop computes a missing one itself, without the
# GIL, and hands it to the cache), and the fade statistics' weight and bias for an n_eff.
# Keyed by an integer the runner passes in; one entry per (navigator record, view).
_BAYES_HELPERS: dict[int, BayesNavigator] = {}
_BAYES_KEYS: dict[tuple[BayesAgent, NavigatorView], int] = {}
_NO_FIELD = np.empty(0)
_NO_FIELD.setflags(write=False)


def _bayes_field(key: int, goal_cell: int) -> npt.NDArray[np.float64]:
    """The cached ``geodesic_field`` of the navigator's plan to ``goal_cell`` (read-only),
    or an empty array if it is not cached."""
    field = cached_field(_BAYES_HELPERS[key].plan, goal_cell)
    return _NO_FIELD if field is None else field


def _bayes_store_field(
    key: int, goal_cell: int, field: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Cache ``field`` as the navigator plan's field to ``goal_cell``; it, read-only."""
    return store_field(_BAYES_HELPERS[key].plan, goal_cell, field)


def _bayes_weight(key: int, n_eff: float) -> npt.NDArray[np.float64]:
    """[w, bias] of ``BayesNavigator._update`` for n_eff, by its own Python arithmetic."""
    nav = _BAYES_HELPERS[key]
    bias, fade_sd = fade_stats_db(nav.view.channel, n_eff)
    w = 1.0 / (fade_sd**2 + nav.params.model_sigma_db**2)
    return np.array([w, bias])


_READONLY_FIELD = nb.types.Array(nb.types.float64, 1, "C", readonly=True)


# Without nogil: the objmode block takes the GIL itself; these run inside the nogil loop.
@nb.njit(cache=True)
def _fetch_field(
    key: int,
    goal_cell: int,
    edges: npt.NDArray[np.uint8],
    nx: int,
    edge_m: npt.NDArray[np.float64],
    scratch: npt.NDArray[np.int32],
) -> npt.NDArray[np.float64]:
    """``geodesic_field`` to ``goal_cell``: from the process's cache (under the GIL), or
    computed here (``grid_dijkstra_into``, without it; ``scratch``: ``dijkstra_scratch``)
    and then cached."""
    with nb.objmode(field=_READONLY_FIELD):
        field = _bayes_field(key, goal_cell)
    if field.shape[0] > 0:
        return field
    fresh = np.empty(edges.shape[0])
    grid_dijkstra_into(edges, nx, edge_m, goal_cell, fresh, scratch)
    with nb.objmode(field=_READONLY_FIELD):
        field = _bayes_store_field(key, goal_cell, fresh)
    return field


@nb.njit(cache=True)
def _fetch_weight(key: int, n_eff: float) -> npt.NDArray[np.float64]:
    with nb.objmode(out="float64[::1]"):
        out = _bayes_weight(key, n_eff)
    return out


@nb.njit(cache=True, nogil=True)
def _block_at(
    block_of_cell: npt.NDArray[np.int64], ny: int, nx: int, cell_m: float, x_m: float, y_m: float
) -> int:
    """``BayesNavigator._block_at``."""
    ix = min(max(int(x_m / cell_m), 0), nx - 1)
    iy = min(max(int(y_m / cell_m), 0), ny - 1)
    return block_of_cell[iy * nx + ix]


# The window's mean path loss per hypothesis is a function of the leg alone (start, heading,
# metres flown): legs recur across the episodes of a cell (the same start and floor plan),
# so a leg cache keeps the values of the first legs it meets, and a recurring leg reads them
# back instead of K·m log10 (the same bits: nothing else changes). The caches outlive a
# batch (``LegCaches``): a cell runs in many batches, and its legs recur across all of them.
# A cache's value rows are reserved (virtual memory) but only its filled slots are written.
LEG_CACHE_BYTES = 128 * 2**20  # [B] at most, one leg cache (one per thread in an episode)
LEG_CACHE_MAX_SLOTS = 8192
LEG_POOL_BYTES = 256 * 2**20  # [B] the filled slots of the idle leg caches of one process


def leg_cache(n_hypotheses: int) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64],
                                          npt.NDArray[np.float64]]:  # fmt: skip
    """Empty leg cache for K hypotheses: (S, 4) keys [bits of x0, y0, flown; heading],
    (2·S,) open-addressing table of slots (−1 empty; its last element: slots used),
    (S, K) values [dB]."""
    slots = int(min(LEG_CACHE_MAX_SLOTS, max(1, LEG_CACHE_BYTES // (8 * n_hypotheses))))
    table = np.full(2 * slots + 1, -1, dtype=np.int64)
    table[-1] = 0
    return np.zeros((slots, 4), dtype=np.int64), table, np.empty((slots, n_hypotheses))


LegCache = tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64]]


class LegCaches:
    """The leg caches of the ``bayes`` runners, kept across batches (thread-safe): an episode
    takes an idle cache of its runner's key (a fresh one if none is idle) and gives it back
    when it ends, so a cell's batches, and the threads of each, share what earlier episodes
    computed. A cache's values are the bits the episode would compute, so which cache an
    episode gets (thread timing) changes nothing. Idle caches beyond ``max_bytes`` are
    dropped (counting their filled slots), those of the least recently used keys first."""

    def __init__(self, max_bytes: int) -> None:
        self.max_bytes = max_bytes
        self.nbytes = 0  # of the idle caches
        self._idle: collections.OrderedDict[int, list[LegCache]] = collections.OrderedDict()
        self._lock = threading.Lock()

    def take(self, key: int, n_hypotheses: int) -> LegCache:
        """An idle cache of ``key`` (values for ``n_hypotheses``), or a fresh one."""
        with self._lock:
            idle = self._idle.get(key)
            if idle:
                legs = idle.pop()
                self.nbytes -= _leg_cache_bytes(legs)
                return legs
        return leg_cache(n_hypotheses)

    def give(self, key: int, legs: LegCache) -> None:
        """Hand ``legs`` back as an idle cache of ``key``."""
        with self._lock:
            self._idle.setdefault(key, []).append(legs)
            self._idle.move_to_end(key)
            self.nbytes += _leg_cache_bytes(legs)
            while self.nbytes > self.max_bytes and self._idle:
                oldest = next(iter(self._idle))
                caches = self._idle[oldest]
                self.nbytes -= _leg_cache_bytes(caches.pop(0))
                if not caches:
                    del self._idle[oldest]


def _leg_cache_bytes(legs: LegCache) -> int:
    """The bytes a leg cache holds: its table, and its filled slots' keys and values."""
    keys, table, values = legs
    row = keys.shape[1] * keys.itemsize + values.shape[1] * values.itemsize
    return int(table.nbytes) + int(table[-1]) * row


_LEG_CACHES = LegCaches(LEG_POOL_BYTES)


@nb.njit(cache=True, nogil=True)
def _leg_slot(
    keys: npt.NDArray[np.int64],
    table: npt.NDArray[np.int64],
    bits: npt.NDArray[np.int64],
    insert: bool,
) -> tuple[int, bool]:
    """(slot, found) of the leg ``bits`` (x0, y0, flown as float bits, heading): a slot
    holding it, or with ``insert`` a fresh one (−1 when the cache is full)."""
    size = table.shape[0] - 1
    h = bits[0] * 0x1E3779B97F4A7C15 + bits[1] * 0x42B2AE3D27D4EB4F
    h = (h ^ (h >> 29)) + bits[2] * 0x165667B19E3779F9 + bits[3]
    h = (h ^ (h >> 32)) % size
    if h < 0:
        h += size
    while True:
        slot = table[h]
        if slot < 0:
            break
        if (keys[slot, 0] == bits[0] and keys[slot, 1] == bits[1]
                and keys[slot, 2] == bits[2] and keys[slot, 3] == bits[3]):  # fmt: skip
            return slot, True
        h = h + 1 if h + 1 < size else 0
    used = table[size]
    if not insert or 2 * used >= size:
        return -1, False
    table[h] = used
    table[size] = used + 1
    for c in range(4):
        keys[used, c] = bits[c]
    return used, False


@nb.njit(cache=True, nogil=True)
def run_bayes_episode(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    key: int,
    loops: npt.NDArray[np.int64],
    hx: npt.NDArray[np.float64],
    hy: npt.NDArray[np.float64],
    log_prior: npt.NDArray[np.float64],
    cell_index: npt.NDArray[np.int64],
    block_of_cell: npt.NDArray[np.int64],
    along_m: npt.NDArray[np.float64],
    lines: npt.NDArray[np.float64],
    spatial: bool,
    decorrelation_m: float,
    estimate_p_tx: bool,
    p_tx_dbm: float,
    lo_dbm: float,
    hi_dbm: float,
    revisit_penalty: float,
    saturate: bool,
    leg_keys: npt.NDArray[np.int64],
    leg_table: npt.NDArray[np.int64],
    leg_values: npt.NDArray[np.float64],
    edges: npt.NDArray[np.uint8],
    edge_m: npt.NDArray[np.float64],
    lazy: bool,
) -> tuple[float, bool, int, float, int, float, float]:
    """One episode of ``bayes`` / ``bayes-ptx`` (``BayesNavigator``, map known, dB average),
    as ``run_python_episode``; the leg cache (``leg_cache``) is read and filled; ``edges``
    and ``edge_m``: the navigator plan's ``free_cells``, for the fields it computes.
    ``lazy`` (with ``saturate``; ``_lazy_bayes.lazy_applies``): each reading waits, per
    hypothesis, until the MAP can depend on that hypothesis (``lazy_map``), the same bits;
    the leg cache is then left alone."""
    scratch = episode_scratch(table)
    window = np.empty(p.n_samples)
    step_m = p.speed_mps * p.window_s
    ny, nx = p.walls.shape
    cell_m = p.cell_m
    n_h = hx.shape[0]
    s0 = 0.0
    s1 = np.zeros(n_h)
    s2 = np.zeros(n_h)
    visits = np.zeros(n_h + 1, dtype=np.int64)  # index block + 1 (−1: a wall cell)
    work = np.empty(max(2 * n_h * along_m.shape[0], 6 * n_h))
    computed = np.empty(n_h)
    pathloss = computed
    leg = np.empty(4)
    leg_bits = leg.view(np.int64)
    log_post = np.empty(n_h)
    last_n_eff = math.nan
    weight, bias = 0.0, 0.0
    goal = cell_index[0]  # a first field, so that the variable has its type
    dijkstra = dijkstra_scratch(edges.shape[0], edge_m)
    field = _fetch_field(key, goal, edges, nx, edge_m, dijkstra)
    feasible = np.zeros(8, dtype=np.bool_)
    ex = np.empty(8)
    ey = np.empty(8)
    feasible2 = np.zeros(8, dtype=np.bool_)
    ex2 = np.empty(8)
    ey2 = np.empty(8)
    px = np.empty(8)
    py = np.empty(8)
    vals = np.empty(8)
    reach = np.empty(8)
    cost = np.empty(8)
    lazy = lazy and saturate
    state = lazy_state(n_h, log_prior)  # the waiting readings (_lazy_bayes)
    applied = np.zeros(n_h, dtype=np.int64)
    reads = np.empty((256, 6))
    read_heading = np.empty(256, dtype=np.int64)
    n_read = 0
    r_max = 0.0
    d2_far = (nx * cell_m) ** 2 + (ny * cell_m) ** 2  # [m²] no two points of the floor further
    bound_scratch = np.empty((5, n_h))
    replay = np.empty((2 * along_m.shape[0] + 3) * n_h)
    everyone = np.arange(n_h)
    x_nav, y_nav = p.start_x_m, p.start_y_m
    chosen, x, y, a, flown, redraws, mean, t, s, terminated, truncated = first_step(
        p, table, site, rng, scratch, window
    )
    state1_t = t if s == 0 else math.nan
    epochs, metres, total_redraws = 0, 0.0, 0
    while True:
        # BayesNavigator.observe: fold P̄ into the sufficient statistics, then move.
        travelled = flown if spatial else step_m
        n_eff = min(float(p.n_samples), 1.0 + travelled / decorrelation_m)
        if n_eff != last_n_eff:
            wb = _fetch_weight(key, n_eff)
            weight, bias = wb[0], wb[1]
            last_n_eff = n_eff
        if lazy and not (math.isfinite(weight) and math.isfinite(bias) and math.isfinite(mean)):
            lazy_sync(loops, hx, hy, along_m, lines, reads, read_heading, n_read, s1, s2,
                      applied, everyone, n_h, replay)  # fmt: skip
            lazy = False  # every hypothesis up to date: the rest of the episode at once
        if lazy:
            if n_read == reads.shape[0]:
                reads = np.concatenate((reads, np.empty_like(reads)))
                read_heading = np.concatenate((read_heading, np.empty_like(read_heading)))
            reads[n_read, 0], reads[n_read, 1], reads[n_read, 2] = x_nav, y_nav, flown
            reads[n_read, 3], reads[n_read, 4], reads[n_read, 5] = weight, bias, mean
            read_heading[n_read] = a
            n_read += 1
            s0_before = s0
            s0 += weight
            r_max = max(r_max, lazy_reading_bounds(
                hx, hy, along_m, lines, x_nav, y_nav, a, flown, weight, bias, mean,
                estimate_p_tx, p_tx_dbm, s0_before, s0, d2_far, state, bound_scratch,
            ))  # fmt: skip
        else:
            leg[0], leg[1], leg[2] = x_nav, y_nav, flown
            leg_bits[3] = a
            slot, found = _leg_slot(leg_keys, leg_table, leg_bits, True)
            if found:
                pathloss = leg_values[slot]
            else:
                pathloss = leg_values[slot] if slot >= 0 else computed
                mean_pathloss_db(
                    loops, hx, hy, along_m, lines, x_nav, y_nav, HEADING_UX[a],
                    HEADING_UY[a], flown, work, pathloss,
                )  # fmt: skip
            s0 += weight
            for i in range(n_h):
                resid = mean - (bias - pathloss[i])
                s1[i] += weight * resid
                s2[i] += weight * resid * resid
        x_nav, y_nav = x, y
        visits[_block_at(block_of_cell, ny, nx, cell_m, x_nav, y_nav) + 1] += 1
        epochs += 1
        metres += flown
        total_redraws += redraws
        if terminated or truncated:
            break
        # BayesNavigator.choose: descend the geodesic field to the MAP hypothesis.
        if lazy:
            best = lazy_map(
                loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx_dbm, lo_dbm, hi_dbm, work,
                log_post, state, applied, n_read, r_max, reads, read_heading, hx, hy, along_m,
                lines, replay,
            )  # fmt: skip
        else:
            best = map_hypothesis(
                loops, s0, s1, s2, log_prior, estimate_p_tx, p_tx_dbm, lo_dbm, hi_dbm, work,
                log_post, saturate,
            )  # fmt: skip
        target = cell_index[best]
        if target != goal:
            field = _fetch_field(key, target, edges, nx, edge_m, dijkstra)
            goal = target
        feasible_moves(
            p.walls, cell_m, x_nav, y_nav, step_m, p.stop_rule, p.stop_margin_m, feasible, ex, ey
        )
        n_ends = 0
        for h in range(8):
            if feasible[h]:
                px[n_ends] = ex[h]
                py[n_ends] = ey[h]
                n_ends += 1
        if n_ends == 0:
            chosen = int(rng.integers(0, 8))
        else:
            field_at(loops, field, ny, nx, cell_m, px, py, n_ends, vals)
            e = 0
            for h in range(8):
                reach[h] = math.inf
                if feasible[h]:
                    reach[h] = vals[e]
                    e += 1
            px[0] = x_nav
            py[0] = y_nav
            field_at(loops, field, ny, nx, cell_m, px, py, 1, vals)
            if not reach.min() < vals[0] - 0.25 * step_m:
                for h in range(8):
                    if not feasible[h]:
                        continue
                    feasible_moves(
                        p.walls, cell_m, ex[h], ey[h], step_m, p.stop_rule, p.stop_margin_m,
                        feasible2, ex2, ey2,
                    )  # fmt: skip
                    n2 = 0
                    for h2 in range(8):
                        if feasible2[h2]:
                            px[n2] = ex2[h2]
                            py[n2] = ey2[h2]
                            n2 += 1
                    if n2 > 0:
                        field_at(loops, field, ny, nx, cell_m, px, py, n2, vals)
                        further = vals[:n2].min()
                        reach[h] = min(reach[h], further)
            for h in range(8):
                cost[h] = reach[h]
                if feasible[h]:
                    seen = visits[_block_at(block_of_cell, ny, nx, cell_m, ex[h], ey[h]) + 1]
                    cost[h] += revisit_penalty * step_m * seen
            top = cost.min() + 1e-9
            n_best = 0
            for h in range(8):
                if cost[h] <= top:
                    n_best += 1
            pick = 0 if n_best == 1 else int(rng.integers(0, n_best))
            for h in range(8):
                if cost[h] <= top:
                    if pick == 0:
                        chosen = h
                        break
                    pick -= 1
        x, y, t, s, terminated, truncated, a, flown, redraws, mean, _ = _step(
            p, table, site, rng, scratch, x, y, t, mean, chosen, window
        )
        if s == 0 and math.isnan(state1_t):
            state1_t = t
    final = math.hypot(x - p.source_x_m, y - p.source_y_m)
    return t, terminated, epochs, metres, total_redraws, final, state1_t


def _bayes_runner(spec: EpisodeSpec, agent: BayesAgent, lazy: bool = True) -> CompiledRunner | None:
    """The compiled loop of a ``BayesAgent`` record (map known, dB average), or None;
    ``lazy``: readings wait where the MAP does not need them (``_lazy_bayes``), where the
    bounds hold (the same episodes either way)."""
    view = spec.navigator_view
    if not agent.map_known or view.channel.average != "db":
        return None
    nav = agent.navigator(view, np.random.default_rng(0))  # its checks; it draws nothing
    try:  # one helper entry per (record, view), however many batches run the cell
        key = _BAYES_KEYS.setdefault((agent, view), len(_BAYES_HELPERS))
    except TypeError:  # an unhashable channel: a fresh entry
        key = len(_BAYES_HELPERS)
    _BAYES_HELPERS[key] = nav
    loops = ufunc_loops()
    grid = nav.grid
    hx = np.ascontiguousarray(grid.xy_m[:, 0])
    hy = np.ascontiguousarray(grid.xy_m[:, 1])
    lines = np.asarray(nav._lines, dtype=np.float64)
    spatial = view.channel.fading.domain == "spatial"
    lo, hi = (float(v) for v in agent.p_tx_range_dbm)
    saturate = saturation_holds()
    edges, edge_m = free_cells(nav.plan)
    lazy = lazy and saturate and lazy_applies(lines)

    def run(
        p: EpisodeParams, table: npt.NDArray[np.float64], site: Site | None,
        rng: np.random.Generator,
    ) -> tuple[float, bool, int, float, int, float, float]:  # fmt: skip
        legs = _LEG_CACHES.take(key, hx.shape[0])
        try:
            return run_bayes_episode(
                p, table, site, rng, key, loops, hx, hy, grid.log_prior, grid.cell_index,
                grid.block_of_cell, nav._along_m, lines, spatial, float(nav.decorrelation_m),
                bool(agent.estimate_p_tx), float(nav.p_tx_dbm), lo, hi,
                float(agent.revisit_penalty), saturate, *legs, edges, edge_m, lazy,
            )  # fmt: skip
        finally:
            _LEG_CACHES.give(key, legs)

    return run


def compiled_runner(spec: EpisodeSpec) -> CompiledRunner | None:
    """The compiled episode loop of ``spec``'s navigator, or None if it has none (then the
    batch runs it on ``pyloop``). Only the built-in records themselves, not subclasses: a
    subclass may make another navigator."""
    agent = spec.agent
    if type(agent) is GradientAgent:
        g = agent
        return lambda p, table, site, rng: run_gradient_episode(
            p, table, site, rng, float(g.smoothing), float(g.hysteresis_db),
            int(g.settle_epochs),
        )  # fmt: skip
    if type(agent) is TexploreAgent:
        tx = agent
        bound = math.nan if tx.reward_bound_db is None else float(tx.reward_bound_db)
        horizon = sum(tx.gamma**d for d in range(int(tx.max_depth)))
        return lambda p, table, site, rng: run_texplore_episode(
            p, table, site, rng, int(tx.n_states), int(tx.n_trees), float(tx.sample_prob),
            float(tx.gamma), bound, float(horizon), int(tx.n_rollouts), int(tx.max_depth),
            float(tx.uct_lambda), int(tx.refit_every), int(tx.memory),
            float(tx.split_fraction), int(tx.min_leaf), stream_jumps(rng),
        )  # fmt: skip
    if type(agent) is BayesAgent:
        return _bayes_runner(spec, agent)
    return None
