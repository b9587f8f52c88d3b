"""One flight drawn: the path on the floor plan, the RSS trace, and the learner's Q-table."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from rfseek.agents.tabular import TABLE1_EDGES_DBM
from rfseek.engine import EpisodeSpec, EpisodeTrace
from rfseek.engine.team import TeamSpec, TeamTrace
from rfseek.world import shortest_flight

from .maps import draw_floorplan
from .style import FONT_SIZE_PT, new_figure, save_figure, style_axes

HEADING_LABELS = ("E", "NE", "N", "NW", "W", "SW", "S", "SE")


def flight_path(spec: EpisodeSpec, trace: EpisodeTrace) -> npt.NDArray[np.float64]:
    """(epochs + 1, 2) positions [m]: the start, then the end of every epoch."""
    start = np.asarray(spec.plan.start_m, dtype=float).reshape(1, 2)
    ends = np.column_stack([trace.column("x_m"), trace.column("y_m")])
    return np.vstack([start, ends])


def _sample_times(spec: EpisodeSpec, trace: EpisodeTrace) -> npt.NDArray[np.float64]:
    n = spec.n_samples
    epochs = trace.log.shape[0]
    return (np.arange(epochs * n) + 1) * (spec.window_s / n)


def flight_figure(
    spec: EpisodeSpec,
    trace: EpisodeTrace,
    *,
    success: bool,
    width_in: float = 13.0,
) -> Figure:
    """The flight figure: path coloured by time, RSS with state bands, final Q-table."""
    fig, show_upto = _flight_artists(spec, trace, success=success, width_in=width_in)
    show_upto(trace.log.shape[0])
    return fig


def _flight_artists(
    spec: EpisodeSpec, trace: EpisodeTrace, *, success: bool, width_in: float
) -> tuple[Figure, Callable[[int], None]]:
    """Build the figure once; the returned function shows the flight up to epoch k."""
    epochs = trace.log.shape[0]
    fig = new_figure(width_in, 6.0)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.35, 1.0), height_ratios=(1.0, 0.8))
    ax_map = fig.add_subplot(grid[:, 0])
    ax_rss = fig.add_subplot(grid[0, 1])
    ax_q = fig.add_subplot(grid[1, 1])

    oracle = shortest_flight(spec.plan, goal_radius_m=spec.success_radius_m)
    draw_floorplan(ax_map, spec.plan, oracle, legend="none", scale_bar=True, title="")
    path = flight_path(spec, trace)
    segments = np.stack([path[:-1], path[1:]], axis=1)
    times = trace.column("time_s")
    t_final = max(float(times[-1]), spec.window_s)
    lines = LineCollection([], cmap="viridis", linewidths=1.4, zorder=3)
    lines.set_clim(0.0, t_final)
    ax_map.add_collection(lines)
    cbar = fig.colorbar(lines, ax=ax_map, location="bottom", shrink=0.6, pad=0.02)
    cbar.set_label("flight time [s]")
    redrawn = trace.column("redraws") > 0
    (blocked,) = ax_map.plot([], [], linestyle="", marker="x", color="tab:red", markersize=4,
                             label="blocked heading re-drawn", zorder=4)  # fmt: skip
    (uav,) = ax_map.plot([], [], marker="o", color="black", markersize=5, linestyle="",
                         label="UAV", zorder=5)  # fmt: skip
    ax_map.legend(loc="upper left", bbox_to_anchor=(0.0, -0.16), ncol=4,
                  fontsize=FONT_SIZE_PT - 1, framealpha=0.9)  # fmt: skip

    n = spec.n_samples
    t_samples = _sample_times(spec, trace)
    (samples,) = ax_rss.plot([], [], color="0.6", linewidth=0.5,
                             label=f"samples ({spec.channel.sample_rate_hz:g} Hz)")  # fmt: skip
    avg_label = f"window average (T_S = {spec.window_s:g} s)"
    (averages,) = ax_rss.plot([], [], color="tab:blue", linewidth=1.2, marker=".",
                              markersize=3, label=avg_label)  # fmt: skip
    edges = TABLE1_EDGES_DBM
    for i, (hi, lo) in enumerate(zip((0.0, *edges), (*edges, -160.0), strict=True)):
        ax_rss.axhspan(lo, hi, color="tab:green" if i == 0 else ("0.93" if i % 2 else "1.0"),
                       alpha=0.25 if i == 0 else 0.6, zorder=0, linewidth=0)  # fmt: skip
    finite = trace.samples_dbm[np.isfinite(trace.samples_dbm)]
    ymin = float(finite.min()) if finite.size else -130.0
    ax_rss.set_ylim(max(ymin - 3.0, -160.0), -20.0)
    ax_rss.set_xlim(0.0, t_final)
    for i, e in enumerate((*edges, edges[-1] - 10.0)):
        if ax_rss.get_ylim()[0] < e + 5.0 < -20.0:
            ax_rss.text(1.005, e + 5.0, f"s={i + 1}", transform=ax_rss.get_yaxis_transform(),
                        fontsize=FONT_SIZE_PT - 1, va="center")  # fmt: skip
    ax_rss.set_xlabel("flight time [s]")
    ax_rss.set_ylabel("RSS [dBm]")
    ax_rss.set_title("received signal strength (Table 1 state bands)")
    ax_rss.legend(loc="lower right", fontsize=FONT_SIZE_PT - 1, framealpha=0.9)
    style_axes(ax_rss)

    if trace.q.size > 0:
        q = trace.q
        scale = float(np.abs(q).max()) or 1.0
        image = ax_q.imshow(q, aspect="auto", cmap="RdBu_r", vmin=-scale, vmax=scale)
        ax_q.set_xticks(range(8), HEADING_LABELS)
        rows = q.shape[0]
        ax_q.set_yticks(range(rows), [f"s={i + 1}" for i in range(rows)] if rows > 1 else ["—"])
        ax_q.set_xlabel("heading")
        ax_q.set_ylabel("state")
        ax_q.set_title("final Q-table" + (" (single state)" if rows == 1 else ""))
        fig.colorbar(image, ax=ax_q, label="Q [dB]")
    elif trace.belief is not None and trace.belief.shape[0] > 0:
        _draw_belief(fig, ax_q, spec, trace.belief)
    else:
        ax_q.axis("off")
        ax_q.text(0.5, 0.5, f"{spec.agent_label}: no Q-table", ha="center", va="center",
                  transform=ax_q.transAxes)  # fmt: skip

    def show_upto(k: int) -> None:
        k = max(1, min(k, epochs))
        lines.set_segments(list(segments[:k]))
        lines.set_array(times[:k])
        hits = np.flatnonzero(redrawn[:k])
        blocked.set_data(path[hits, 0], path[hits, 1])
        blocked.set_label(f"blocked heading re-drawn ({hits.size})")
        uav.set_data([path[k, 0]], [path[k, 1]])
        samples.set_data(t_samples[: k * n], trace.samples_dbm[: k * n])
        averages.set_data(times[:k], trace.column("rss_avg_dbm")[:k])
        if k == epochs:
            verdict = "reached the source" if success else "truncated at T_max"
        else:
            verdict = "flying"
        ax_map.set_title(
            f"{spec.agent_label} on {spec.plan.name}: {verdict}, t = {times[k - 1]:.0f} s "
            f"(oracle {spec.oracle_time_s:.0f} s)"
        )

    return fig, show_upto


def _draw_belief(fig: Figure, ax: Axes, spec: EpisodeSpec, belief: npt.NDArray[np.float64]) -> None:
    """The navigator's final posterior over the source position, on the floor plan."""
    from matplotlib.colors import LogNorm

    plan = spec.plan
    ax.imshow(plan.walls, origin="lower", extent=(0.0, plan.width_m, 0.0, plan.height_m),
              cmap="Greys", vmin=0, vmax=2.5, interpolation="nearest")  # fmt: skip
    p = np.clip(belief[:, 2], 1e-12, None)
    order = np.argsort(p)
    points = ax.scatter(belief[order, 0], belief[order, 1], c=p[order], s=6, cmap="magma_r",
                        norm=LogNorm(vmin=max(p.max() * 1e-6, 1e-12), vmax=p.max()),
                        linewidths=0)  # fmt: skip
    ax.plot(*plan.source_m, marker="*", color="tab:red", markersize=10, linestyle="",
            label="true source")  # fmt: skip
    best = belief[np.argmax(belief[:, 2])]
    ax.plot(best[0], best[1], marker="+", color="tab:blue", markersize=10, linestyle="",
            label="most probable")  # fmt: skip
    ax.set_xlim(0.0, plan.width_m)
    ax.set_ylim(0.0, plan.height_m)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{spec.agent_label}: final posterior of the source position")
    ax.legend(loc="lower right", fontsize=FONT_SIZE_PT - 1, framealpha=0.9)
    fig.colorbar(points, ax=ax, label="posterior probability")


