"""The robustness study's figure of one navigator family (``experiments.robustness``).

One column per source placement. Top: the censored median flight time over the oracle's
(truncated episodes ranked last; log scale, a median beyond T_max drawn as a triangle at
the top) against shadowing σ; bottom: the success rate (within r_v). One colour per wall
loss (none, light, heavy); one line style and marker per navigator of the family.

The rows come from the study (``experiments.robustness.StudyRow``, read through the
``StudyCell`` protocol): plots sit below experiments and do not choose.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullFormatter

from rfseek.plots.compare import RATIO_TICKS, legend_label
from rfseek.plots.style import FONT_SIZE_PT, new_figure, style_axes

if TYPE_CHECKING:
    from rfseek.engine import Summary

__all__ = ["WALL_COLORS", "StudyCell", "robustness_figure"]

WALL_COLORS = {"none": "#1e8449", "light": "#d35400", "heavy": "#1f5fa8"}
_STYLES = (("-", "o"), ("--", "s"), (":", "^"), ("-.", "D"))


class _Cell(Protocol):
    @property
    def summary(self) -> Summary: ...
    @property
    def censored_median_ratio(self) -> float: ...


class StudyCell(Protocol):
    """What the figure reads of one navigator in one column (``experiments.robustness``)."""

    @property
    def agent(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def wall(self) -> str: ...
    @property
    def sigma_db(self) -> float: ...
    @property
    def cell(self) -> _Cell: ...


def robustness_figure(rows: Sequence[StudyCell], *, title: str | None = None) -> Figure:
    """Ratio to the oracle and success against σ, one line per wall loss (and navigator)."""
    if not rows:
        raise ValueError("robustness_figure: no rows to draw")
    sources = list(dict.fromkeys(r.source for r in rows))
    agents = list(dict.fromkeys(r.agent for r in rows))
    walls = list(dict.fromkeys(r.wall for r in rows))
    fig = new_figure(3.4 * len(sources) + 1.6, 5.2)
    grid = fig.add_gridspec(2, len(sources), height_ratios=(3.0, 1.4))
    finite = [r.cell.censored_median_ratio for r in rows
              if math.isfinite(r.cell.censored_median_ratio)]  # fmt: skip
    top = max(2.0, 1.6 * max(finite)) if finite else 10.0
    sigmas = sorted({r.sigma_db for r in rows})
    for col, source in enumerate(sources):
        ax = fig.add_subplot(grid[0, col])
        ax_ok = fig.add_subplot(grid[1, col], sharex=ax)
        for k, agent in enumerate(agents):
            ls, marker = _STYLES[k % len(_STYLES)]
            for wall in walls:
                by_sigma = {r.sigma_db: r for r in rows
                            if (r.source, r.agent, r.wall) == (source, agent, wall)}  # fmt: skip
                if not by_sigma:
                    continue
                xs = np.array(sorted(by_sigma))
                ratio = np.array([by_sigma[g].cell.censored_median_ratio for g in xs])
                ok = np.array([by_sigma[g].cell.summary.success_rate for g in xs])
                color = WALL_COLORS.get(wall, "#7f8c8d")
                label = f"{legend_label(agent)}, walls {wall}" if col == 0 else None
                ax.plot(xs, np.where(np.isfinite(ratio), ratio, np.nan), ls=ls, marker=marker,
                        color=color, ms=4, lw=1.1, label=label)  # fmt: skip
                over = np.isinf(ratio)
                ax.plot(xs[over], np.full(int(over.sum()), top), marker="^", ls="none",
                        color=color, ms=6, mfc="white")  # fmt: skip
                ax_ok.plot(xs, ok, ls=ls, marker=marker, color=color, ms=3, lw=1.0)
        ax.axhline(1.0, color="#333333", lw=0.9)
        ax.set_yscale("log")
        ax.set_ylim(0.8, top * 1.3)
        ax.set_yticks([t for t in RATIO_TICKS if t <= top * 1.3])
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}×"))
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_title(source)
        ax.grid(True, which="both", color="#e3e3e3", lw=0.5)
        ax.tick_params(labelbottom=False)
        ax_ok.set_ylim(-0.05, 1.05)
        ax_ok.set_xticks(sigmas)
        ax_ok.set_xticklabels([f"{g:g}" for g in sigmas])
        ax_ok.set_xlabel("shadowing σ [dB]")
        ax_ok.grid(True, color="#e3e3e3", lw=0.5)
        if col == 0:
            ax.set_ylabel("median time / oracle time\n(△ > T_max)")
            ax_ok.set_ylabel("success (within r_v)")
        for a in (ax, ax_ok):
            style_axes(a)
    fig.legend(fontsize=FONT_SIZE_PT, loc="outside right center")
    if title:
        fig.suptitle(title)
    return fig
