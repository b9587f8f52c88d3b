"""The team navigator protocol's records (agents/team_base.py)."""

from __future__ import annotations

import pytest

from rfseek.agents.tabular import TabularAgent
from rfseek.agents.team_base import SOURCE_MOTIONS, TeamView
from rfseek.engine.spec import EpisodeSpec
from rfseek.world import builtin_map


def _view(
    n_uavs: int, n_sources: int = 1, per_source: bool = True, motion: str = "still"
) -> TeamView:
    nav = EpisodeSpec(plan=builtin_map("toy"), agent=TabularAgent()).navigator_view
    return TeamView(
        uavs=(nav,) * n_uavs,
        n_sources=n_sources,
        per_source=per_source,
        source_motion=motion,
        walk_speed_mps=None,
    )


def test_team_view_counts_uavs_and_readings() -> None:
    assert _view(3, 2).n_uavs == 3
    assert _view(3, 2).n_readings == 2
    assert _view(3, 2, per_source=False).n_readings == 1


@pytest.mark.parametrize(
    ("n_uavs", "n_sources", "motion", "match"),
    [(0, 1, "still", "at least one UAV"), (1, 0, "still", "n_sources"), (1, 1, "run", "motion")],
)
def test_team_view_refuses_an_impossible_team(
    n_uavs: int, n_sources: int, motion: str, match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        _view(n_uavs, n_sources, motion=motion)


def test_team_view_motions_are_the_issue_s_three() -> None:
    assert SOURCE_MOTIONS == ("still", "walk", "path")
