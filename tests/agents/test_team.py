"""Independent copies of single-UAV navigators as a team (agents/team.py)."""

from __future__ import annotations

import numpy as np

from rfseek.agents import AGENTS
from rfseek.agents.team import IndependentTeam, pick_reading
from rfseek.agents.team_base import TeamAgent, TeamEpochResult
from rfseek.engine import EpisodeSpec
from rfseek.engine.team import TeamSpec, run_mission
from rfseek.world import builtin_map

TOY = builtin_map("toy")


def _result(rss: list[list[float]], found: list[bool], found_by: list[int] | None = None,
            first: bool = False) -> TeamEpochResult:  # fmt: skip
    k = len(rss)
    r = len(rss[0])
    return TeamEpochResult(
        time_s=1.0, x_m=np.ones(k), y_m=np.ones(k), heading_chosen=np.zeros(k, dtype=np.int64),
        heading_flown=np.zeros(k, dtype=np.int64), flown_m=np.ones(k),
        rss_avg_dbm=np.array(rss, dtype=np.float64), samples_dbm=np.zeros((k, r, 2)),
        found=np.array(found), first=first,
        found_by=None if found_by is None else np.array(found_by, dtype=np.int64),
    )  # fmt: skip


def test_independent_team_is_a_team_agent() -> None:
    team = IndependentTeam(AGENTS["q-varying"])
    assert isinstance(team, TeamAgent)
    assert team.label == AGENTS["q-varying"].label


def test_pick_reading_follows_the_strongest_source_not_yet_found() -> None:
    result = _result([[-50.0, -60.0, -70.0], [-80.0, -60.0, -90.0]], [True, False, False])
    assert pick_reading(result, 0) == 1  # source 0 (−50 dBm) is found already
    assert pick_reading(result, 1) == 1
    every = _result([[-50.0, -60.0]], [True, True])
    assert pick_reading(every, 0) == 0
    summed = _result([[-55.0]], [False, False])
    assert pick_reading(summed, 0) == 0


def test_tabular_copies_learn_each_on_their_own_q_table() -> None:
    spec = EpisodeSpec(plan=TOY, agent=AGENTS["q-varying"])
    view = TeamSpec(episode=spec, n_uavs=2).view
    nav = IndependentTeam(AGENTS["q-varying"]).team_navigator(view, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    nav.observe(_result([[-80.0], [-80.0]], [False], [-1], first=True), rng)
    nav.choose(rng)
    nav.observe(_result([[-70.0], [-90.0]], [False], [-1]), rng)
    q = nav.q_tables()  # type: ignore[attr-defined]
    assert q.shape == (2, 10, 8)
    assert q[0].max() > 0.0 and q[0].min() == 0.0  # +10 dB for UAV 1
    assert q[1].min() < 0.0 and q[1].max() == 0.0  # −10 dB for UAV 2


def test_tabular_copy_does_not_bootstrap_after_finding_a_source() -> None:
    spec = EpisodeSpec(plan=TOY, agent=AGENTS["q-varying"])
    view = TeamSpec(episode=spec, n_uavs=1, n_sources=2).view
    nav = IndependentTeam(AGENTS["q-varying"]).team_navigator(view, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    nav.observe(_result([[-45.0, -90.0]], [False, False], [-1, -1], first=True), rng)
    nav.q_tables()[0][:, :] = 5.0  # type: ignore[attr-defined]
    nav.choose(rng)
    h = nav.rows  # type: ignore[attr-defined]
    nav.observe(_result([[-35.0, -90.0]], [True, False], [0, -1]), rng)
    q = nav.q_tables()[0]  # type: ignore[attr-defined]
    row = int(h[0])
    changed = q[row][q[row] != 5.0]
    alpha = AGENTS["q-varying"].alpha_by_state
    # Terminal: target = reward (10 dB), not reward + γ·5.
    assert changed.size == 1
    assert changed[0] == 5.0 + alpha[0] * (10.0 - 5.0)
    # Then it follows the other source, from its reading (−90 dBm: Table 1's s = 6).
    assert nav.state[0] == 5  # type: ignore[attr-defined]
    assert nav.mean[0] == -90.0  # type: ignore[attr-defined]


def test_python_copies_each_fly_from_their_own_start() -> None:
    spec = EpisodeSpec(plan=TOY, agent=AGENTS["gradient"], t_max_s=120.0)
    team = TeamSpec(episode=spec, n_uavs=3)
    out, trace = run_mission(team, 0, 0, trace=True)
    assert trace is not None
    np.testing.assert_array_equal(trace.uav_m[0], np.array(team.starts))
    assert len(set(team.starts)) == 3
    assert np.all(out.metres_flown > 0.0)
