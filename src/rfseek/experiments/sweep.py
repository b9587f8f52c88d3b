"""Run a sweep into its store: cells one after another on all cores, or one task per cell on dask.

Every episode draws from ``SeedSequence(seed, spawn_key=(*cell.stream, i))``, so a cell's
rows depend on nothing but the config: not on the backend, the worker count, the order in
which cells finish, nor on which other cells the sweep holds. A cell is written once it is
complete; an interrupted sweep keeps its finished cells and resumes from them.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import FrameType
from typing import Any, Literal, Protocol

from rfseek._numba_cache import raise_outside_compiler
from rfseek.engine import EpisodeSpec, default_workers, run_batch
from rfseek.errors import ConfigError, RfseekError, Terminated

from .config import Cell, SweepConfig, build_cells
from .store import CellSummary, SweepStore

__all__ = [
    "BACKENDS",
    "SweepMonitor",
    "SweepOutcome",
    "Terminated",
    "run_cell",
    "run_sweep",
    "signals_between_episodes",
    "sigterm_as_interrupt",
]

BACKENDS = ("local", "dask")
CHUNKS_PER_WORKER = 32  # episodes per run_batch call = 32 × workers: Ctrl-C waits ≤ one chunk


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """While inside, SIGTERM raises ``Terminated`` (a ``KeyboardInterrupt``) in the main thread.

    The previous handler is restored on exit. Outside the main thread (where handlers cannot
    be installed) this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        raise_outside_compiler(signum, frame, Terminated)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _raised_by(signum: int) -> KeyboardInterrupt:
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


@contextmanager
def signals_between_episodes() -> Iterator[Callable[[], None]]:
    """While inside, SIGINT and SIGTERM are only noted; the yielded check raises them.

    The local sweep calls the check after each episode, so the interrupt (``KeyboardInterrupt``
    or ``Terminated``) is raised where the episode's results are written, never inside numba's
    compiler or cache loader, a lock's wait, a file write or the store's bookkeeping. A second
    signal raises at once. On a normal exit a noted signal is raised; the previous handlers are
    restored either way. Outside the main thread the check never raises.
    """
    noted: list[int] = []

    def check() -> None:
        if noted:
            raise _raised_by(noted[0])

    if threading.current_thread() is not threading.main_thread():
        yield check
        return

    def note(signum: int, frame: FrameType | None) -> None:
        noted.append(signum)
        if len(noted) > 1:  # asked twice: stop now (outside the compiler)
            raise_outside_compiler(signum, frame, lambda: _raised_by(signum))

    previous = [(s, signal.signal(s, note)) for s in (signal.SIGINT, signal.SIGTERM)]
    try:
        yield check
    finally:
        for number, handler in previous:
            signal.signal(number, handler)
    check()


class _Checked:
    """A monitor that raises a noted signal after each episode it reports."""

    def __init__(self, monitor: SweepMonitor, check: Callable[[], None]) -> None:
        self.monitor, self.check = monitor, check

    def start(self, total_episodes: int, done_episodes: int) -> None:
        self.monitor.start(total_episodes, done_episodes)

    def cell(self, cell_id: str) -> None:
        self.monitor.cell(cell_id)

    def advance(self, episodes: int) -> None:
        self.monitor.advance(episodes)
        self.check()


class SweepMonitor(Protocol):
    """What a sweep reports while it runs (the CLI draws a progress bar from it)."""

    def start(self, total_episodes: int, done_episodes: int) -> None:
        """Called once: episodes in the whole sweep, and those already stored."""

    def cell(self, cell_id: str) -> None:
        """A cell starts (local backend) or was stored (dask backend)."""

    def advance(self, episodes: int) -> None:
        """``episodes`` more episodes are done (called from worker threads)."""


class _Silent:
    def start(self, total_episodes: int, done_episodes: int) -> None:
        pass

    def cell(self, cell_id: str) -> None:
        pass

    def advance(self, episodes: int) -> None:
        pass


@dataclass(frozen=True)
class SweepOutcome:
    """What a finished sweep left in its folder."""

    root: Path
    ran: tuple[str, ...]  # cells run now
    skipped: tuple[str, ...]  # cells already stored (resume)
    summaries: tuple[CellSummary, ...]  # every cell, config order
    walls_s: Mapping[str, float] = field(default_factory=dict)  # cell id → its run time [s]


