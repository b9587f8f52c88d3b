"""RSS traces of straight flights toward the source, one per speed (the paper's Fig. 2).

Geometry without a building (the paper's distance-only channel): the source stands at the
origin; the UAV starts ``start_distance_m`` west of it, at (−D, 0), and flies east, straight
toward it, for ``n_samples`` samples at the channel's sample rate.

On a floor whose channel has a site (walls, shadowing, LOS/NLOS fading: docs/model.md §9),
``floor_flight_traces`` flies the preset's own channel on its own floor: the source is the
plan's, the line the one from the plan's start toward it, begun ``start_distance_m`` from the
source (or at the start, if that is nearer). The line goes straight through walls — it is a
radio probe, not a flight plan — so the trace shows what the sensor sees across them, and
each sample says whether it lies in a wall cell (the figure marks each wall the line
passes), how many walls lie between it and the source, its LOS condition and its shadowing
[dB]. The samples come from the engine's own sensor (``sense_window``, the epoch kernel's)
with the site's fields and one shadowing realisation. ``start_m`` puts the line's start
anywhere on the floor (``trace_start`` finds the default of ``rfseek rss-trace --plan``).

A receiver sensitivity (``Channel.sensitivity_dbm``) does not change the trace: every sample
keeps its RSS, and the panel records the sensitivity, so the figure and the CSV show which
samples the receiver would have lost.

Each speed gets its own fading realisation (and shadowing, and noise), drawn from one child
of ``numpy.random.SeedSequence(seed).spawn(n_speeds)``. Used by ``rfseek rss-trace`` and by
``rfseek reproduce``'s Fig. 2.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from rfseek.plots.rss import SpeedTrace
    from rfseek.radio import Channel
    from rfseek.world import FloorPlan

__all__ = ["SOURCE_M", "floor_flight_traces", "straight_flight_traces", "trace_start"]

SOURCE_M = (0.0, 0.0)  # [m] the source of every trace without a floor


def straight_flight_traces(
    channel: Channel,
    speeds_mps: Sequence[float],
    *,
    seed: int,
    start_distance_m: float,
    n_samples: int,
) -> list[SpeedTrace]:
    """One trace per speed [m/s], in order, each with its own child stream of ``seed``."""
    from rfseek.plots.rss import SpeedTrace
    from rfseek.radio.sensing import rss_line

    fading = channel.fading
    panels: list[SpeedTrace] = []
    children = np.random.SeedSequence(seed).spawn(len(speeds_mps))
    for v, child in zip(speeds_mps, children, strict=True):
        rng = np.random.default_rng(child)
        field = fading.draw(rng)
        trace = rss_line(
            channel, field, rng, start_m=(-start_distance_m, 0.0), heading_rad=0.0,
            speed_mps=v, source_m=SOURCE_M, n_samples=n_samples,
        )  # fmt: skip
        panels.append(
            SpeedTrace(
                speed_mps=v, doppler_hz=fading.doppler_hz(v), trace=trace,
                sensitivity_dbm=channel.sensitivity_dbm,
            )
        )  # fmt: skip
    return panels


def trace_start(plan: FloorPlan, start_distance_m: float) -> tuple[float, float]:
    """The default start of a trace on ``plan`` [m]: on the straight line from the source to
    the plan's start, ``start_distance_m`` from the source (the plan's start if that is
    nearer); if that point is in a wall, the first free point beyond it on the line (toward
    the plan's start, in steps of a tenth of a cell), so the UAV's start is a free cell."""
    from rfseek.world.geometry import point_free

    sx, sy = plan.source_m
    dx, dy = plan.start_m[0] - sx, plan.start_m[1] - sy
    span_m = math.hypot(dx, dy)
    if span_m == 0.0 or start_distance_m >= span_m:
        return float(plan.start_m[0]), float(plan.start_m[1])
    ux, uy = dx / span_m, dy / span_m
    step_m = 0.1 * plan.cell_m
    d = float(start_distance_m)
    while d < span_m:
        x, y = sx + d * ux, sy + d * uy
        if point_free(plan.walls, plan.cell_m, x, y):
            return float(x), float(y)
        d += step_m
    return float(plan.start_m[0]), float(plan.start_m[1])


def floor_has_site(plan: FloorPlan, channel: Channel) -> bool:
    """Whether ``channel`` adds anything on ``plan`` beyond the distance path loss."""
    from rfseek.engine.site import build_site

    return build_site(plan, channel).active


def floor_flight_traces(
    plan: FloorPlan,
    channel: Channel,
    speeds_mps: Sequence[float],
    *,
    seed: int,
    start_distance_m: float,
    n_samples: int,
    start_m: tuple[float, float] | None = None,
) -> list[SpeedTrace]:
    """One trace per speed [m/s] on ``plan`` with ``channel``'s site (see the module doc).

    The line runs from ``start_m`` (default: ``start_distance_m`` from the source on the line
    toward the plan's start, or the start if nearer) straight toward the source. Per speed,
    from its child stream: the fading table (the site's, with the model's LOS K-factor), then
    the shadowing realisation, then any per-sample draws of the sensor.
    """
    from rfseek.engine.site import build_site
    from rfseek.plots.rss import SpeedTrace
    from rfseek.radio.pathloss import pathloss_db_from_d2
    from rfseek.radio.sensing import LineTrace, sensor_of
    from rfseek.radio.sensing_kernels import NO_ROTOR_SLOT, sense_window
    from rfseek.radio.site import site_terms_at
    from rfseek.world.crossings import crossing_field

    # The trace keeps every sample's RSS; the sensitivity is recorded on the panels instead.
    site_fields = replace(build_site(plan, channel), sensitivity_dbm=None)
    sx, sy = plan.source_m
    if start_m is None:
        dx, dy = sx - plan.start_m[0], sy - plan.start_m[1]
        span_m = math.hypot(dx, dy)
        ux, uy = (dx / span_m, dy / span_m) if span_m > 0 else (1.0, 0.0)
        d0 = min(float(start_distance_m), span_m)
        x_start, y_start = sx - d0 * ux, sy - d0 * uy
    else:
        x_start, y_start = float(start_m[0]), float(start_m[1])
        dx, dy = sx - x_start, sy - y_start
        span_m = math.hypot(dx, dy)
        ux, uy = (dx / span_m, dy / span_m) if span_m > 0 else (1.0, 0.0)
    walls = plan.walls  # (ny, nx) True = wall, of any material
    ny, nx = walls.shape
    crossings = crossing_field(plan)
    walls_total = crossings.total  # (ny, nx) walls on the straight line from the source
    fading = site_fields.fading
    dt_s = 1.0 / channel.sample_rate_hz
    window_s = n_samples * dt_s
    panels: list[SpeedTrace] = []
    children = np.random.SeedSequence(seed).spawn(len(speeds_mps))
    for v, child in zip(speeds_mps, children, strict=True):
        rng = np.random.default_rng(child)
        drawn = fading.draw(rng)
        table = drawn.table
        site = site_fields.episode_site(rng)
        scratch = np.empty((4, table.shape[1]))
        rss = np.empty(n_samples)
        step_m = float(v) * (window_s / n_samples)  # the sensor's own step (sense_window)
        # Start one step early at t = −dt: the sensor's samples i = 1..n fall at j = i − 1.
        sense_window(
            sensor_of(channel, drawn)._replace(lines=site_fields.lines), table, rng, site,
            scratch, sx, sy, x_start - step_m * ux, y_start - step_m * uy, -dt_s, ux, uy,
            step_m * n_samples, float(v), window_s, n_samples, rss, NO_ROTOR_SLOT,
        )  # fmt: skip
        index = np.arange(n_samples, dtype=np.int64)
        along = step_m * index.astype(np.float64)  # [m]
        x, y = x_start + along * ux, y_start + along * uy
        mean_loss = np.empty(n_samples)
        in_wall = np.empty(n_samples, dtype=np.bool_)
        walls_crossed = np.empty(n_samples, dtype=np.int64)
        los = np.empty(n_samples, dtype=np.bool_)
        shadow = np.zeros(n_samples)
        for j in range(n_samples):
            gain = 0.0
            ix = min(max(int(x[j] / plan.cell_m), 0), nx - 1)
            iy = min(max(int(y[j] / plan.cell_m), 0), ny - 1)
            los[j] = crossings.los[iy, ix]
            if site is not None:
                terms = site_terms_at(site, float(x[j]), float(y[j]))
                gain, shadow[j] = terms.gain_db, terms.shadow_db
                if site.loss_db.shape[0] > 0:
                    los[j] = terms.los  # the model's condition (drawn, with los_rule probability)
            d2 = (x[j] - sx) ** 2 + (y[j] - sy) ** 2
            mean_loss[j] = pathloss_db_from_d2(site_fields.lines, d2) - gain
            in_wall[j] = walls[iy, ix]  # the sub-cell rule of the site's cell fields
            walls_crossed[j] = walls_total[iy, ix]
        trace = LineTrace(
            sample_index=index,
            times_s=index.astype(np.float64) * dt_s,
            x_m=x,
            y_m=y,
            distance_m=np.hypot(x - sx, y - sy),
            pathloss_db=mean_loss,
            fading_db=rss - (channel.p_tx_dbm - mean_loss),
            rss_dbm=rss,
        )
        panels.append(
            SpeedTrace(
                speed_mps=v, doppler_hz=fading.doppler_hz(v), trace=trace, in_wall=in_wall,
                walls_crossed=walls_crossed, los=los, shadowing_db=shadow,
                sensitivity_dbm=channel.sensitivity_dbm,
            )
        )  # fmt: skip
    return panels