def save_flight(
    spec: EpisodeSpec,
    trace: EpisodeTrace,
    out: str | os.PathLike[str],
    *,
    success: bool,
    pdf: bool = False,
) -> list[Path]:
    """Draw the flight and save it as PNG (and PDF)."""
    return save_figure(flight_figure(spec, trace, success=success), out, pdf=pdf)


def save_animation(
    spec: EpisodeSpec,
    trace: EpisodeTrace,
    out: str | os.PathLike[str],
    *,
    success: bool,
    max_frames: int = 60,
    fps: int = 8,
) -> Path:
    """Play the flight as a GIF (Pillow) or MP4 (ffmpeg), at most ``max_frames`` frames.

    Frames are evenly spaced in epochs, so a 3600 s flight gives as small a file as a short
    one; each frame is a reduced-size rendering of the flight figure up to that epoch.
    """
    epochs = trace.log.shape[0]
    marks = np.unique(np.linspace(1, epochs, num=min(max_frames, epochs)).round().astype(int))
    fig, show_upto = _flight_artists(spec, trace, success=success, width_in=9.0)
    return _save_frames(fig, show_upto, marks, Path(out), fps)


def _save_frames(
    fig: Figure, show_upto: Callable[[int], None], marks: npt.NDArray[np.int64], path: Path,
    fps: int,
) -> Path:  # fmt: skip
    """Render ``show_upto(k)`` for every k in ``marks`` and write the frames as GIF or MP4."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    fig.set_dpi(60)
    canvas = FigureCanvasAgg(fig)
    frames = []
    for k in marks:
        show_upto(int(k))
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        frames.append(Image.fromarray(rgba[..., :3].copy()))
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".mp4":
        import shutil
        import subprocess
        import tempfile

        if shutil.which("ffmpeg") is None:
            raise FileNotFoundError("ffmpeg is not installed: write a .gif instead")
        with tempfile.TemporaryDirectory() as tmp:
            for i, frame in enumerate(frames):
                frame.save(Path(tmp) / f"f{i:05d}.png")
            subprocess.run(
                ["ffmpeg", "-y", "-loglevel", "error", "-framerate", str(fps), "-i",
                 str(Path(tmp) / "f%05d.png"), "-pix_fmt", "yuv420p", "-vf",
                 "pad=ceil(iw/2)*2:ceil(ih/2)*2", str(path)],
                check=True,
            )  # fmt: skip
    else:
        frames[0].save(
            path, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0,
            optimize=True,
        )  # fmt: skip
    return path


# -- team missions (docs/model.md §10) ----------------------------------------------------------


def _team_artists(
    team: TeamSpec, trace: TeamTrace, *, success: bool, oracle_time_s: float, width_in: float
) -> tuple[Figure, Callable[[int], None]]:
    """The team figure built once; the returned function shows the mission up to epoch k.

    Left: the floor plan with every UAV's track (one colour per UAV), every source (a star
    where it is, its walked path dashed, a ring where it was found). Right: each UAV's
    reading against time (the strongest source's per-source reading, or the sum).
    """
    import matplotlib as mpl

    spec = team.episode
    epochs = trace.rss_avg_dbm.shape[0]
    k_uavs, m_src = trace.uav_m.shape[1], trace.source_m.shape[1]
    fig = new_figure(width_in, 6.0)
    grid = fig.add_gridspec(1, 2, width_ratios=(1.35, 1.0))
    ax_map = fig.add_subplot(grid[0, 0])
    ax_rss = fig.add_subplot(grid[0, 1])
    draw_floorplan(ax_map, spec.plan, None, legend="none", scale_bar=True, title="")
    for artist in [a for a in ax_map.lines if a.get_label() == "source"]:
        artist.remove()  # the plan's source: the team's sources are drawn below
    colours = mpl.colormaps["tab10"]
    tracks, uavs = [], []
    for k in range(k_uavs):
        (line,) = ax_map.plot([], [], color=colours(k % 10), linewidth=1.3, zorder=3,
                              label=f"UAV {k + 1}")  # fmt: skip
        (dot,) = ax_map.plot([], [], marker="o", color=colours(k % 10), markersize=5,
                             linestyle="", zorder=5)  # fmt: skip
        tracks.append(line)
        uavs.append(dot)
    walked, stars, rings = [], [], []
    for j in range(m_src):
        (w,) = ax_map.plot([], [], color="tab:red", linestyle="--", linewidth=0.9, zorder=2)
        (star,) = ax_map.plot([], [], marker="*", color="tab:red", markersize=11,
                              linestyle="", zorder=6)  # fmt: skip
        (ring,) = ax_map.plot([], [], marker="o", markerfacecolor="none", color="tab:green",
                              markersize=14, linestyle="", zorder=6)  # fmt: skip
        ax_map.annotate(f"{j + 1}", trace.source_m[0, j], fontsize=FONT_SIZE_PT - 1,
                        xytext=(4, 4), textcoords="offset points", color="tab:red")  # fmt: skip
        walked.append(w)
        stars.append(star)
        rings.append(ring)
    (star_key,) = ax_map.plot([], [], marker="*", color="tab:red", linestyle="",
                              label="source (dashed: walked)")  # fmt: skip
    (ring_key,) = ax_map.plot([], [], marker="o", markerfacecolor="none", color="tab:green",
                              linestyle="", label="found")  # fmt: skip
    ax_map.legend(handles=[*tracks, star_key, ring_key], loc="upper left",
                  bbox_to_anchor=(0.0, -0.12), ncol=min(6, k_uavs + 2),
                  fontsize=FONT_SIZE_PT - 1, framealpha=0.9)  # fmt: skip

    times = trace.time_s[1:]
    strongest = trace.rss_avg_dbm.max(axis=2)  # (E, K): per-source strongest, or the sum
    readings = []
    for k in range(k_uavs):
        (r,) = ax_rss.plot([], [], color=colours(k % 10), linewidth=1.0, label=f"UAV {k + 1}")
        readings.append(r)
    for j, t in enumerate(trace.found_time_s):
        if np.isfinite(t):
            ax_rss.axvline(t, color="tab:green", linewidth=0.8, linestyle=":")
            ax_rss.text(t, 1.0, f" {j + 1}", transform=ax_rss.get_xaxis_transform(),
                        fontsize=FONT_SIZE_PT - 1, va="top", color="tab:green")  # fmt: skip
    finite = strongest[np.isfinite(strongest)]
    t_final = max(float(times[-1]) if times.size else 0.0, spec.window_s)
    ax_rss.set_xlim(0.0, t_final)
    if finite.size:
        ax_rss.set_ylim(float(finite.min()) - 3.0, max(float(finite.max()) + 3.0, -35.0))
    ax_rss.axhline(TABLE1_EDGES_DBM[0], color="tab:green", linewidth=0.8, alpha=0.6)
    what = "strongest source" if team.readings == "per-source" else "summed power"
    ax_rss.set_xlabel("mission time [s]")
    ax_rss.set_ylabel(f"window average, {what} [dBm]")
    ax_rss.set_title(f"each UAV's reading ({what}); dotted: a source found")
    ax_rss.legend(loc="lower right", fontsize=FONT_SIZE_PT - 1, framealpha=0.9)
    style_axes(ax_rss)

    def show_upto(k: int) -> None:
        k = max(1, min(k, epochs))
        for i in range(k_uavs):
            tracks[i].set_data(trace.uav_m[: k + 1, i, 0], trace.uav_m[: k + 1, i, 1])
            uavs[i].set_data([trace.uav_m[k, i, 0]], [trace.uav_m[k, i, 1]])
            readings[i].set_data(times[:k], strongest[:k, i])
        for j in range(m_src):
            walked[j].set_data(trace.source_m[: k + 1, j, 0], trace.source_m[: k + 1, j, 1])
            stars[j].set_data([trace.source_m[k, j, 0]], [trace.source_m[k, j, 1]])
            t_found = trace.found_time_s[j]
            if np.isfinite(t_found) and t_found <= trace.time_s[k] + 1e-9:
                e = int(np.searchsorted(trace.time_s, t_found - 1e-9))
                rings[j].set_data([trace.source_m[e, j, 0]], [trace.source_m[e, j, 1]])
            else:
                rings[j].set_data([], [])
        found = int(np.sum(trace.found_time_s <= trace.time_s[k] + 1e-9))
        if k == epochs:
            verdict = "every source found" if success else "truncated at T_max"
        else:
            verdict = "searching"
        ax_map.set_title(
            f"{team.label} × {k_uavs} UAVs, {m_src} sources ({team.motion}) on "
            f"{spec.plan.name}\n{verdict}: {found}/{m_src} found, t = {trace.time_s[k]:.0f} s "
            f"(team oracle {oracle_time_s:.0f} s)"
        )

    return fig, show_upto


def save_team_flight(
    team: TeamSpec,
    trace: TeamTrace,
    out: str | os.PathLike[str],
    *,
    success: bool,
    oracle_time_s: float,
    pdf: bool = False,
) -> list[Path]:
    """Draw a team mission (every UAV track and every source) and save it as PNG (and PDF)."""
    fig, show_upto = _team_artists(
        team, trace, success=success, oracle_time_s=oracle_time_s, width_in=13.0
    )
    show_upto(trace.rss_avg_dbm.shape[0])
    return save_figure(fig, out, pdf=pdf)


def save_team_animation(
    team: TeamSpec,
    trace: TeamTrace,
    out: str | os.PathLike[str],
    *,
    success: bool,
    oracle_time_s: float,
    max_frames: int = 60,
    fps: int = 8,
) -> Path:
    """Play a team mission as a GIF or MP4, at most ``max_frames`` frames (as a flight)."""
    epochs = trace.rss_avg_dbm.shape[0]
    marks = np.unique(np.linspace(1, epochs, num=min(max_frames, epochs)).round().astype(int))
    fig, show_upto = _team_artists(
        team, trace, success=success, oracle_time_s=oracle_time_s, width_in=9.0
    )
    return _save_frames(fig, show_upto, marks, Path(out), fps)