def run_cell(
    spec: EpisodeSpec,
    n_episodes: int,
    seed: int,
    stream: Sequence[int],
    *,
    workers: int | None = None,
    monitor: SweepMonitor | None = None,
) -> list[dict[str, float | int | bool]]:
    """All episodes of one cell as rows, in chunks (the rows do not depend on the chunking)."""
    n_workers = workers or default_workers()
    chunk = max(1, CHUNKS_PER_WORKER * n_workers)
    progress = monitor.advance if monitor is not None else None
    rows: list[dict[str, float | int | bool]] = []
    for first in range(0, n_episodes, chunk):
        k = min(chunk, n_episodes - first)
        result = run_batch(
            spec, k, seed, first_episode=first, stream=stream, workers=n_workers, progress=progress
        )
        rows.extend(result.rows())
    return rows


def _cell_task(
    spec: EpisodeSpec, n_episodes: int, seed: int, stream: tuple[int, ...], threads: int
) -> list[dict[str, float | int | bool]]:
    """One dask task: a whole cell, run in the worker."""
    return run_cell(spec, n_episodes, seed, stream, workers=threads)


def _timed_cell_task(
    spec: EpisodeSpec, n_episodes: int, seed: int, stream: tuple[int, ...]
) -> tuple[list[dict[str, float | int | bool]], float]:
    """One cell on one thread in a worker process: its rows and wall time [s]."""
    start = time.perf_counter()
    rows = run_cell(spec, n_episodes, seed, stream, workers=1)
    return rows, time.perf_counter() - start


def run_sweep(
    config: SweepConfig,
    out: str | os.PathLike[str],
    *,
    resume: bool = False,
    workers: int | None = None,
    backend: Literal["local", "dask"] = "local",
    address: str | None = None,
    monitor: SweepMonitor | None = None,
    on_warning: Callable[[str], None] | None = None,
    common_stream: bool = False,
    python_cells_on_processes: bool = False,
) -> SweepOutcome:
    """Run every cell of ``config`` not yet stored in ``out``; rewrite ``summary.csv``.

    Local backend: cells one after another, each on ``workers`` threads (default: all cores).
    Dask backend: one task per cell on the scheduler at ``address`` (default: a local cluster),
    each task on ``workers`` threads (default 1: a dask worker runs as many cells at once as
    it has threads). On ``KeyboardInterrupt`` (and SIGTERM, raised as ``Terminated``) the
    finished cells and their summary are kept, the run's end is recorded in the manifest and
    the interrupt propagates. Local backend: a signal during a cell is acted on after the
    episode running (``signals_between_episodes``; a second one at once), and a cell whose
    last episode had finished is stored first. The store's lock is held until the sweep
    returns or fails. Damaged cell files are reported through ``on_warning`` and run again.

    ``common_stream`` (``rfseek compare``): every cell draws from stream () instead of its
    own, so episode i of every cell flies the same fading field (common random numbers).
    ``python_cells_on_processes`` (local backend): the cells of Python navigators, which hold
    the GIL, run side by side on worker processes, one thread each, before the others.
    """
    if backend not in BACKENDS:
        raise ConfigError(f"--backend must be one of {', '.join(BACKENDS)}; got {backend!r}")
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    if address is not None and backend != "dask":
        raise ConfigError("--address is for --backend dask; add --backend dask or drop it")
    cells = build_cells(config)  # validated before anything is written
    if common_stream:
        cells = [replace(c, stream=()) for c in cells]
    mon: SweepMonitor = monitor if monitor is not None else _Silent()
    SweepStore.check(out, config, resume=resume)  # before a dask cluster starts
    with sigterm_as_interrupt():
        client = _dask_client(address) if backend == "dask" else None
        try:
            with SweepStore.open(out, config, resume=resume, on_warning=on_warning) as store:
                ran, skipped, walls = _run_pending(
                    store, cells, config, client, workers, mon, python_cells_on_processes
                )
                summaries = store.write_summary(cells)
                store.finish()
        finally:
            if client is not None:
                client.close()
    return SweepOutcome(
        root=Path(out), ran=tuple(ran), skipped=skipped, summaries=tuple(summaries), walls_s=walls
    )


