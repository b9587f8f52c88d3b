"""RSS against time for several UAV speeds: the paper's Fig. 2 (``rfseek rss-trace``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from rfseek.plots.style import FONT_SIZE_PT, new_figure, style_axes
from rfseek.radio.sensing import LineTrace

__all__ = ["SpeedTrace", "rss_trace_figure"]

RSS_COLOR = "#1f5fa8"
PATHLOSS_COLOR = "#222222"
FADE_COLOR = "#c0392b"
WALL_COLOR = "#8e5a2b"


@dataclass(frozen=True)
class SpeedTrace:
    """One panel: a trace flown at ``speed_mps`` [m/s] with maximum Doppler ``doppler_hz``."""

    speed_mps: float
    doppler_hz: float
    trace: LineTrace
    # (n,) True where the sample lies in a wall cell (a trace on a floor); None without a floor.
    in_wall: npt.NDArray[np.bool_] | None = None


def rss_trace_figure(
    panels: Sequence[SpeedTrace],
    *,
    p_tx_dbm: float,
    title: str | None = None,
    panel_height_in: float = 2.0,
) -> Figure:
    """Stacked panels (one per speed, shared axes) of RSS [dBm] against time [s].

    Each panel draws the sampled RSS, the path-loss line P_tx − PL(d) it fades around, and
    marks the deepest fade with its depth below that line.
    """
    fig = new_figure(7.0, 0.9 + panel_height_in * max(1, len(panels)))
    axes = fig.subplots(len(panels), 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    for ax, panel in zip(axes, panels, strict=True):
        tr = panel.trace
        ax.plot(tr.times_s, tr.rss_dbm, color=RSS_COLOR, lw=0.7, label="RSS")
        on_site = panel.in_wall is not None
        ax.plot(
            tr.times_s,
            p_tx_dbm - tr.pathloss_db,
            color=PATHLOSS_COLOR,
            lw=1.3,
            ls="--",
            path_effects=[patheffects.withStroke(linewidth=2.8, foreground="white")],
            label="mean: P_tx − PL(d), walls, shadowing (no fading)"
            if on_site
            else "P_tx − PL(d) (no fading)",
        )
        if panel.in_wall is not None:
            _mark_walls(ax, tr.times_s, panel.in_wall)
        k = int(np.argmin(tr.fading_db))
        ax.plot(
            tr.times_s[k],
            tr.rss_dbm[k],
            "^",
            color=FADE_COLOR,
            ms=5,
            label="deepest fade (dB below the dashed line)",
        )
        ax.annotate(
            f"{tr.fading_db[k]:.1f} dB".replace("-", "\u2212"),
            (tr.times_s[k], tr.rss_dbm[k]),
            xytext=(6, -4),
            textcoords="offset points",
            color=FADE_COLOR,
            fontsize=FONT_SIZE_PT,
        )
        ax.text(
            0.01,
            0.96,
            f"v = {panel.speed_mps:g} m/s   (f_d = {panel.doppler_hz:.1f} Hz)",
            transform=ax.transAxes,
            va="top",
            fontsize=FONT_SIZE_PT + 1,
            fontweight="bold",
            bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1.5},
        )
        ax.set_ylabel("RSS [dBm]")
        ax.grid(True, color="#dddddd", lw=0.6)
        ax.set_axisbelow(True)
        style_axes(ax)
    handles, labels = axes[0].get_legend_handles_labels()
    for ax in axes[1:]:  # a label only some panels have (the walls crossed)
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncols=3, fontsize=FONT_SIZE_PT)
    axes[-1].set_xlabel("time [s]")
    style_axes(axes[-1])
    lo = min(float(np.min(p.trace.rss_dbm)) for p in panels)
    hi = max(float(np.max(p.trace.rss_dbm)) for p in panels)
    axes[0].set_ylim(lo - 6.0, hi + 0.12 * (hi - lo) + 3.0)  # room for the marks and labels
    t = np.concatenate([p.trace.times_s for p in panels])
    axes[0].set_xlim(float(t.min()), float(t.max()))
    if title:
        fig.suptitle(title, fontsize=FONT_SIZE_PT + 1.5)
    return fig


def _mark_walls(ax: Axes, times_s: npt.NDArray[np.float64], in_wall: npt.NDArray[np.bool_]) -> None:
    """A vertical line where the line enters a wall (the first sample of each run in a wall)."""
    entries = np.flatnonzero(in_wall & ~np.concatenate([[False], in_wall[:-1]]))
    for n, k in enumerate(entries):
        ax.axvline(
            float(times_s[k]), color=WALL_COLOR, lw=0.9, ls=":",
            label="wall crossed" if n == 0 else None,
        )  # fmt: skip
