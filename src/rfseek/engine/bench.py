"""Throughput of the engine on the paper preset: RSS samples, epochs and episodes per second."""

from __future__ import annotations

import datetime as dt
import os
import platform
import time
from dataclasses import dataclass

from .batch import default_workers, run_batch
from .spec import EpisodeSpec


@dataclass(frozen=True)
class Throughput:
    """One measured configuration."""

    workers: int
    episodes: int
    wall_s: float
    rss_samples: int
    epochs: int

    @property
    def samples_per_s(self) -> float:
        """RSS samples simulated per second."""
        return self.rss_samples / self.wall_s

    @property
    def epochs_per_s(self) -> float:
        """Decision epochs per second."""
        return self.epochs / self.wall_s

    @property
    def episodes_per_s(self) -> float:
        """Episodes per second."""
        return self.episodes / self.wall_s


def machine_description() -> str:
    """CPU model, core count, OS and date, for quoting a benchmark."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:  # pragma: no cover - not Linux
        pass
    return (
        f"{model}, {os.cpu_count()} logical cores ({default_workers()} usable), "
        f"{platform.system()} {platform.release()}, Python {platform.python_version()}, "
        f"{dt.date.today().isoformat()}"
    )


def measure(spec: EpisodeSpec, episodes: int, workers: int, seed: int = 0) -> Throughput:
    """Run ``episodes`` episodes on ``workers`` threads and time them."""
    t0 = time.perf_counter()
    result = run_batch(spec, episodes, seed, workers=workers)
    wall = time.perf_counter() - t0
    epochs = int(result.epochs.sum())
    return Throughput(
        workers=workers,
        episodes=episodes,
        wall_s=wall,
        rss_samples=epochs * spec.n_samples,
        epochs=epochs,
    )


def warm_up(spec: EpisodeSpec) -> float:
    """Compile (or load from the cache) and run one short episode; return the seconds taken."""
    import dataclasses

    t0 = time.perf_counter()
    run_batch(dataclasses.replace(spec, t_max_s=spec.window_s * 2), 1, 0, workers=1)
    return time.perf_counter() - t0
