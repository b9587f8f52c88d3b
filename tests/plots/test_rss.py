"""The RSS trace figure on a floor: walls, NLOS, shadowing, the walls left, lost samples."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
from matplotlib.patches import Rectangle

from rfseek.plots.rss import SpeedTrace, rss_trace_figure
from rfseek.radio.sensing import LineTrace

N = 400


def _panel(*, floor: bool, sensitivity_dbm: float | None = None) -> SpeedTrace:
    t = np.arange(N) / 100.0
    x = 10.0 + 2.0 * t
    d = 50.0 - 2.0 * t
    fading = 5.0 * np.sin(7.0 * t)
    pathloss = 80.0 + 0.2 * (50.0 - d)
    trace = LineTrace(
        sample_index=np.arange(N, dtype=np.int64), times_s=t, x_m=x, y_m=np.zeros(N),
        distance_m=d, pathloss_db=pathloss, fading_db=fading, rss_dbm=-pathloss + fading,
    )  # fmt: skip
    if not floor:
        return SpeedTrace(2.0, 16.0, trace, sensitivity_dbm=sensitivity_dbm)
    in_wall = (t > 1.0) & (t < 1.1) | (t > 2.5) & (t < 2.55)
    walls = np.where(t < 1.05, 2, np.where(t < 2.5, 1, 0)).astype(np.int64)
    return SpeedTrace(
        2.0, 16.0, trace, in_wall=in_wall, walls_crossed=walls, los=walls == 0,
        shadowing_db=0.5 * np.cos(t), sensitivity_dbm=sensitivity_dbm,
    )  # fmt: skip


def _labels(fig) -> list[str]:
    (legend,) = fig.legends
    return [text.get_text() for text in legend.get_texts()]


def test_rss_trace_figure_on_a_floor_marks_walls_nlos_shadowing_and_lost_samples() -> None:
    fig = rss_trace_figure([_panel(floor=True, sensitivity_dbm=-82.0)], p_tx_dbm=0.0)
    labels = _labels(fig)
    for label in (
        "wall crossed", "NLOS (a wall between UAV and source)", "mean without its shadowing",
        "walls to the source (right axis)", "receiver sensitivity -82 dBm",
        "RSS, lost (below the sensitivity)", "RSS, received",
    ):  # fmt: skip
        assert label in labels, labels
    ax, twin = fig.axes[0], fig.axes[1]
    # Two wall entries, one NLOS band (t < 2.5 s), the staircase on the right axis.
    walls = [line for line in ax.get_lines() if line.get_linestyle() == ":" and
             len(line.get_xdata()) == 2]  # fmt: skip
    assert len(walls) == 2
    bands = [p for p in twin.patches if isinstance(p, Rectangle)]  # behind the staircase
    assert len(bands) == 1
    (stairs,) = twin.get_lines()
    np.testing.assert_array_equal(stairs.get_ydata(), _panel(floor=True).walls_crossed)
    # The lost samples are exactly those below the sensitivity.
    received = next(line for line in ax.get_lines() if line.get_label() == "RSS, received")
    lost = np.isnan(np.asarray(received.get_ydata(), dtype=float))
    np.testing.assert_array_equal(lost, _panel(floor=True).trace.rss_dbm < -82.0)
    assert 0 < lost.sum() < N


def test_rss_trace_figure_without_a_floor_draws_what_it_always_drew() -> None:
    fig = rss_trace_figure([_panel(floor=False)], p_tx_dbm=0.0)
    assert _labels(fig) == [
        "RSS", "P_tx − PL(d) (no fading)", "deepest fade (dB below the dashed line)",
    ]  # fmt: skip
    assert len(fig.axes) == 1  # no walls-to-source axis
