"""The episode loop for Python navigators, on the same compiled epoch kernel.

It mirrors ``kernel.run_episode`` step for step — the random first epoch, the obstacle rule,
the window average, Table 1 state, reward, termination and truncation — so a navigator here
and a learner in the kernel fly the same world with the same draws.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from rfseek.agents.base import EpochResult, PythonAgent
from rfseek.agents.tabular import rss_state

from .kernel import LOG_COLUMNS, N_HEADINGS, TIME_EPS_S, EpisodeParams, epoch, reached_source
from .spec import EpisodeSpec


def run_python_episode(
    spec: EpisodeSpec,
    agent: PythonAgent,
    params: EpisodeParams,
    table: npt.NDArray[np.float64],
    rng: np.random.Generator,
    log: npt.NDArray[np.float64] | None = None,
    samples_out: npt.NDArray[np.float64] | None = None,
) -> tuple[tuple[float, bool, int, float, int, float], npt.NDArray[np.float64] | None]:
    """One episode of a Python navigator; returns the kernel's outcome tuple and its Q-table."""
    nav = agent.navigator(spec, rng)
    n = params.n_samples
    scratch = np.empty((4, table.shape[1]))
    window = np.empty(n)
    x, y, t = params.start_x_m, params.start_y_m, 0.0
    chosen = int(rng.integers(0, N_HEADINGS))
    epochs, metres, total_redraws = 0, 0.0, 0
    mean_prev = math.nan
    terminated = False
    while True:
        x, y, a, flown, redraws, mean, min_d2 = epoch(
            params, table, rng, scratch, x, y, t, chosen, window
        )
        t += params.window_s
        s = rss_state(mean, params.state_edges_dbm)
        reward = 0.0 if epochs == 0 else mean - mean_prev
        terminated = reached_source(params, s, min_d2)
        if log is not None and epochs < log.shape[0]:
            log[epochs] = (t, x, y, chosen, a, redraws, flown, mean, s + 1, reward, math.nan)
        if samples_out is not None and samples_out.shape[0] >= (epochs + 1) * n:
            samples_out[epochs * n : (epochs + 1) * n] = window
        result = EpochResult(
            time_s=t, x_m=x, y_m=y, heading_chosen=chosen, heading_flown=int(a),
            flown_m=flown, redraws=int(redraws), rss_avg_dbm=mean, state=int(s),
            reward_db=reward, samples_dbm=window.copy(), first=epochs == 0,
        )  # fmt: skip
        epochs += 1
        metres += flown
        total_redraws += redraws
        mean_prev = mean
        nav.observe(result, rng)
        if terminated or t >= params.t_max_s - TIME_EPS_S:
            break
        chosen = int(nav.choose(rng))
        if not 0 <= chosen < N_HEADINGS:
            raise ValueError(f"navigator {agent.label!r} chose heading {chosen}, not in 0..7")
    final = math.hypot(x - params.source_x_m, y - params.source_y_m)
    assert log is None or log.shape[1] == len(LOG_COLUMNS)
    return (t, terminated, epochs, metres, total_redraws, final), nav.q_table()
