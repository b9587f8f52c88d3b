"""The environments' step, compiled: the engine's epoch kernel plus the episode bookkeeping.

``env_epoch`` is one environment step exactly as the body of ``rfseek.engine.run_episode``'s
loop does it: ``epoch`` (obstacle rule, flight, samples, average), the clock, the Table 1
state, the reward P̄' − P̄, termination at the source and truncation at T_max. ``first_epoch``
is the episode's random first epoch, as ``run_episode`` starts. ``step_batch`` loops both over
the sub-environments of the vector env in one compiled call. None of them holds physics of its
own: every flight and every RSS sample comes from ``rfseek.engine.kernel.epoch``.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import numpy.typing as npt

from rfseek.agents.tabular import rss_state
from rfseek.engine.kernel import (
    N_HEADINGS,
    TIME_EPS_S,
    EpisodeParams,
    epoch,
    reached_source,
)

__all__ = ["env_epoch", "first_epoch", "step_batch"]


@nb.njit(cache=True, nogil=True)
def env_epoch(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    rng: np.random.Generator,
    scratch: npt.NDArray[np.float64],
    x: float,
    y: float,
    t_s: float,
    mean_dbm: float,
    chosen: int,
    samples_out: npt.NDArray[np.float64],
) -> tuple[float, float, int, float, int, float, float, int, float, bool, bool]:
    """One step from (x, y) at t_s, last average ``mean_dbm`` [dBm], with the chosen heading.

    Returns (x' [m], y' [m], heading flown, metres flown, re-draws, new average P̄' [dBm],
    t' [s], state s' (0-based Table 1), reward P̄' − P̄ [dB], terminated, truncated).
    """
    x1, y1, a, flown, redraws, mean, min_d2 = epoch(
        p, table, rng, scratch, x, y, t_s, chosen, samples_out
    )
    t1 = t_s + p.window_s
    s = rss_state(mean, p.state_edges_dbm)
    terminated = reached_source(p, s, min_d2)
    truncated = (not terminated) and t1 >= p.t_max_s - TIME_EPS_S
    return x1, y1, a, flown, redraws, mean, t1, s, mean - mean_dbm, terminated, truncated


@nb.njit(cache=True, nogil=True)
def first_epoch(
    p: EpisodeParams,
    table: npt.NDArray[np.float64],
    rng: np.random.Generator,
    scratch: npt.NDArray[np.float64],
    samples_out: npt.NDArray[np.float64],
) -> tuple[int, float, float, int, float, int, float, float, int, bool]:
    """The random first epoch from the start (MODEL.md §4), drawn as ``run_episode`` draws it.

    Returns (heading chosen, x' [m], y' [m], heading flown, metres flown, re-draws,
    P̄ [dBm], t' [s], state s (0-based), reached the source).
    """
    chosen = int(rng.integers(0, N_HEADINGS))
    x1, y1, a, flown, redraws, mean, t1, s, _, reached, _ = env_epoch(
        p, table, rng, scratch, p.start_x_m, p.start_y_m, 0.0, 0.0, chosen, samples_out
    )
    return chosen, x1, y1, a, flown, redraws, mean, t1, s, reached


@nb.njit(cache=True, nogil=True)
def step_batch(
    p: EpisodeParams,
    tables: npt.NDArray[np.float64],
    rngs: list[np.random.Generator],
    scratch: npt.NDArray[np.float64],
    actions: npt.NDArray[np.int64],
    active: npt.NDArray[np.bool_],
    restart: npt.NDArray[np.bool_],
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    t_s: npt.NDArray[np.float64],
    mean_dbm: npt.NDArray[np.float64],
    state: npt.NDArray[np.int64],
    samples: npt.NDArray[np.float64],
    chosen_out: npt.NDArray[np.int64],
    heading_flown: npt.NDArray[np.int64],
    flown_m: npt.NDArray[np.float64],
    redraws: npt.NDArray[np.int64],
    reward: npt.NDArray[np.float64],
    terminated: npt.NDArray[np.bool_],
    truncated: npt.NDArray[np.bool_],
    reached: npt.NDArray[np.bool_],
) -> None:
    """One step of every sub-environment, in place (arrays of shape (n_envs,) unless stated).

    ``tables`` (n_envs, 4, M) and ``rngs`` (a typed List of n_envs Generators) are each
    sub-environment's fading field and episode generator. Sub-environments not ``active`` are
    left untouched (their outputs too). Where ``restart`` is set the
    sub-environment starts its new episode with the random first epoch (its action is
    ignored; reward 0, neither terminated nor truncated); elsewhere it flies ``actions``.
    ``samples`` (n_envs, n) receives each epoch's RSS samples [dBm]; ``scratch`` is (4, M).
    """
    for i in range(actions.shape[0]):
        if not active[i]:
            continue
        if restart[i]:
            c, x1, y1, a, fl, rd, mean, t1, s, hit = first_epoch(
                p, tables[i], rngs[i], scratch, samples[i]
            )
            r, term, trunc = 0.0, False, False
        else:
            c = actions[i]
            x1, y1, a, fl, rd, mean, t1, s, r, term, trunc = env_epoch(
                p, tables[i], rngs[i], scratch, x[i], y[i], t_s[i], mean_dbm[i], c, samples[i]
            )
            hit = term
        x[i] = x1
        y[i] = y1
        t_s[i] = t1
        mean_dbm[i] = mean
        state[i] = s
        chosen_out[i] = c
        heading_flown[i] = a
        flown_m[i] = fl
        redraws[i] = rd
        reward[i] = r
        terminated[i] = term
        truncated[i] = trunc
        reached[i] = hit
