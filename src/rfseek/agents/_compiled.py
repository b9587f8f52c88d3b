"""Compiled per-epoch work of the model-based navigators (``gradient``, ``texplore``).

The Python navigators (``agents/gradient.py``, ``agents/texplore.py``) are the readable
reference and serve single traced episodes, plugins and the map-free variants; these numba
functions (``nogil``) do the same arithmetic on the same draws, in the same order, on state
arrays, so that ``engine/navloop.py`` runs a whole episode of such a navigator without the
GIL and a batch runs on threads like the tabular learners. ``tests/engine/test_navloop.py``
holds each pair to identical episodes, field by field, bit for bit.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.world.distance import feasible_moves, heading_flight
from rfseek.world.geometry import N_HEADINGS

from .texplore_trees import _grow_tree

__all__ = [
    "G_FALLING",
    "G_HEADING",
    "G_HOLD",
    "G_TREND",
    "feasible_moves",
    "gradient_choose",
    "gradient_observe",
    "heading_free",
    "texplore_fit",
]

# The gradient climber's state vector (float64 (4,)): heading, trend [dB], hold, falling.
G_HEADING, G_TREND, G_HOLD, G_FALLING = 0, 1, 2, 3


# -- gradient ---------------------------------------------------------------------------


@nb.njit(cache=True, nogil=True)
def gradient_observe(
    state: npt.NDArray[np.float64],
    heading_flown: int,
    reward_db: float,
    first: bool,
    smoothing: float,
    hysteresis_db: float,
) -> None:
    """``GradientNavigator.observe`` on the state vector (the position is the loop's)."""
    state[G_HEADING] = heading_flown
    if first:
        return
    trend = (1.0 - smoothing) * state[G_TREND] + smoothing * reward_db
    state[G_TREND] = trend
    if state[G_HOLD] > 0:
        state[G_HOLD] -= 1.0
        state[G_TREND] = 0.0
        state[G_FALLING] = 0.0
        return
    state[G_FALLING] = 1.0 if trend < -hysteresis_db else 0.0


@nb.njit(cache=True, nogil=True)
def heading_free(
    walls: npt.NDArray[np.bool_],
    cell_m: float,
    x_m: float,
    y_m: float,
    step_m: float,
    stop_rule: bool,
    stop_margin_m: float,
    a: int,
) -> bool:
    """Heading ``a`` is feasible from (x_m, y_m) (``world.distance.heading_flight``)."""
    return heading_flight(walls, cell_m, x_m, y_m, step_m, stop_rule, stop_margin_m, a)[0]


@nb.njit(cache=True, nogil=True)
def _free(
    known: npt.NDArray[np.int8],
    walls: npt.NDArray[np.bool_],
    cell_m: float,
    x_m: float,
    y_m: float,
    step_m: float,
    stop_rule: bool,
    stop_margin_m: float,
    a: int,
) -> bool:
    """``heading_free``, tested once per heading and point (``known`` (8,): −1 untested)."""
    if known[a] < 0:
        known[a] = heading_free(walls, cell_m, x_m, y_m, step_m, stop_rule, stop_margin_m, a)
    return known[a] == 1


@nb.njit(cache=True, nogil=True)
def _turn_option(
    heading: int,
    turn: int,
    known: npt.NDArray[np.int8],
    walls: npt.NDArray[np.bool_],
    cell_m: float,
    x_m: float,
    y_m: float,
    step_m: float,
    stop_rule: bool,
    stop_margin_m: float,
    rng: np.random.Generator,
) -> int:
    """A feasible heading ``turn`` steps either side (drawn if both), or −1 if neither."""
    left = (heading + turn) % N_HEADINGS
    right = (heading - turn) % N_HEADINGS
    n = 0
    first = -1
    if _free(known, walls, cell_m, x_m, y_m, step_m, stop_rule, stop_margin_m, left):
        first = left
        n += 1
    if right != left and _free(
        known, walls, cell_m, x_m, y_m, step_m, stop_rule, stop_margin_m, right
    ):
        if n == 0:
            first = right
        n += 1
    if n == 0:
        return -1
    pick = int(rng.integers(0, n))
    if pick == 0:
        return first
    return right


@nb.njit(cache=True, nogil=True)
def gradient_choose(
    state: npt.NDArray[np.float64],
    walls: npt.NDArray[np.bool_],
    cell_m: float,
    x_m: float,
    y_m: float,
    step_m: float,
    stop_rule: bool,
    stop_margin_m: float,
    settle_epochs: int,
    rng: np.random.Generator,
) -> int:
    """``GradientNavigator.choose`` from (x_m, y_m) [m]; each heading's feasibility is tested
    only when the decision needs it (the same decision and draws as testing all eight)."""
    known = np.full(N_HEADINGS, -1, dtype=np.int8)
    heading = int(state[G_HEADING])
    any_free = _free(known, walls, cell_m, x_m, y_m, step_m, stop_rule, stop_margin_m, heading)
    for a in range(N_HEADINGS):
        if any_free:
            break
        any_free = _free(known, walls, cell_m, x_m, y_m, step_m, stop_rule, stop_margin_m, a)
    if not any_free:
        return int(rng.integers(0, N_HEADINGS))
    if state[G_FALLING] != 0.0:
        state[G_FALLING] = 0.0
        state[G_TREND] = 0.0
        state[G_HOLD] = settle_epochs
        for turn in (2, 3, 4):  # agents/gradient.py TURN_STEPS
            option = _turn_option(
                heading, turn, known, walls, cell_m, x_m, y_m, step_m, stop_rule,
                stop_margin_m, rng,
            )  # fmt: skip
            if option >= 0:
                return option
    if _free(known, walls, cell_m, x_m, y_m, step_m, stop_rule, stop_margin_m, heading):
        return heading
    for turn in range(1, N_HEADINGS // 2 + 1):
        option = _turn_option(
            heading, turn, known, walls, cell_m, x_m, y_m, step_m, stop_rule, stop_margin_m,
            rng,
        )  # fmt: skip
        if option >= 0:
            return option
    return -1  # pragma: no cover - some heading is feasible


# -- texplore ---------------------------------------------------------------------------


@nb.njit(cache=True, nogil=True)
def _tree_stats(
    x: npt.NDArray[np.int64],
    y: npt.NDArray[np.float64],
    rows: npt.NDArray[np.int64],
    n_rows: int,
    count: npt.NDArray[np.float64],
    total: npt.NDArray[np.float64],
    squares: npt.NDArray[np.float64],
) -> None:
    """``fit_tree_table``'s per-(s, a) count, Σ y and Σ y² (S, A) over ``rows[:n_rows]``,
    summed in row order (as ``np.bincount``), into ``count``, ``total``, ``squares``."""
    count[...] = 0.0
    total[...] = 0.0
    squares[...] = 0.0
    for i in range(n_rows):
        k = rows[i]
        s, a = x[k, 0], x[k, 1]
        count[s, a] += 1.0
        total[s, a] += y[k]
        squares[s, a] += y[k] * y[k]


@nb.njit(cache=True, nogil=True)
def texplore_fit(
    x: npt.NDArray[np.int64],
    r: npt.NDArray[np.float64],
    ds: npt.NDArray[np.int64],
    member: npt.NDArray[np.bool_],
    n_exp: int,
    n_states: int,
    min_leaf: int,
    split_fraction: float,
    rng: np.random.Generator,
    reward_out: npt.NDArray[np.float64],
    next_cdf_out: npt.NDArray[np.float64],
) -> None:
    """``TexploreNavigator.fit`` over the first ``n_exp`` experiences (oldest first): the
    ensemble's mean reward (S, 8) and cumulative next-state distribution (S, 8, S)."""
    n_trees = member.shape[1]
    n_actions = reward_out.shape[1]
    reward = np.zeros((n_states, n_actions))
    prob = np.zeros((n_states, n_actions, n_states))
    rows = np.empty(n_exp, dtype=np.int64)
    ds_f = np.empty(n_exp)
    for i in range(n_exp):
        ds_f[i] = ds[i]
    span = 2 * n_states - 1
    count = np.empty((n_states, n_actions))  # one tree's sample statistics, reused
    total = np.empty((n_states, n_actions))
    squares = np.empty((n_states, n_actions))
    mean = np.empty((n_states, n_actions))  # _grow_tree writes every (s, a)
    leaf = np.empty((n_states, n_actions), dtype=np.int64)
    for j in range(n_trees):
        n_rows = 0
        for i in range(n_exp):  # the tree's rows, without a branch on a coin flip
            rows[n_rows] = i
            n_rows += int(member[i, j])
        _tree_stats(x, r, rows, n_rows, count, total, squares)
        _grow_tree(count, total, squares, min_leaf, split_fraction, rng, mean, leaf)
        reward += mean
        if n_states == 1:
            for a in range(n_actions):
                prob[0, a, 0] += 1.0
            continue
        _tree_stats(x, ds_f, rows, n_rows, count, total, squares)
        _grow_tree(count, total, squares, min_leaf, split_fraction, rng, mean, leaf)
        # TexploreNavigator._leaf_distribution: each leaf's empirical s' − s, applied at s.
        n_leaves = 0
        for s in range(n_states):
            for a in range(n_actions):
                n_leaves = max(n_leaves, leaf[s, a] + 1)
        hist = np.zeros((n_leaves, span))
        for i in range(n_rows):
            k = rows[i]
            hist[leaf[x[k, 0], x[k, 1]], ds[k] + n_states - 1] += 1.0
        counts = np.zeros(n_leaves)
        for lf in range(n_leaves):
            c = 0.0
            for d in range(span):
                c += hist[lf, d]
            counts[lf] = c
        for lf in range(n_leaves):
            if counts[lf] > 0:
                for d in range(span):
                    hist[lf, d] = hist[lf, d] / counts[lf]
            else:
                for d in range(span):
                    hist[lf, d] = 0.0
        out = np.zeros((n_states, n_actions, n_states))
        for s in range(n_states):
            for a in range(n_actions):
                lf = leaf[s, a]
                if counts[lf] == 0:
                    out[s, a, s] = 1.0
                    continue
                for d in range(span):
                    target = min(max(s + d - (n_states - 1), 0), n_states - 1)
                    out[s, a, target] += hist[lf, d]
        prob += out
    for s in range(n_states):
        for a in range(n_actions):
            reward_out[s, a] = reward[s, a] / n_trees
            c = 0.0
            for k in range(n_states):
                c += prob[s, a, k] / n_trees
                next_cdf_out[s, a, k] = c
            next_cdf_out[s, a, n_states - 1] = 1.0
