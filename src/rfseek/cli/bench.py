"""``rfseek bench``: engine throughput on the paper preset, on one core and on all."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from rfseek.engine import default_workers
from rfseek.engine.bench import machine_description, measure, warm_up
from rfseek.errors import ConfigError
from rfseek.experiments.config import RunConfig

from . import _options as o
from ._app import app


@app.command("bench")
@o.episode_options(["map.name", "navigator.name", "speed_mps", "window_s"])
def bench_command(
    cfg: RunConfig,
    episodes: Annotated[
        int, typer.Option("--episodes", help="Episodes per measurement (per worker).")
    ] = 24,
) -> None:
    """Measure RSS samples, epochs and episodes per second (paper preset by default).

    Example: rfseek bench --episodes 24
    """
    if not 1 <= episodes <= 100_000:
        raise ConfigError(f"--episodes must be 1 … 100000 per worker, got {episodes}")
    spec = cfg.build_spec()
    agent, speed_mps, window_s = cfg.navigator.name, cfg.speed_mps, cfg.window_s
    console = Console()
    console.print(f"machine: {machine_description()}")
    console.print(f"first call (compile or cache load): {warm_up(spec):.2f} s")
    table = Table(
        title=f"{agent} · {spec.plan.name} · v = {speed_mps:g} m/s · T_S = {window_s:g} s · "
        f"N = {spec.channel.fading.n_sinusoids} · f_rss = {spec.channel.sample_rate_hz:g} Hz"
    )
    for col in ("workers", "episodes", "wall [s]", "RSS samples/s", "epochs/s", "episodes/s"):
        table.add_column(col, justify="right")
    rows = []
    for workers in sorted({1, default_workers()}):
        r = measure(spec, episodes * workers, workers)
        rows.append(r)
        table.add_row(
            str(workers), str(r.episodes), f"{r.wall_s:.2f}", f"{r.samples_per_s:.3g}",
            f"{r.epochs_per_s:.3g}", f"{r.episodes_per_s:.3g}",
        )  # fmt: skip
    console.print(table)
    if len(rows) == 2:
        console.print(
            f"speed-up on {rows[1].workers} workers: "
            f"{rows[1].samples_per_s / rows[0].samples_per_s:.2f}×"
        )
