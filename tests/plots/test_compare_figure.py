"""The comparison figure: long navigator labels (a plugin's spec, a policy's path) fit."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

from rfseek.engine.summary import Summary
from rfseek.plots.compare import LEGEND_LABEL_CHARS, compare_figure, legend_label
from rfseek.plots.style import save_figure


@dataclass(frozen=True)
class _Cell:
    map_name: str
    agent: str
    speed_mps: float
    summary: Summary
    censored_median_ratio: float


def _summary() -> Summary:
    return Summary(
        n=10, successes=9, success_rate=0.9, success_ci_low=0.6, success_ci_high=0.98,
        mean_time_s=50.0, mean_time_ci_low_s=40.0, mean_time_ci_high_s=60.0,
        median_time_s=48.0, median_time_ci_low_s=40.0, median_time_ci_high_s=70.0,
        oracle_time_s=20.0, mean_ratio=2.5, median_ratio=2.4, mean_metres_flown=50.0,
        mean_redraws=3.0,
    )  # fmt: skip


def test_legend_label_keeps_short_labels_and_the_end_of_long_ones() -> None:
    assert legend_label("q-varying") == "q-varying"
    long = "sb3-tmp-pytest-of-root-pytest-12-sb3-cli0-policies-dqn-toy.zip"
    shown = legend_label(long)
    assert len(shown) == LEGEND_LABEL_CHARS
    assert shown.startswith("…") and shown.endswith("dqn-toy.zip")


def test_compare_figure_with_a_64_character_label_draws_without_warnings(tmp_path) -> None:
    long = "sb3-" + "x" * 49 + "-1a2b3c4d"  # a plugin label at its 64-character limit
    cells = [
        _Cell("toy", agent, v, _summary(), 2.4) for agent in (long, "gradient") for v in (1.0, 2.0)
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # constrained layout collapsing the axes warns
        written = save_figure(compare_figure(cells), tmp_path / "compare.png", pdf=False)
    assert all(p.stat().st_size > 0 for p in written)
