"""The episode loop for Python navigators, on the same compiled epoch kernel.

It mirrors ``kernel.run_episode`` step for step — the random first epoch, the obstacle rule,
the window average, Table 1 state, reward, termination and truncation — so a navigator here
and a learner in the kernel fly the same world with the same draws.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from rfseek.agents.base import EpochResult, Navigator, PythonAgent
from rfseek.radio.site import Site

from .kernel import (
    LOG_COLUMNS,
    N_HEADINGS,
    EpisodeOutcome,
    EpisodeParams,
    Epoch,
    FirstEpoch,
    episode_scratch,
    first_step,
    step,
)
from .spec import EpisodeSpec


def run_python_episode(
    spec: EpisodeSpec,
    agent: PythonAgent,
    params: EpisodeParams,
    table: npt.NDArray[np.float64],
    site: Site | None,
    rng: np.random.Generator,
    log: npt.NDArray[np.float64] | None = None,
    samples_out: npt.NDArray[np.float64] | None = None,
) -> tuple[EpisodeOutcome, Navigator]:
    """One episode of a Python navigator; returns its outcome (``kernel.EpisodeOutcome``, as
    the compiled loop's) and the navigator (for its final Q-table or belief)."""
    nav = agent.navigator(spec.navigator_view, rng)
    n = params.n_samples
    scratch = episode_scratch(table)
    window = np.empty(n)
    first = FirstEpoch._make(first_step(params, table, site, rng, scratch, window))
    chosen, x, y, t = first.heading_chosen, first.x_m, first.y_m, first.time_s
    a, flown, redraws, mean, s = (
        first.heading_flown, first.flown_m, first.redraws, first.rss_avg_dbm, first.state
    )  # fmt: skip
    terminated, truncated = first.terminated, first.truncated
    state1_t = t if s == 0 else math.nan
    reward = 0.0
    epochs, metres, total_redraws = 0, 0.0, 0
    while True:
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
        nav.observe(result, rng)
        if terminated or truncated:
            break
        chosen = int(nav.choose(rng))
        if not 0 <= chosen < N_HEADINGS:
            raise ValueError(f"navigator {agent.label!r} chose heading {chosen}, not in 0..7")
        e = Epoch._make(step(params, table, site, rng, scratch, x, y, t, mean, chosen, window))
        x, y, t, a, flown, redraws = e.x_m, e.y_m, e.time_s, e.heading_flown, e.flown_m, e.redraws
        mean, s, reward = e.rss_avg_dbm, e.state, e.reward_db
        terminated, truncated = e.terminated, e.truncated
        if s == 0 and math.isnan(state1_t):
            state1_t = t
    final = math.hypot(x - params.source_x_m, y - params.source_y_m)
    assert log is None or log.shape[1] == len(LOG_COLUMNS)
    outcome = EpisodeOutcome(t, terminated, epochs, metres, total_redraws, final, state1_t)
    return outcome, nav
