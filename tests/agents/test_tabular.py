"""The paper's learner, checked by hand: Table 1 states, the Q update, ε-greedy."""

from __future__ import annotations

import numpy as np
import pytest

from rfseek.agents import AGENTS, TABLE1_EDGES_DBM, TabularAgent, make_agent
from rfseek.agents.tabular import epsilon_greedy, greedy_action, q_update, rss_state
from rfseek.errors import ConfigError

EDGES = np.asarray(TABLE1_EDGES_DBM)


@pytest.mark.parametrize(
    ("p_dbm", "state"),
    [
        (-10.0, 1),
        (-39.999, 1),
        (-40.0, 2),  # boundary goes to the better state
        (-45.0, 2),
        (-50.0, 2),
        (-50.001, 3),
        (-60.0, 3),
        (-95.0, 7),
        (-110.0, 8),
        (-120.0, 9),
        (-120.001, 10),
        (-300.0, 10),
    ],
)
def test_rss_state_matches_table1(p_dbm: float, state: int) -> None:
    assert rss_state(p_dbm, EDGES) + 1 == state


def test_q_update_matches_hand_computation() -> None:
    # Scripted rewards on a 10 × 8 table, α = 0.5, γ = 0.9.
    q = np.zeros((10, 8))
    steps = [  # (s, a, r, s', terminal)
        (5, 2, 3.0, 4, False),
        (4, 2, -1.0, 5, False),
        (5, 2, 2.0, 4, False),
        (4, 0, 4.0, 0, True),
    ]
    expected = np.zeros((10, 8))
    # 1: Q[5,2] = 0 + .5(3 + .9·0 − 0) = 1.5
    # 2: Q[4,2] = 0 + .5(−1 + .9·max Q[5] = 1.35 − 0) = 0.175
    # 3: Q[5,2] = 1.5 + .5(2 + .9·0.175 − 1.5) = 1.5 + .5·0.6575 = 1.82875
    # 4: Q[4,0] = 0 + .5(4 − 0) = 2 (terminal: no bootstrap)
    expected[5, 2] = 1.82875
    expected[4, 2] = 0.175
    expected[4, 0] = 2.0
    for s, a, r, s2, term in steps:
        q_update(q, s, a, r, s2, 0.5, 0.9, term)
    np.testing.assert_allclose(q, expected, rtol=0, atol=1e-12)


def test_greedy_action_breaks_ties_uniformly() -> None:
    rng = np.random.default_rng(0)
    row = np.array([0.0, 1.0, 0.5, 1.0, 1.0, -2.0, 0.0, 0.3])
    picks = np.array([greedy_action(row, rng) for _ in range(6000)])
    assert set(np.unique(picks)) == {1, 3, 4}
    counts = np.bincount(picks, minlength=8)[[1, 3, 4]]
    assert np.all(np.abs(counts / 6000 - 1 / 3) < 0.03)


def test_greedy_action_zero_table_is_not_always_east() -> None:
    rng = np.random.default_rng(1)
    picks = {greedy_action(np.zeros(8), rng) for _ in range(200)}
    assert picks == set(range(8))


def test_epsilon_greedy_explores_at_rate_epsilon() -> None:
    rng = np.random.default_rng(2)
    row = np.zeros(8)
    row[6] = 5.0
    picks = np.array([epsilon_greedy(row, 0.2, rng) for _ in range(20000)])
    # Greedy 0.8 + exploration landing on 6: 0.2/8.
    assert abs(np.mean(picks == 6) - (0.8 + 0.2 / 8)) < 0.01


def test_alpha_schedule_rises_with_signal() -> None:
    a = TabularAgent(learning_rate="varying", alpha_worst=0.1, alpha_best=1.0).alpha_by_state
    assert a[0] == pytest.approx(1.0) and a[-1] == pytest.approx(0.1)
    assert np.all(np.diff(a) < 0)
    assert np.all(TabularAgent(learning_rate="fixed", alpha=0.7).alpha_by_state == 0.7)


def test_make_agent_overrides_and_refuses_unknown() -> None:
    assert make_agent("q-fixed", alpha=1.0).alpha == 1.0
    assert AGENTS["single-state"].n_states == 1
    with pytest.raises(ConfigError, match="q-fixed"):
        make_agent("q-fixd")
    with pytest.raises(ConfigError, match="valid"):
        make_agent("q-fixed", alfa=1.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"epsilon": 1.5},
        {"gamma": float("nan")},
        {"alpha": -0.1},
        {"learning_rate": "adaptive"},
        {"state_edges_dbm": (-40.0, -50.0)},
        {"state_edges_dbm": (-40.0, -30.0, -60, -70, -80, -90, -100, -110, -120)},
    ],
)
def test_tabular_agent_refuses_bad_parameters(kwargs: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        TabularAgent(**kwargs)  # type: ignore[arg-type]
