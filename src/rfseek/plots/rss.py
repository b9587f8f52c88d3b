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
LOST_COLOR = "#b0b0b0"
SENSITIVITY_COLOR = "#7b3294"
NLOS_COLOR = "#f0e6d8"


@dataclass(frozen=True)
class SpeedTrace:
    """One panel: a trace flown at ``speed_mps`` [m/s] with maximum Doppler ``doppler_hz``."""

    speed_mps: float
    doppler_hz: float
    trace: LineTrace
    # (n,) True where the sample lies in a wall cell (a trace on a floor); None without a floor.
    in_wall: npt.NDArray[np.bool_] | None = None
    # On a floor, per sample: walls on the straight line to the source (all materials), the
    # LOS condition, and the shadowing [dB] (0 without); None without a floor.
    walls_crossed: npt.NDArray[np.int64] | None = None
    los: npt.NDArray[np.bool_] | None = None
    shadowing_db: npt.NDArray[np.float64] | None = None
    # The receiver's sensitivity [dBm]: samples below it would be lost (None: none).
    sensitivity_dbm: float | None = None

    @property
    def received(self) -> npt.NDArray[np.bool_]:
        """(n,) True where the receiver gets the sample (RSS at or above its sensitivity)."""
        rss = self.trace.rss_dbm
        if self.sensitivity_dbm is None:
            return np.ones(rss.shape, dtype=np.bool_)
        return np.asarray(rss >= self.sensitivity_dbm, dtype=np.bool_)


def rss_trace_figure(
    panels: Sequence[SpeedTrace],
    *,
    p_tx_dbm: float,
    title: str | None = None,
    panel_height_in: float = 2.0,
) -> Figure:
    """Stacked panels (one per speed, shared axes) of RSS [dBm] against time [s].

    Each panel draws the sampled RSS, the path-loss line P_tx − PL(d) it fades around, and
    marks the deepest fade with its depth below that line. On a floor it also marks where the
    line enters a wall, shades the NLOS stretches, draws the mean without its shadowing
    (when there is shadowing) and, on a right-hand axis, the walls between the UAV and the
    source. With a receiver sensitivity the samples it would lose are grey, below its line.
    """
    fig = new_figure(7.0, 0.9 + panel_height_in * max(1, len(panels)))
    axes = fig.subplots(len(panels), 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    twins: list[Axes] = []  # the walls-to-source axes of a floor's panels
    for ax, panel in zip(axes, panels, strict=True):
        tr = panel.trace
        if panel.sensitivity_dbm is None:
            ax.plot(tr.times_s, tr.rss_dbm, color=RSS_COLOR, lw=0.7, label="RSS")
        else:
            got = panel.received
            ax.plot(tr.times_s, np.where(got, np.nan, tr.rss_dbm), color=LOST_COLOR, lw=0.7,
                    label="RSS, lost (below the sensitivity)")  # fmt: skip
            ax.plot(tr.times_s, np.where(got, tr.rss_dbm, np.nan), color=RSS_COLOR, lw=0.7,
                    label="RSS, received")  # fmt: skip
            ax.axhline(panel.sensitivity_dbm, color=SENSITIVITY_COLOR, lw=1.0, ls="-.",
                       label=f"receiver sensitivity {panel.sensitivity_dbm:g} dBm")  # fmt: skip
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
        if panel.shadowing_db is not None and np.any(panel.shadowing_db != 0.0):
            ax.plot(
                tr.times_s, p_tx_dbm - tr.pathloss_db - panel.shadowing_db, color=PATHLOSS_COLOR,
                lw=0.8, ls=":", label="mean without its shadowing",
            )  # fmt: skip
        if panel.in_wall is not None:
            _mark_walls(ax, tr.times_s, panel.in_wall)
        behind = ax  # where the NLOS bands go: under the RSS and the staircase
        if panel.walls_crossed is not None:
            twin = ax.twinx()
            behind = twin
            twin.step(tr.times_s, panel.walls_crossed, where="post", color=WALL_COLOR, lw=0.9,
                      alpha=0.8, label="walls to the source (right axis)")  # fmt: skip
            twin.set_ylabel("walls to source", color=WALL_COLOR, fontsize=FONT_SIZE_PT)
            twin.set_ylim(0.0, max(1.0, float(np.max(panel.walls_crossed))) * 1.15)
            twin.tick_params(axis="y", colors=WALL_COLOR, labelsize=FONT_SIZE_PT)
            ax.set_zorder(twin.get_zorder() + 1)  # the RSS over the staircase, not under it
            ax.patch.set_visible(False)
            twins.append(twin)
        if panel.los is not None:
            _shade_nlos(behind, tr.times_s, panel.los)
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
    for ax in [*axes[1:], *twins]:  # a label only some panels have (the walls crossed)
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncols=3, fontsize=FONT_SIZE_PT)
    axes[-1].set_xlabel("time [s]")
    style_axes(axes[-1])
    lo = min(float(np.min(p.trace.rss_dbm)) for p in panels)
    hi = max(float(np.max(p.trace.rss_dbm)) for p in panels)
    floors = [p.sensitivity_dbm for p in panels if p.sensitivity_dbm is not None]
    if floors:  # keep the sensitivity's line in view
        lo, hi = min(lo, *floors), max(hi, *floors)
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


def _shade_nlos(ax: Axes, times_s: npt.NDArray[np.float64], los: npt.NDArray[np.bool_]) -> None:
    """A light band over each stretch of samples without line of sight to the source."""
    nlos = ~np.asarray(los, dtype=np.bool_)
    edges = np.diff(np.concatenate([[0], nlos.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    last = len(times_s) - 1
    for n, (a, b) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
        ax.axvspan(
            float(times_s[a]), float(times_s[min(b, last)]), color=NLOS_COLOR, lw=0, zorder=0,
            label="NLOS (a wall between UAV and source)" if n == 0 else None,
        )  # fmt: skip
