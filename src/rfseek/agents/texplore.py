"""A TEXPLORE-style model-based learner (Hester & Stone 2013), beyond the paper's Q-learning.

TEXPLORE learns a model of the task from experience and plans over it:

- Model: an ensemble of ``n_trees`` randomized regression trees over the input (s, a)
  (s: the Table 1 state, or always 0 in the single-state mode of the paper's Fig. 4c; a: the
  heading flown). Each experience (s, a, r, s') goes into each tree's sample set with
  probability ``sample_prob`` (bagging), and each node splits on the best of a random subset
  (``split_fraction``) of the candidate tests ``a == v`` and ``s ≤ t``, by reduction of squared
  error. One tree per output: the reward r = P̄_k − P̄_(k−1) [dB] (leaf mean) and the state
  change s' − s (leaf distribution, as TEXPLORE predicts relative changes). The ensemble's
  model is the average of its trees. Trees are refit from their sample sets every
  ``refit_every`` epochs, over the most recent ``memory`` experiences (the reward of a
  heading changes as the UAV moves, so old experience is forgotten; *assumed*).
- Planning: UCT (Kocsis & Szepesvári 2006) over the learned model from the current state,
  ``n_rollouts`` rollouts of depth ``max_depth`` each epoch, with values and counts per
  (depth, state, action) and the UCB bonus 2·R_b·√(ln N(s)/N(s, a)), R_b the range of the
  returns under the model (or ``reward_bound_db``); returns discounted by γ and backed up as
  λ-returns. The navigator flies the heading with the best planned value (ties drawn at
  random).

The trees are in ``texplore_trees``, the planner in ``texplore_plan``; this module holds the
parameters and the navigator and re-exports both.

Defaults follow the authors' code where it gives them (5 trees, each sample to each tree with
probability 0.55, γ = 0.99); the rest (R_b, rollouts, depth, λ, refits, memory, split
fraction) are *assumed*, chosen to keep an epoch cheap.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from rfseek.draws import stream_jumps
from rfseek.errors import ConfigError, check_choice, check_positive

from .base import EpochResult, Navigator
from .tabular import TABLE1_EDGES_DBM
from .texplore_plan import ucb_table, uct_plan, uct_plan_with
from .texplore_trees import N_ACTIONS, TreeTable, fit_tree_table

if TYPE_CHECKING:
    from .view import NavigatorView

__all__ = ["TexploreAgent", "TexploreNavigator", "TreeTable", "fit_tree_table", "uct_plan"]

N_TABLE1 = len(TABLE1_EDGES_DBM) + 1
STATE_MODES = ("single", "table1")


@dataclass(frozen=True)
class TexploreAgent:
    """Parameters of the TEXPLORE-style learner (``texplore``, ``texplore-table1``).

    Args:
        states: ``single`` (one state, the paper's Fig. 4c setting) or ``table1`` (10 states).
        n_trees: trees in the model ensemble (5, the authors' default).
        sample_prob: probability that an experience goes to each tree (0.55, the authors').
        gamma: discount factor γ of the planner (0.99, the authors').
        reward_bound_db: R_b of the UCB bonus [dB]; None (default): the range of the
            returns under the current model, (max r̂ − min r̂)·Σ_(d<D) γ^d, as UCB1 assumes
            returns scaled to [0, 1] (a fixed R_b of 1 dB leaves UCT stuck on early luck).
        n_rollouts: UCT rollouts per epoch (*assumed*).
        max_depth: rollout depth [epochs] (*assumed*).
        uct_lambda: λ of the planner's λ-return backups (*assumed*).
        refit_every: epochs between refits of the trees (*assumed*).
        memory: most recent experiences the trees are fit on (*assumed*).
        split_fraction: fraction of the candidate splits each node considers (*assumed*).
        min_leaf: fewest samples in a leaf (*assumed*).
    """

    states: str = "single"
    n_trees: int = 5
    sample_prob: float = 0.55
    gamma: float = 0.99
    reward_bound_db: float | None = None
    n_rollouts: int = 100
    max_depth: int = 10
    uct_lambda: float = 0.05
    refit_every: int = 10
    memory: int = 300
    split_fraction: float = 0.6
    min_leaf: int = 2

    def __post_init__(self) -> None:
        check_choice("states", self.states, STATE_MODES)
        for name in ("n_trees", "n_rollouts", "max_depth", "refit_every", "memory", "min_leaf"):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < 1:
                raise ConfigError(f"{name} must be an integer >= 1, got {value!r}")
        if not 0.0 <= self.uct_lambda <= 1.0:
            raise ConfigError(f"uct_lambda must lie in [0, 1], got {self.uct_lambda!r}")
        for name in ("sample_prob", "split_fraction"):
            value = getattr(self, name)
            if not 0.0 < value <= 1.0:
                raise ConfigError(f"{name} must lie in (0, 1], got {value!r}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ConfigError(f"gamma must lie in [0, 1], got {self.gamma!r}")
        if self.reward_bound_db is not None:
            check_positive("reward_bound_db", self.reward_bound_db, "dB")

    @property
    def label(self) -> str:
        """Short name: the registry name."""
        return "texplore" if self.states == "single" else "texplore-table1"

    @property
    def n_states(self) -> int:
        """States of the learned model."""
        return 1 if self.states == "single" else N_TABLE1

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> TexploreNavigator:
        """A fresh learner with an empty model."""
        return TexploreNavigator(self)


class TexploreNavigator(Navigator):
    """One episode of TEXPLORE: the experience, the trees' sample sets and the model."""

    def __init__(self, params: TexploreAgent) -> None:
        self.params = params
        n_states = params.n_states
        self.s = 0
        self.x: list[tuple[int, int]] = []  # (state, action) of each experience
        self.r: list[float] = []  # reward [dB]
        self.ds: list[int] = []  # state change s' − s
        self.member: list[npt.NDArray[np.bool_]] = []  # (n_trees,) per experience
        self.reward = np.zeros((n_states, N_ACTIONS))
        self.next_cdf = np.zeros((n_states, N_ACTIONS, n_states))
        self._stay_model()
        self.since_fit = 0
        self._bonus = ucb_table(int(params.n_rollouts))  # the planner's UCB table, per episode

    def _stay_model(self) -> None:
        """The model before any experience: reward 0, the state does not change."""
        n = self.params.n_states
        self.next_cdf[...] = (np.arange(n)[None, :] >= np.arange(n)[:, None])[:, None, :]

    def _state(self, result: EpochResult) -> int:
        return 0 if self.params.states == "single" else int(result.state)

    def observe(self, result: EpochResult, rng: np.random.Generator) -> None:
        """Record the experience; refit the trees every ``refit_every`` epochs."""
        s_next = self._state(result)
        if not result.first:
            p = self.params
            self.x.append((self.s, int(result.heading_flown)))
            self.r.append(float(result.reward_db))
            self.ds.append(s_next - self.s)
            self.member.append(rng.random(p.n_trees) < p.sample_prob)
            if len(self.r) > p.memory:
                del self.x[0], self.r[0], self.ds[0], self.member[0]
            self.since_fit += 1
            if self.since_fit >= p.refit_every:
                self.fit(rng)
        self.s = s_next

    def fit(self, rng: np.random.Generator) -> None:
        """Refit every tree on its sample set; the model is the trees' average."""
        p = self.params
        n_states = p.n_states
        self.since_fit = 0
        x = np.asarray(self.x, dtype=np.int64).reshape(-1, 2)
        r = np.asarray(self.r, dtype=np.float64)
        ds = np.asarray(self.ds, dtype=np.int64)
        member = np.asarray(self.member, dtype=np.bool_).reshape(-1, p.n_trees)
        reward = np.zeros((n_states, N_ACTIONS))
        prob = np.zeros((n_states, N_ACTIONS, n_states))
        states = np.arange(n_states)
        for j in range(p.n_trees):
            rows = np.flatnonzero(member[:, j])
            xj = x[rows]
            reward += fit_tree_table(
                xj, r[rows], n_states, min_leaf=p.min_leaf, split_fraction=p.split_fraction,
                rng=rng,
            ).mean  # fmt: skip
            if n_states == 1:
                prob[..., 0] += 1.0
                continue
            leaf = fit_tree_table(
                xj, ds[rows].astype(np.float64), n_states, min_leaf=p.min_leaf,
                split_fraction=p.split_fraction, rng=rng,
            ).leaf  # fmt: skip
            prob += self._leaf_distribution(xj, ds[rows], leaf, states)
        self.reward = reward / p.n_trees
        self.next_cdf = np.cumsum(prob / p.n_trees, axis=2)
        self.next_cdf[..., -1] = 1.0

    def _leaf_distribution(
        self,
        x: npt.NDArray[np.int64],
        ds: npt.NDArray[np.int64],
        leaf: npt.NDArray[np.int64],
        states: npt.NDArray[np.int64],
    ) -> npt.NDArray[np.float64]:
        """(S, A, S) next-state distribution: each leaf's empirical s' − s, applied at s."""
        n_states = states.shape[0]
        span = 2 * n_states - 1  # s' − s ∈ [−(S − 1), S − 1]
        n_leaves = int(leaf.max()) + 1
        hist = np.zeros((n_leaves, span))
        if x.shape[0]:
            np.add.at(hist, (leaf[x[:, 0], x[:, 1]], ds + n_states - 1), 1.0)
        counts = hist.sum(axis=1, keepdims=True)
        hist = np.divide(hist, counts, out=np.zeros_like(hist), where=counts > 0)
        out = np.zeros((n_states, N_ACTIONS, n_states))
        s_idx = states[:, None, None]
        a_idx = np.arange(N_ACTIONS)[None, :, None]
        change = np.arange(span)[None, None, :]
        target = np.clip(s_idx + change - (n_states - 1), 0, n_states - 1)
        shape = (n_states, N_ACTIONS, span)
        np.add.at(
            out,
            (np.broadcast_to(s_idx, shape), np.broadcast_to(a_idx, shape), target),
            hist[leaf],  # (S, A, span)
        )
        empty = counts[leaf, 0] == 0  # (S, A): no experience in the leaf: stay
        out[empty] = 0.0
        ss, aa = np.nonzero(empty)
        out[ss, aa, ss] = 1.0
        return out

    def reward_bound(self) -> float:
        """R_b of the UCB bonus: the parameter, or the model's range of returns [dB]."""
        p = self.params
        if p.reward_bound_db is not None:
            return float(p.reward_bound_db)
        horizon = sum(p.gamma**d for d in range(int(p.max_depth)))
        return max(float(self.reward.max() - self.reward.min()) * horizon, 1e-9)

    def choose(self, rng: np.random.Generator) -> int:
        """The heading with the best value planned by UCT over the learned model."""
        p = self.params
        q = uct_plan_with(
            self.reward, self.next_cdf, self.s, int(p.n_rollouts), int(p.max_depth),
            float(p.gamma), self.reward_bound(), float(p.uct_lambda), rng, self._bonus,
            stream_jumps(rng),
        )  # fmt: skip
        best = np.flatnonzero(q >= q.max() - 1e-12)
        return int(best[0] if best.shape[0] == 1 else rng.choice(best))
