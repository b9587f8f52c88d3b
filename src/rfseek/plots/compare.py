"""The navigators against the oracle: time over the oracle's time and success, per speed.

One column per map. Top: at each speed, the censored median of convergence time over the
oracle's time (truncated episodes ranked last) at the navigator's best window, on a log
scale with the oracle's 1× and the 1.2× target drawn; a median beyond T_max is drawn as a
triangle at the top. Bottom: the success rate at that window (Wilson 95 % bars).

The figure takes the best cells as plain rows (``experiments.compare.best_windows`` picks
them, docs/model.md §5.5): plots sit below experiments and do not choose.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullFormatter

from rfseek.plots.style import FONT_SIZE_PT, new_figure, style_axes

if TYPE_CHECKING:
    from rfseek.engine import Summary

__all__ = ["NAVIGATOR_COLORS", "RATIO_TICKS", "TARGET_RATIO", "BestCell", "compare_figure"]

TARGET_RATIO = 1.2  # the comparison's target: within 1.2× of the oracle
RATIO_TICKS = (1.0, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0)
NAVIGATOR_COLORS = (
    "#1f5fa8", "#d35400", "#1e8449", "#7f8c8d", "#8e44ad", "#c0392b", "#b7950b", "#117a65",
    "#2e4053", "#e75480",
)  # fmt: skip


LEGEND_LABEL_CHARS = 28  # a longer navigator label (a plugin's spec, a policy's path) is cut


def legend_label(label: str) -> str:
    """``label`` as the legend shows it: whole, or its last characters after an ellipsis.

    A plugin navigator's label can be 64 characters (``sb3-…-policy.zip``); drawn whole, the
    legend squeezes the axes to nothing. The end (the file or factory name) is kept.
    """
    if len(label) <= LEGEND_LABEL_CHARS:
        return label
    return "…" + label[-(LEGEND_LABEL_CHARS - 1) :]


class BestCell(Protocol):
    """What the figure reads of a (map, navigator, speed)'s best cell."""

    @property
    def map_name(self) -> str: ...
    @property
    def agent(self) -> str: ...
    @property
    def speed_mps(self) -> float: ...
    @property
    def summary(self) -> Summary: ...
    @property
    def censored_median_ratio(self) -> float: ...


def compare_figure(best: Sequence[BestCell], *, title: str | None = None) -> Figure:
    """Best-window time over the oracle's [-] and success rate against speed, per map.

    ``best``: one cell per (map, navigator, speed), its best window's.
    """
    maps = list(dict.fromkeys(c.map_name for c in best))
    agents = list(dict.fromkeys(c.agent for c in best))
    fig = new_figure(4.2 * len(maps) + 1.0, 5.6)
    grid = fig.add_gridspec(2, len(maps), height_ratios=(3.0, 1.2))
    finite = [c.censored_median_ratio for c in best if math.isfinite(c.censored_median_ratio)]
    top = 1.6 * max(finite) if finite else 10.0
    for col, map_name in enumerate(maps):
        ax = fig.add_subplot(grid[0, col])
        ax_ok = fig.add_subplot(grid[1, col], sharex=ax)
        speeds = sorted({c.speed_mps for c in best if c.map_name == map_name})
        ticks = np.arange(len(speeds), dtype=float)
        width = 0.8 / max(1, len(agents))
        for k, agent in enumerate(agents):
            color = NAVIGATOR_COLORS[k % len(NAVIGATOR_COLORS)]
            by_speed = {c.speed_mps: c for c in best if c.map_name == map_name and c.agent == agent}
            xs = ticks + (k - (len(agents) - 1) / 2) * width
            ratio = np.array([by_speed[v].censored_median_ratio if v in by_speed else np.nan
                              for v in speeds])  # fmt: skip
            shown = np.where(np.isfinite(ratio), ratio, np.nan)
            ax.plot(
                xs, shown, "o", color=color, ms=5, label=legend_label(agent) if col == 0 else None
            )
            over = np.isinf(ratio)
            ax.plot(xs[over], np.full(over.sum(), top), "^", color=color, ms=6, mfc="white")
            ok = np.array([by_speed[v].summary.success_rate if v in by_speed else np.nan
                           for v in speeds])  # fmt: skip
            low = np.array([by_speed[v].summary.success_ci_low if v in by_speed else np.nan
                            for v in speeds])  # fmt: skip
            high = np.array([by_speed[v].summary.success_ci_high if v in by_speed else np.nan
                             for v in speeds])  # fmt: skip
            err = np.clip([ok - low, high - ok], 0.0, None)
            ax_ok.errorbar(xs, ok, yerr=err, fmt="o", color=color, ms=3,
                           lw=1.0, capsize=1.5)  # fmt: skip
        ax.axhline(1.0, color="#333333", lw=0.9)
        ax.axhline(TARGET_RATIO, color="#333333", lw=0.8, ls="--")
        ax.annotate("oracle", (0.01, 1.0), xycoords=("axes fraction", "data"), va="top",
                    fontsize=FONT_SIZE_PT - 1, color="#333333")  # fmt: skip
        ax.set_yscale("log")
        ax.set_ylim(0.8, top * 1.3)
        ax.set_yticks([t for t in RATIO_TICKS if t <= top * 1.3])
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}×"))
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_title(map_name)
        ax.grid(True, which="both", color="#e3e3e3", lw=0.5)
        ax.set_axisbelow(True)
        ax.tick_params(labelbottom=False)
        ax_ok.set_ylim(-0.05, 1.05)
        ax_ok.set_xticks(ticks)
        ax_ok.set_xticklabels([f"{v:g}" for v in speeds])
        ax_ok.set_xlabel("speed v [m/s]")
        ax_ok.grid(True, color="#e3e3e3", lw=0.5)
        ax_ok.set_axisbelow(True)
        if col == 0:
            ax.set_ylabel("median time / oracle time\n(best window; △ > T_max)")
            ax_ok.set_ylabel("success")
        for a in (ax, ax_ok):
            style_axes(a)
    fig.legend(fontsize=FONT_SIZE_PT, loc="outside right center")
    if title:
        fig.suptitle(title)
    return fig
