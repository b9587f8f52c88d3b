"""TEXPLORE's planner: UCT(λ) over the learned model (see ``rfseek.agents.texplore``)."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import numpy.typing as npt

__all__ = ["MAX_TABLE_ROLLOUTS", "ucb_table", "uct_plan", "uct_plan_with"]


MAX_TABLE_ROLLOUTS = 1024  # up to this many rollouts the UCB bonus is read from a table


@nb.njit(cache=True, nogil=True)
def ucb_table(n_rollouts: int) -> npt.NDArray[np.float64]:
    """((n + 1)·(n + 1),) √(ln N / n) at [N·(n + 1) + n], for the counts 1 ≤ n ≤ N ≤
    ``n_rollouts`` a planner can reach (the same value ``uct_plan`` would compute); empty
    above ``MAX_TABLE_ROLLOUTS`` (then the planner computes it)."""
    if n_rollouts > MAX_TABLE_ROLLOUTS:
        return np.empty(0)
    size = n_rollouts + 1
    table = np.zeros(size * size)
    for big in range(1, size):
        log_n = math.log(float(big))
        for small in range(1, big + 1):
            table[big * size + small] = math.sqrt(log_n / float(small))
    return table


@nb.njit(cache=True, nogil=True)
def uct_plan(
    reward: npt.NDArray[np.float64],
    next_cdf: npt.NDArray[np.float64],
    s0: int,
    n_rollouts: int,
    max_depth: int,
    gamma: float,
    reward_bound: float,
    lam: float,
    rng: np.random.Generator,
) -> npt.NDArray[np.float64]:
    """UCT over a learned model; returns the planned values Q(s0, ·) (8,).

    ``reward`` (S, A): expected reward; ``next_cdf`` (S, A, S): cumulative next-state
    distribution. Values and counts are kept per (depth, state, action); an untried action
    is tried first (drawn at random among the untried), then the UCB rule
    Q + 2·R_b·√(ln N(s)/N(s, a)). Values are backed up with λ-returns (UCT(λ), as in
    TEXPLORE's planner): the rollout's return from the next node mixed, with weight 1 − λ,
    with that node's best value so far, which removes most of the bias from early rollouts.
    """
    return uct_plan_with(
        reward, next_cdf, s0, n_rollouts, max_depth, gamma, reward_bound, lam, rng,
        ucb_table(n_rollouts),
    )  # fmt: skip


@nb.njit(cache=True, nogil=True)
def uct_plan_with(
    reward: npt.NDArray[np.float64],
    next_cdf: npt.NDArray[np.float64],
    s0: int,
    n_rollouts: int,
    max_depth: int,
    gamma: float,
    reward_bound: float,
    lam: float,
    rng: np.random.Generator,
    bonus: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]:
    """``uct_plan`` with its UCB table ``bonus`` (``ucb_table(n_rollouts)``), built once
    per episode by the callers that plan every epoch: the same values and draws."""
    n_states, n_actions = reward.shape
    q = np.zeros((max_depth, n_states, n_actions))
    n_sa = np.zeros((max_depth, n_states, n_actions))
    n_s = np.zeros((max_depth, n_states))
    n_tried = np.zeros((max_depth, n_states), dtype=np.int64)
    path_s = np.empty(max_depth, dtype=np.int64)
    path_a = np.empty(max_depth, dtype=np.int64)
    path_r = np.empty(max_depth)
    u = np.empty(n_actions)
    scale = 2.0 * reward_bound
    size = n_rollouts + 1
    tabled = bonus.shape[0] == size * size
    for _ in range(n_rollouts):
        s = s0
        for d in range(max_depth):
            untried = n_actions - n_tried[d, s]
            if untried > 0:
                pick = rng.integers(0, untried)
                chosen = 0
                for a in range(n_actions):
                    if n_sa[d, s, a] == 0.0:
                        if pick == 0:
                            chosen = a
                            break
                        pick -= 1
                n_tried[d, s] += 1
            else:
                if tabled:
                    row = int(n_s[d, s]) * size
                    for a in range(n_actions):
                        u[a] = q[d, s, a] + scale * bonus[row + int(n_sa[d, s, a])]
                else:
                    log_n = math.log(n_s[d, s])
                    for a in range(n_actions):
                        u[a] = q[d, s, a] + scale * math.sqrt(log_n / n_sa[d, s, a])
                best = -math.inf
                chosen = 0
                for a in range(n_actions):
                    if u[a] > best:
                        best = u[a]
                        chosen = a
            path_s[d] = s
            path_a[d] = chosen
            path_r[d] = reward[s, chosen]
            u01 = rng.random()
            s_next = n_states - 1
            for k in range(n_states):
                if u01 < next_cdf[s, chosen, k]:
                    s_next = k
                    break
            s = s_next
        ret = 0.0
        for d in range(max_depth - 1, -1, -1):
            if d < max_depth - 1:
                # λ-return: the rollout's return mixed with the next node's best value.
                s1 = path_s[d + 1]
                best_next = -math.inf
                for a in range(n_actions):
                    if n_sa[d + 1, s1, a] > 0.0:
                        best_next = max(best_next, q[d + 1, s1, a])
                if best_next > -math.inf:
                    ret = lam * ret + (1.0 - lam) * best_next
            ret = path_r[d] + gamma * ret
            s, a = path_s[d], path_a[d]
            n_s[d, s] += 1.0
            n_sa[d, s, a] += 1.0
            q[d, s, a] += (ret - q[d, s, a]) / n_sa[d, s, a]
    return q[0, s0].copy()
