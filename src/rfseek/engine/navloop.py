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

import math
from collections.abc import Callable

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.agents._compiled import (
    gradient_choose,
    gradient_observe,
    texplore_fit,
)
from rfseek.agents.gradient import GradientAgent
from rfseek.agents.texplore import TexploreAgent
from rfseek.agents.texplore_plan import uct_plan
from rfseek.agents.texplore_trees import N_ACTIONS
from rfseek.radio.site import Site

from .kernel import EpisodeParams, first_step, step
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
    scratch = np.empty((4, table.shape[1]))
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
) -> tuple[float, bool, int, float, int, float, float]:
    """One episode of ``texplore`` (``TexploreNavigator``), as ``run_python_episode``.

    ``reward_bound_db`` NaN: R_b from the model's range of rewards times ``horizon``
    (Σ_(d<D) γ^d, computed by the caller as ``TexploreNavigator.reward_bound`` does).
    """
    scratch = np.empty((4, table.shape[1]))
    window = np.empty(p.n_samples)
    x_exp = np.zeros((memory, 2), dtype=np.int64)
    r_exp = np.zeros(memory)
    ds_exp = np.zeros(memory, dtype=np.int64)
    member = np.zeros((memory, n_trees), dtype=np.bool_)
    n_exp = 0
    reward_model = np.zeros((n_states, N_ACTIONS))
    next_cdf = np.zeros((n_states, N_ACTIONS, n_states))
    for s0 in range(n_states):  # the stay model: reward 0, the state does not change
        for a0 in range(N_ACTIONS):
            for k in range(s0, n_states):
                next_cdf[s0, a0, k] = 1.0
    since_fit = 0
    s_model = 0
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
                for i in range(memory - 1):
                    x_exp[i, 0] = x_exp[i + 1, 0]
                    x_exp[i, 1] = x_exp[i + 1, 1]
                    r_exp[i] = r_exp[i + 1]
                    ds_exp[i] = ds_exp[i + 1]
                    member[i] = member[i + 1]
                n_exp -= 1
            x_exp[n_exp, 0] = s_model
            x_exp[n_exp, 1] = a
            r_exp[n_exp] = reward
            ds_exp[n_exp] = s_next - s_model
            for j in range(n_trees):
                member[n_exp, j] = rng.random() < sample_prob
            n_exp += 1
            since_fit += 1
            if since_fit >= refit_every:
                since_fit = 0
                texplore_fit(
                    x_exp, r_exp, ds_exp, member, n_exp, n_states, min_leaf, split_fraction,
                    rng, reward_model, next_cdf,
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
        q = uct_plan(
            reward_model, next_cdf, s_model, n_rollouts, max_depth, gamma, bound, uct_lambda,
            rng,
        )  # fmt: skip
        top = q.max() - 1e-12
        n_best = 0
        for k in range(N_ACTIONS):
            if q[k] >= top:
                n_best += 1
        pick = 0 if n_best == 1 else int(rng.integers(0, n_best))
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
            float(tx.split_fraction), int(tx.min_leaf),
        )  # fmt: skip
    return None
