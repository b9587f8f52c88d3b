"""The paper's tabular learners (Algorithm 1) and the random walk, as compiled functions.

State (Table 1 of the paper): s = 1 if P̄ > −40 dBm, s = 10 if P̄ < −120 dBm, else 10 dB bins;
a value on the boundary of two bins goes to the better (lower) state. Kernels use 0-based
state indices (index = s − 1). Q-learning (Watkins):

    Q(s,a) ← Q(s,a) + α·[r + γ·max_a' Q(s',a') − Q(s,a)],   r = P̄_k − P̄_(k−1) [dB]

with ε-greedy choice, ties broken uniformly at random, and α fixed or a linear function of s'.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rfseek._compiled import uncounted_inline
from rfseek.draws import draw_index
from rfseek.errors import ConfigError, check_choice, check_finite

N_ACTIONS = 8
TABLE1_EDGES_DBM = (-40.0, -50.0, -60.0, -70.0, -80.0, -90.0, -100.0, -110.0, -120.0)
LEARNING_RATES = ("fixed", "varying")
STATE_SPACES = ("table1", "single")

# Agent kinds understood by the episode kernel.
KIND_Q = 0
KIND_RANDOM_WALK = 1


@dataclass(frozen=True)
class TabularAgent:
    """Parameters of a tabular navigator (the paper's learners and the random-walk floor).

    Args:
        kind: ``q`` (Q-learning) or ``random-walk`` (uniform heading each epoch, no learning).
        states: ``table1`` (10 RSS states, Table 1) or ``single`` (one state: Q is 1 × 8).
        epsilon: exploration probability of ε-greedy [-] (0.002, *assumed*, tuned).
        gamma: discount factor γ [-] (0.35, *assumed*, tuned).
        learning_rate: ``fixed`` (α = ``alpha``) or ``varying`` (α follows the state s').
        alpha: the fixed learning rate [-] (0.5 in the paper's text, 1 in its Fig. 4b).
        alpha_worst: the varying schedule's α at s' = 10 [-] (0.04, *assumed*, tuned).
        alpha_best: its α at s' = 1 [-] (0.035, *assumed*, tuned); the schedule is linear in
            s' from ``alpha_worst`` at s' = 10 to ``alpha_best`` at s' = 1 (the paper's is not
            given). ε, γ and the schedule are the calibration study's round 5 (README,
            "Calibration study"; docs/model.md §4.2): a rounded point of the Optuna plateau,
            faster than the old 0.1 → 0.2, ε 0.1, γ 0.9 in 3 of its 6 cells on fresh seeds
            (Holm p < 0.05) and slower in none. ε and γ are shared by every tabular learner.
        state_edges_dbm: the nine bin edges of Table 1, descending [dBm].
    """

    kind: str = "q"
    states: str = "table1"
    epsilon: float = 0.002
    gamma: float = 0.35
    learning_rate: str = "varying"
    alpha: float = 0.5
    alpha_worst: float = 0.04
    alpha_best: float = 0.035
    state_edges_dbm: tuple[float, ...] = TABLE1_EDGES_DBM

    def __post_init__(self) -> None:
        check_choice("agent kind", self.kind, ("q", "random-walk"))
        check_choice("states", self.states, STATE_SPACES)
        check_choice("learning_rate", self.learning_rate, LEARNING_RATES)
        for name in ("epsilon", "gamma", "alpha", "alpha_worst", "alpha_best"):
            value = check_finite(name, getattr(self, name))
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"{name} must lie in [0, 1], got {value!r}")
        edges = tuple(float(e) for e in self.state_edges_dbm)
        if len(edges) != len(TABLE1_EDGES_DBM) or any(
            not np.isfinite(e) or e <= f for e, f in itertools.pairwise(edges)
        ):
            raise ConfigError(
                f"state_edges_dbm must be {len(TABLE1_EDGES_DBM)} finite, strictly "
                f"descending values [dBm] (Table 1: {TABLE1_EDGES_DBM}), got {edges!r}"
            )

    @property
    def label(self) -> str:
        """Short name: the registry name this record corresponds to."""
        if self.kind == "random-walk":
            return "random-walk"
        if self.states == "single":
            return "single-state"
        return "q-varying" if self.learning_rate == "varying" else f"q-fixed(α={self.alpha:g})"

    @property
    def kind_code(self) -> int:
        """Integer kind for the kernel."""
        return KIND_Q if self.kind == "q" else KIND_RANDOM_WALK

    @property
    def n_states(self) -> int:
        """Rows of the Q-table."""
        return 1 if self.states == "single" else len(TABLE1_EDGES_DBM) + 1

    @property
    def alpha_by_state(self) -> npt.NDArray[np.float64]:
        """α for each Table 1 state of the new reading s' = 1..10 (index s' − 1)."""
        n = len(TABLE1_EDGES_DBM) + 1
        if self.learning_rate == "fixed":
            return np.full(n, self.alpha)
        return np.linspace(self.alpha_best, self.alpha_worst, n)

    @property
    def edges(self) -> npt.NDArray[np.float64]:
        """Table 1 edges as an array [dBm]."""
        return np.asarray(self.state_edges_dbm, dtype=np.float64)


@uncounted_inline
def rss_state(p_dbm: float, edges: npt.NDArray[np.float64]) -> int:
    """0-based Table 1 state of an averaged RSS [dBm]: 0 iff P̄ > edges[0]; boundaries go up."""
    if p_dbm > edges[0]:
        return 0
    s = 1
    for k in range(1, edges.shape[0]):
        if p_dbm < edges[k]:
            s += 1
    return s


@uncounted_inline
def greedy_action(q_row: npt.NDArray[np.float64], rng: np.random.Generator) -> int:
    """argmax of one Q-table row, ties broken uniformly at random."""
    best = q_row[0]
    count = 0
    for a in range(q_row.shape[0]):
        if q_row[a] > best:
            best = q_row[a]
    for a in range(q_row.shape[0]):
        if q_row[a] == best:
            count += 1
    pick = draw_index(rng, count)
    for a in range(q_row.shape[0]):
        if q_row[a] == best:
            if pick == 0:
                return a
            pick -= 1
    return 0  # unreachable


@uncounted_inline
def epsilon_greedy(q_row: npt.NDArray[np.float64], epsilon: float, rng: np.random.Generator) -> int:
    """ε-greedy: a uniform heading with probability ε, else the greedy one."""
    if rng.random() < epsilon:
        return draw_index(rng, q_row.shape[0])
    return greedy_action(q_row, rng)


@uncounted_inline
def q_update(
    q: npt.NDArray[np.float64],
    s: int,
    a: int,
    reward: float,
    s_next: int,
    alpha: float,
    gamma: float,
    terminal: bool,
) -> float:
    """One Q-learning update in place; returns the TD error. No bootstrap from a terminal."""
    target = reward
    if not terminal:
        best = q[s_next, 0]
        for b in range(1, q.shape[1]):
            best = max(best, q[s_next, b])
        target += gamma * best
    td = target - q[s, a]
    q[s, a] += alpha * td
    return td
