"""TEXPLORE's planner: UCT(λ) over the learned model (see ``rfseek.agents.texplore``)."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.draws import draw_index, skip_uniforms

from ._uct_lanes import N_LANES, first_max8_with, ucb_choice8

ZERO, ONE = np.uint64(0), np.uint64(1)

__all__ = [
    "MAX_TABLE_ROLLOUTS", "ucb_table", "uct_plan", "uct_plan_reference", "uct_plan_with",
]  # fmt: skip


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
    jumps: bool = False,
) -> npt.NDArray[np.float64]:
    """``uct_plan`` with its UCB table ``bonus`` (``ucb_table(n_rollouts)``), built once
    per episode by the callers that plan every epoch: the same values and draws as
    ``uct_plan_reference``, bit for bit, in less time. ``jumps``: ``stream_jumps(rng)``
    (``rfseek.draws``), then the uniforms whose values are not needed are skipped by a jump
    of the stream instead of drawn.

    What differs is bookkeeping only: counts are integers in flat arrays, the untried draw
    skips numba's one-element array (``draw_index``), and with one state (``texplore``)
    the rollouts after the first ``A`` — by then every action of every depth is tried, so
    they draw nothing but the transition's uniform, whose value one state does not need —
    run depth by depth along diagonals (``_one_state_rollouts``): the same updates of each
    node in the same order, several rollouts' backups in flight at once, and their
    (n_rollouts − A)·D uniforms skipped at once (``skip_uniforms``).
    """
    n_states, n_actions = reward.shape
    n_nodes = max_depth * n_states  # node (d, s) at d·S + s; its action a at node·A + a
    q = np.zeros(n_nodes * n_actions)
    visits = np.zeros(n_nodes * n_actions, dtype=np.int64)
    scale = 2.0 * reward_bound
    tabled = bonus.shape[0] == (n_rollouts + 1) * (n_rollouts + 1)
    # Values that stay far from overflow (no inf, so no NaN: what ``_one_state_rollouts``'s
    # argument needs): 8 actions, |r| and 2·R_b up to 1e100, 0 <= γ, λ <= 1.
    tame = n_actions == N_LANES and abs(scale) <= 1e100 and 0.0 <= gamma <= 1.0
    tame = tame and 0.0 <= lam <= 1.0
    for a in range(n_actions):
        tame = tame and abs(reward[s0, a]) <= 1e100
    if n_states == 1 and tabled and tame:
        first = min(n_actions, n_rollouts)
        _one_state_first_rollouts(reward, first, max_depth, gamma, lam, rng, q, visits)
        if first < n_rollouts:
            _one_state_rollouts(reward, first, n_rollouts, max_depth, gamma, scale, lam,
                                bonus, q, visits)  # fmt: skip
            # Their transitions' uniforms, one per step, values not needed (the next state
            # is state 0 whatever they are), and no other draw among them.
            skip_uniforms(rng, (n_rollouts - first) * max_depth, jumps)
    else:
        node_visits = np.zeros(n_nodes, dtype=np.int64)
        _rollouts(reward, next_cdf, s0, n_rollouts, max_depth, gamma, lam, rng, scale, bonus,
                  tabled, q, visits, node_visits)  # fmt: skip
    out = np.empty(n_actions)
    for a in range(n_actions):
        out[a] = q[s0 * n_actions + a]
    return out


@nb.njit(cache=True, nogil=True)
def _rollouts(
    reward: npt.NDArray[np.float64],
    next_cdf: npt.NDArray[np.float64],
    s0: int,
    n_rollouts: int,
    max_depth: int,
    gamma: float,
    lam: float,
    rng: np.random.Generator,
    scale: float,
    bonus: npt.NDArray[np.float64],
    tabled: bool,
    q: npt.NDArray[np.float64],
    visits: npt.NDArray[np.int64],
    node_visits: npt.NDArray[np.int64],
) -> None:
    """The ``n_rollouts`` rollouts of ``uct_plan_reference``, one after the other, on the
    flat value ``q`` and count arrays, ``scale`` = 2·R_b (the same operations on the same
    values)."""
    n_states, n_actions = reward.shape
    s_u, a_u, size_u = np.uint64(n_states), np.uint64(n_actions), np.uint64(n_rollouts + 1)
    counts = visits.view(np.uint64)  # unsigned indices: no negative-index fix-ups
    node_counts = node_visits.view(np.uint64)
    path_node = np.empty(max_depth, dtype=np.uint64)
    path_i = np.empty(max_depth, dtype=np.uint64)
    path_r = np.empty(max_depth)
    mix = 1.0 - lam
    for _ in range(n_rollouts):
        s = np.uint64(s0)
        for d in range(max_depth):
            node = np.uint64(d) * s_u + s
            base = node * a_u
            untried = 0
            for a in range(n_actions):
                if counts[base + np.uint64(a)] == ZERO:
                    untried += 1
            chosen = ZERO
            if untried > 0:  # the pick-th untried action, drawn
                pick = draw_index(rng, untried)
                for a in range(n_actions):
                    if counts[base + np.uint64(a)] == ZERO:
                        if pick == 0:
                            chosen = np.uint64(a)
                            break
                        pick -= 1
            else:  # UCB: the first action of the largest Q + 2·R_b·√(ln N(s)/N(s, a))
                best = -math.inf
                if tabled:
                    row = node_counts[node] * size_u
                    for a in range(n_actions):
                        ia = base + np.uint64(a)
                        u = q[ia] + scale * bonus[row + counts[ia]]
                        if u > best:
                            best = u
                            chosen = np.uint64(a)
                else:
                    log_n = math.log(float(np.int64(node_counts[node])))
                    for a in range(n_actions):
                        ia = base + np.uint64(a)
                        u = q[ia] + scale * math.sqrt(log_n / float(np.int64(counts[ia])))
                        if u > best:
                            best = u
                            chosen = np.uint64(a)
            path_node[d] = node
            path_i[d] = base + chosen
            path_r[d] = reward[s, chosen]
            u01 = rng.random()
            s_next = s_u - ONE
            for k in range(n_states):
                if u01 < next_cdf[s, chosen, np.uint64(k)]:
                    s_next = np.uint64(k)
                    break
            s = s_next
        ret = 0.0
        for d in range(max_depth - 1, -1, -1):
            if d < max_depth - 1:  # λ-return: mixed with the next node's best value
                base1 = path_node[d + 1] * a_u
                best_next = -math.inf
                for a in range(n_actions):
                    ia = base1 + np.uint64(a)
                    if counts[ia] > ZERO:
                        best_next = max(best_next, q[ia])
                if best_next > -math.inf:
                    ret = lam * ret + mix * best_next
            ret = path_r[d] + gamma * ret
            i = path_i[d]
            node_counts[path_node[d]] += ONE
            c = counts[i] + ONE
            counts[i] = c
            q[i] += (ret - q[i]) / float(np.int64(c))


@nb.njit(cache=True, nogil=True)
def _one_state_first_rollouts(
    reward: npt.NDArray[np.float64],
    end: int,
    max_depth: int,
    gamma: float,
    lam: float,
    rng: np.random.Generator,
    q: npt.NDArray[np.float64],
    visits: npt.NDArray[np.int64],
) -> None:
    """Rollouts 0 .. ``end`` − 1 (``end`` <= A) of a one-state model: rollout r finds r
    actions tried at every depth, so it draws the one it tries among the A − r left (in
    index order, as the reference), and each tried action holds the value of its one visit:
    a depth's best value is the largest of the values it was given (the same maximum)."""
    n_actions = reward.shape[1]
    a_u = np.uint64(n_actions)
    mix = 1.0 - lam
    rewards = reward[0]
    counts = visits.view(np.uint64)
    left = np.empty((max_depth, n_actions), dtype=np.uint64)  # (D, A) the untried, in order
    for d in range(max_depth):
        for a in range(n_actions):
            left[d, a] = np.uint64(a)
    best = np.full(max_depth, -math.inf)  # (D,) the largest value given at each depth
    chosen = np.empty(max_depth, dtype=np.uint64)
    for r in range(end):
        n_left = n_actions - r
        for d in range(max_depth):
            pick = draw_index(rng, n_left)
            row = left[d]
            chosen[d] = row[pick]
            for j in range(pick, n_left - 1):
                row[j] = row[j + 1]
            rng.random()  # the transition's uniform, not needed
        ret = 0.0
        for d in range(max_depth - 1, -1, -1):
            if d < max_depth - 1:
                ret = lam * ret + mix * best[d + 1]
            c = chosen[d]
            ret = rewards[c] + gamma * ret
            i = np.uint64(d) * a_u + c
            counts[i] = ONE
            value = q[i] + (ret - q[i]) / 1.0
            q[i] = value
            best[d] = max(best[d], value)