def _run_pending(
    store: SweepStore,
    cells: Sequence[Cell],
    config: SweepConfig,
    client: Any,
    workers: int | None,
    mon: SweepMonitor,
    python_cells_on_processes: bool = False,
) -> tuple[list[str], tuple[str, ...], dict[str, float]]:
    """Run the cells not yet stored; on any failure keep the summary of what is stored."""
    done = store.completed()
    pending = [c for c in cells if c.cell_id not in done]
    skipped = tuple(c.cell_id for c in cells if c.cell_id in done)
    mon.start(config.total_episodes, len(skipped) * config.episodes)
    ran: list[str] = []
    walls: dict[str, float] = {}
    try:
        if client is None:
            python = [c for c in pending if not c.spec.compiled]
            n_workers = min(workers or default_workers(), len(python))
            if python_cells_on_processes and n_workers > 1 and len(python) > 1:
                _run_on_processes(store, python, config, n_workers, mon, ran, walls)
            for cell in pending:
                if cell.cell_id in walls:
                    continue
                mon.cell(cell.cell_id)
                start = time.perf_counter()
                with signals_between_episodes() as check:  # a signal stops after an episode
                    rows = run_cell(
                        cell.spec, config.episodes, config.seed, cell.stream, workers=workers,
                        monitor=_Checked(mon, check),
                    )  # fmt: skip
                    store.write_cell(cell, rows)  # a signal noted meanwhile: raised after it
                walls[cell.cell_id] = time.perf_counter() - start
                ran.append(cell.cell_id)
        else:
            ran = _run_on_dask(client, store, pending, config, workers or 1, mon)
    except BaseException:
        try:  # keep what is stored; a second failure (a full disk) must not hide the first
            store.write_summary(cells)
            store.interrupted()
        except (OSError, RfseekError):
            pass
        raise
    return ran, skipped, walls


def _run_on_processes(
    store: SweepStore,
    cells: Sequence[Cell],
    config: SweepConfig,
    n_workers: int,
    monitor: SweepMonitor,
    ran: list[str],
    walls: dict[str, float],
) -> None:
    """Run ``cells`` side by side on spawned processes; store each as it returns."""
    context = multiprocessing.get_context("spawn")  # never fork a threaded parent
    pool = ProcessPoolExecutor(max_workers=n_workers, mp_context=context)
    try:
        futures = {
            pool.submit(_timed_cell_task, c.spec, config.episodes, config.seed, c.stream): c
            for c in cells
        }
        for future in as_completed(futures):
            cell = futures[future]
            rows, wall_s = future.result()
            store.write_cell(cell, rows)
            walls[cell.cell_id] = wall_s
            ran.append(cell.cell_id)
            monitor.cell(cell.cell_id)
            monitor.advance(config.episodes)
    except BaseException:
        # Interrupted: drop the cells still running (they are not stored) and end the workers.
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _dask_client(address: str | None) -> Any:
    """A ``dask.distributed.Client`` for ``address`` (None: a new local cluster)."""
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise ConfigError(
            f"--backend dask needs dask.distributed ({exc}); install it: pip install rfseek[dask]"
        ) from None
    try:
        return Client(address, timeout="15s") if address else Client()
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(
            f"--address {address}: cannot reach a dask scheduler ({exc}); check the address "
            "(tcp://HOST:PORT) and that the scheduler runs"
        ) from None


def _run_on_dask(
    client: Any,
    store: SweepStore,
    pending: Sequence[Cell],
    config: SweepConfig,
    threads: int,
    monitor: SweepMonitor,
) -> list[str]:
    """Submit one task per pending cell; store each as it returns (in any order)."""
    from dask.distributed import as_completed

    by_key: dict[str, Cell] = {}
    futures = []
    for cell in pending:
        future = client.submit(
            _cell_task, cell.spec, config.episodes, config.seed, cell.stream, threads,
            key=f"rfseek-cell-{cell.cell_id}-{os.getpid()}-{id(store)}", pure=False,
        )  # fmt: skip
        by_key[future.key] = cell
        futures.append(future)
    ran: list[str] = []
    try:
        for future in as_completed(futures):
            cell = by_key[future.key]
            store.write_cell(cell, future.result())
            monitor.cell(cell.cell_id)
            monitor.advance(config.episodes)
            ran.append(cell.cell_id)
    except BaseException:
        client.cancel(futures)
        raise
    return ran
