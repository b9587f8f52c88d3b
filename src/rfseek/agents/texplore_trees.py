"""TEXPLORE's model: randomized regression trees over (state, heading), read out as tables.

See ``rfseek.agents.texplore`` for the learner that fits them; the trees are grown by a
compiled kernel on per-(s, a) sample statistics.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.draws import draw_index

__all__ = ["N_ACTIONS", "TreeTable", "fit_tree_table"]

N_ACTIONS = 8


class TreeTable(NamedTuple):
    """One fitted tree read out on every (s, a).

    Attributes:
        mean: (S, 8) the tree's prediction (its leaf mean) at every input.
        leaf: (S, 8) the leaf each input falls in (to read other statistics of the leaves).
    """

    mean: npt.NDArray[np.float64]
    leaf: npt.NDArray[np.int64]


@nb.njit(cache=True, nogil=True)
def _grow_tree(
    count: npt.NDArray[np.float64],
    total: npt.NDArray[np.float64],
    squares: npt.NDArray[np.float64],
    min_leaf: int,
    fraction: float,
    rng: np.random.Generator,
    mean_out: npt.NDArray[np.float64],
    leaf_out: npt.NDArray[np.int64],
) -> None:
    """Grow one randomized regression tree on per-(s, a) sample statistics (S, A).

    Tests depend on (s, a) only, so a node is a region of the (s, a) grid and its samples
    are those of its cells: ``count``, ``total`` and ``squares`` hold each cell's number of
    samples, Σ y and Σ y². Candidate tests: ``s <= v`` and ``a == v`` that put samples on
    both sides; a node tries a random ``fraction`` of them and takes the largest reduction
    of squared error whose sides keep ``min_leaf`` samples each. Writes each input's leaf
    mean (0 where a leaf has no samples) and leaf id.
    """
    n_states, n_actions = count.shape
    n_tests = n_states - 1 + n_actions
    regions = np.zeros((2 * n_states * n_actions + 2, n_states, n_actions), dtype=np.bool_)
    regions[0] = True
    top = 1
    n_leaves = 0
    tests = np.empty(n_tests, dtype=np.int64)
    region = np.empty((n_states, n_actions), dtype=np.bool_)  # the node popped, copied
    by_state = np.empty((n_states, 3))  # the node's samples per state: count, Σ y, Σ y²
    by_action = np.empty((n_actions, 3))
    while top > 0:
        top -= 1
        region[...] = regions[top]
        n = 0.0
        t = 0.0
        q = 0.0
        by_state[...] = 0.0
        by_action[...] = 0.0
        for s in range(n_states):
            for a in range(n_actions):
                if region[s, a]:
                    n += count[s, a]
                    t += total[s, a]
                    q += squares[s, a]
                    by_state[s, 0] += count[s, a]
                    by_state[s, 1] += total[s, a]
                    by_state[s, 2] += squares[s, a]
                    by_action[a, 0] += count[s, a]
                    by_action[a, 1] += total[s, a]
                    by_action[a, 2] += squares[s, a]
        best_gain = 1e-12
        best_test = -1
        if n >= 2 * min_leaf:
            k = 0
            for v in range(n_tests):  # v < S − 1: s <= v; else a == v − (S − 1)
                if v < n_states - 1:
                    inside = 0.0
                    for s in range(v + 1):
                        inside += by_state[s, 0]
                else:
                    inside = by_action[v - (n_states - 1), 0]
                if inside > 0.0 and inside < n:
                    tests[k] = v
                    k += 1
            n_try = min(k, max(1, math.ceil(fraction * k)))
            sse = q - t * t / n
            for i in range(n_try):  # partial Fisher–Yates: n_try distinct tests
                j = i + draw_index(rng, k - i)
                tests[i], tests[j] = tests[j], tests[i]
                v = tests[i]
                c_in = 0.0
                t_in = 0.0
                q_in = 0.0
                if v < n_states - 1:
                    for s in range(v + 1):
                        c_in += by_state[s, 0]
                        t_in += by_state[s, 1]
                        q_in += by_state[s, 2]
                else:
                    a = v - (n_states - 1)
                    c_in, t_in, q_in = by_action[a, 0], by_action[a, 1], by_action[a, 2]
                c_out = n - c_in
                if c_in < min_leaf or c_out < min_leaf:
                    continue
                t_out = t - t_in
                split_sse = q_in - t_in * t_in / c_in + (q - q_in) - t_out * t_out / c_out
                if sse - split_sse > best_gain:
                    best_gain = sse - split_sse
                    best_test = v
        if best_test < 0:
            value = t / n if n > 0.0 else 0.0
            for s in range(n_states):
                for a in range(n_actions):
                    if region[s, a]:
                        mean_out[s, a] = value
                        leaf_out[s, a] = n_leaves
            n_leaves += 1
            continue
        for s in range(n_states):
            for a in range(n_actions):
                if best_test < n_states - 1:
                    passes = s <= best_test
                else:
                    passes = a == best_test - (n_states - 1)
                regions[top, s, a] = region[s, a] and not passes
                regions[top + 1, s, a] = region[s, a] and passes
        top += 2


def fit_tree_table(
    x: npt.NDArray[np.int64],
    y: npt.NDArray[np.float64],
    n_states: int,
    *,
    min_leaf: int,
    split_fraction: float,
    rng: np.random.Generator,
) -> TreeTable:
    """Fit one randomized regression tree to (x, y) and read it out on every (s, a).

    ``x`` (n, 2) int: (state, action); ``y`` (n,). Returns (leaf mean (S, 8), leaf id (S, 8)):
    the tree's prediction at every input, and which leaf each input falls in (so that a
    caller can read other statistics of the same leaves). An empty sample set is one leaf
    predicting 0.
    """
    shape = (n_states, N_ACTIONS)
    flat = x[:, 0] * N_ACTIONS + x[:, 1] if x.shape[0] else np.empty(0, dtype=np.int64)
    size = n_states * N_ACTIONS
    count = np.bincount(flat, minlength=size).astype(np.float64).reshape(shape)
    total = np.asarray(np.bincount(flat, weights=y, minlength=size), np.float64).reshape(shape)
    squares = np.asarray(np.bincount(flat, weights=y * y, minlength=size), np.float64)
    squares = squares.reshape(shape)
    mean = np.zeros(shape)
    leaf = np.zeros(shape, dtype=np.int64)
    _grow_tree(count, total, squares, int(min_leaf), float(split_fraction), rng, mean, leaf)
    return TreeTable(mean=mean, leaf=leaf)
