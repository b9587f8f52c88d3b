"""The team study's figure (``experiments.team_study``): median time to find every victim
against the team size K.

One panel per (world, source motion); one colour per source count M; ``bayes-team`` solid,
independent ``bayes`` copies dashed; spread starts filled markers, entry starts hollow. A
median beyond T_max is drawn at T_max as a triangle. The rows come from the study: plots sit
below experiments and do not choose.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol

from matplotlib.figure import Figure

from rfseek.plots.style import new_figure, style_axes

if TYPE_CHECKING:
    from rfseek.engine.summary import TeamSummary

__all__ = ["team_study_figure"]

_M_COLORS = ("#1f5fa8", "#d35400", "#1e8449", "#7d3c98", "#b03a2e")


class _Cell(Protocol):
    @property
    def world(self) -> str: ...
    @property
    def navigator(self) -> str: ...
    @property
    def uavs(self) -> int: ...
    @property
    def sources(self) -> int: ...
    @property
    def motion(self) -> str: ...
    @property
    def starts(self) -> str: ...


class StudyRow(Protocol):
    """What the figure reads of one stored cell."""

    @property
    def cell(self) -> _Cell: ...
    @property
    def summary(self) -> TeamSummary: ...


def team_study_figure(rows: Sequence[StudyRow], t_max_s: float | None = None) -> Figure:
    """Median mission time against K, one line per (navigator, M, starts), one panel per
    (world, motion)."""
    if not rows:
        raise ValueError("team_study_figure: no rows to draw")
    panels = list(dict.fromkeys((r.cell.world, r.cell.motion) for r in rows))
    fig = new_figure(4.2 * len(panels), 3.8)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    sources = sorted({r.cell.sources for r in rows})
    for ax, (world, motion) in zip(axes, panels, strict=True):
        mine = [r for r in rows if (r.cell.world, r.cell.motion) == (world, motion)]
        lines: dict[tuple[str, int, str], list[tuple[int, float]]] = {}
        for r in mine:
            rules = ("entry", "spread") if r.cell.uavs == 1 else (r.cell.starts,)
            for rule in rules:  # a K = 1 cell stands for both start rules
                key = (r.cell.navigator, r.cell.sources, rule)
                lines.setdefault(key, []).append((r.cell.uavs, r.summary.median_time_s))
        top = t_max_s or max(
            (v for pts in lines.values() for _, v in pts if math.isfinite(v)), default=1.0
        )
        for (nav, m, rule), pts in sorted(lines.items()):
            pts.sort()
            ks = [k for k, _ in pts]
            ts = [min(v, top) for _, v in pts]
            color = _M_COLORS[sources.index(m) % len(_M_COLORS)]
            ax.plot(
                ks, ts, color=color, linestyle="-" if nav == "bayes-team" else "--",
                marker="o", markerfacecolor=color if rule == "spread" else "white",
                label=f"{nav}, M = {m}, {rule}",
            )  # fmt: skip
            for k, v in pts:
                if not math.isfinite(v):
                    ax.plot([k], [top], marker="^", color=color, linestyle="none")
        ax.set_xscale("log", base=2)
        ax.set_xticks(sorted({r.cell.uavs for r in mine}))
        ax.set_xticklabels([str(k) for k in sorted({r.cell.uavs for r in mine})])
        ax.set_xlabel("UAVs K")
        ax.set_ylabel("median time to find every victim [s]")
        ax.set_title(f"{world}, {motion} sources")
        ax.set_ylim(bottom=0)
        style_axes(ax)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize="x-small")
    return fig
