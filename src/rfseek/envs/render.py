"""Pictures of an episode: an RGB frame (map and RSS trace) and a text summary.

matplotlib is imported only when a frame is drawn, so creating an environment stays cheap.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from rfseek.world import FloorPlan

__all__ = ["ansi_map", "rgb_frame"]

FRAME_SIZE_IN = (11.0, 4.2)  # (width, height) [inch]
FRAME_DPI = 80  # [dots per inch]: frames of 880 × 336 pixels
ANSI_MAX_COLUMNS = 60  # [characters] of the coarse map


def rgb_frame(
    plan: FloorPlan,
    path_m: npt.NDArray[np.float64],
    epoch_times_s: Sequence[float],
    epoch_rss_dbm: Sequence[float],
    sample_times_s: npt.NDArray[np.float64],
    samples_dbm: npt.NDArray[np.float64],
    *,
    goal_radius_m: float | None,
    title: str,
) -> npt.NDArray[np.uint8]:
    """One frame (H, W, 3) uint8: the map with the path flown so far, the RSS trace beside it.

    ``path_m`` (k, 2) [m] is the start and every epoch's end point; ``epoch_*`` the window
    averages and when they were reported; ``sample_*`` every RSS sample so far.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from rfseek.plots.maps import PATH_COLOUR, draw_floorplan
    from rfseek.plots.style import FONT_SIZE_PT, style_axes

    fig = Figure(figsize=FRAME_SIZE_IN, dpi=FRAME_DPI, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax_map, ax_rss = fig.subplots(1, 2, width_ratios=(1.7, 1.0))
    draw_floorplan(
        ax_map,
        plan,
        path_m,
        goal_radius_m=goal_radius_m,
        path_label="flown",
        scale_bar=False,
        title=title,
    )
    if len(path_m):
        ax_map.plot(*path_m[-1], marker="^", color=PATH_COLOUR, markersize=8, linestyle="")
    if len(samples_dbm):
        ax_rss.plot(sample_times_s, samples_dbm, color="0.65", linewidth=0.6, label="samples")
    if len(epoch_rss_dbm):
        ax_rss.plot(
            epoch_times_s, epoch_rss_dbm, color=PATH_COLOUR, marker=".", linewidth=1.0,
            label="window average",
        )  # fmt: skip
        ax_rss.legend(loc="lower right", fontsize=FONT_SIZE_PT)
    ax_rss.set_xlabel("flight time [s]")
    ax_rss.set_ylabel("RSS [dBm]")
    ax_rss.grid(alpha=0.3)
    style_axes(ax_rss)
    canvas.draw()
    frame = np.asarray(canvas.buffer_rgba())[..., :3]
    return np.ascontiguousarray(frame, dtype=np.uint8)


def ansi_map(
    plan: FloorPlan,
    path_m: npt.NDArray[np.float64],
    position_m: tuple[float, float],
    max_columns: int = ANSI_MAX_COLUMNS,
) -> str:
    """A coarse text map, north up: ``#`` wall, ``.`` free, ``*`` flown, ``S`` start,
    ``T`` source, ``U`` the UAV. Blocks of cells are shown as walls when half or more are.
    """
    ny, nx = plan.shape
    bx = max(1, math.ceil(nx / max_columns))
    by = 2 * bx  # a character is about twice as tall as wide
    cols, rows = math.ceil(nx / bx), math.ceil(ny / by)
    padded = np.ones((rows * by, cols * bx), dtype=np.float64)
    padded[:ny, :nx] = plan.walls
    wall_share = padded.reshape(rows, by, cols, bx).mean(axis=(1, 3))  # (rows, cols), row 0 south
    grid = np.where(wall_share >= 0.5, "#", ".").astype("<U1")
    block_x_m, block_y_m = bx * plan.cell_m, by * plan.cell_m

    def mark(x_m: float, y_m: float, char: str) -> None:
        c = min(cols - 1, max(0, int(x_m // block_x_m)))
        r = min(rows - 1, max(0, int(y_m // block_y_m)))
        grid[r, c] = char

    for x_m, y_m in np.asarray(path_m).reshape(-1, 2):
        mark(x_m, y_m, "*")
    mark(*plan.start_m, "S")
    mark(*plan.source_m, "T")
    mark(*position_m, "U")
    return "\n".join("".join(row) for row in grid[::-1])
