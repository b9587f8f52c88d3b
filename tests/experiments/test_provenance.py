"""Provenance rows of a reproduction's report: where each setting comes from."""

from __future__ import annotations

from rfseek.experiments.presets import paper_preset, preset
from rfseek.experiments.provenance import setting_rows


def test_setting_rows_paper_preset_cites_the_paper() -> None:
    rows = {row.key: row for row in setting_rows(paper_preset())}
    assert rows["episode.success"].source.startswith("paper")
    assert rows["episode.success"].paper is None


def test_setting_rows_a_value_other_than_the_papers_is_not_labelled_paper() -> None:
    rows = {row.key: row for row in setting_rows(preset("realistic"))}
    success = rows["episode.success"]
    assert success.value == "radius"
    assert success.paper == "state"
    assert not success.source.startswith("paper")
    assert not rows["channel.pathloss"].source.startswith("paper")