@nb.njit(cache=True, nogil=True)
def _one_state_rollouts(
    reward: npt.NDArray[np.float64],
    begin: int,
    end: int,
    max_depth: int,
    gamma: float,
    scale: float,
    lam: float,
    bonus: npt.NDArray[np.float64],
    q: npt.NDArray[np.float64],
    visits: npt.NDArray[np.int64],
) -> None:
    """Rollouts ``begin`` .. ``end`` − 1 of a one-state model of 8 actions whose every
    (depth, action) is tried, the model and the bound far from overflow: the same node
    updates as rollout after rollout, in another order, without their draws (the caller
    skips them).

    With one state, rollout r's step at depth d (its UCB choice, then its backup) reads only
    depth d as rollout r − 1 left it, and the λ-return (return, best value) that its own
    depth d + 1 passed up; its choice no longer depends on a draw. So the steps run along
    the diagonals r + (D − 1 − d) = const, each after both steps it needs, each node's
    updates in rollout order; each step's transition uniform is the caller's to skip (its
    value is not needed: the next state is state 0 whatever it is). Without NaN a node's
    best value (a maximum) and the UCB choice (the first largest) do not depend on the
    order they are read in, so the 8 actions are read as one vector (``_uct_lanes``). The
    N(s) of depth d at rollout r's step is r. A diagonal's choices are all made before its
    updates (each reads and writes only its own depth).
    """
    size = end + 1
    mix = 1.0 - lam
    last = max_depth - 1
    up_ret = np.zeros(max_depth)  # (D,) what depth d + 1 of the same rollout passes to d
    up_best = np.zeros(max_depth)
    n_steps = end - begin
    n_u = np.uint64(N_LANES)
    size_u = np.uint64(size)
    counts = visits.view(np.uint64)
    rewards = reward[0]
    chosen_at = np.empty(max_depth, dtype=np.uint64)  # (D,) a diagonal's choices, by step
    for diagonal in range(n_steps + last):
        first, stop = max(0, diagonal - last), min(n_steps - 1, diagonal) + 1
        # Every choice of the diagonal first, then every update: a choice reads only its own
        # depth, which no other step of the diagonal writes, so the ten independent choices
        # overlap instead of each waiting behind the previous step's update.
        for k in range(first, stop):
            base = np.uint64(last - (diagonal - k)) * n_u
            row = np.uint64(begin + k) * size_u
            chosen_at[k - first] = ucb_choice8(q, counts, bonus, base, row, scale)
        for k in range(first, stop):  # k's order: depth d reads up_*[d] before d + 1 writes it
            d = last - (diagonal - k)
            base = np.uint64(d) * n_u
            chosen = chosen_at[k - first]
            if d == last:
                ret = rewards[chosen] + gamma * 0.0
            else:
                du = np.uint64(d)
                ret = rewards[chosen] + gamma * (lam * up_ret[du] + mix * up_best[du])
            i = base + chosen
            c = counts[i] + np.uint64(1)
            counts[i] = c
            value = q[i]
            value += (ret - value) / float(np.int64(c))
            if d > 0:
                du = np.uint64(d - 1)
                up_ret[du] = ret
                up_best[du] = first_max8_with(q, base, chosen, value)  # before the store
            q[i] = value


@nb.njit(cache=True, nogil=True)
def uct_plan_reference(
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
    """The planner as first written, one rollout after the other: the readable reference
    that ``uct_plan_with`` is held to (the same values, the same draws), with its UCB table
    ``bonus`` (``ucb_table(n_rollouts)``, or empty: the bonus computed)."""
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
