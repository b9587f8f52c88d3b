"""Batches of independent episodes on all cores, reproducible episode by episode.

Episode ``i`` of a batch with root seed ``seed`` draws everything (its fading field first,
then every agent and obstacle draw) from ``Generator(PCG64(SeedSequence(seed,
spawn_key=(*stream, i))))`` — exactly the i-th child of ``SeedSequence(seed).spawn(...)`` —
so its result does not depend on the batch size, the worker count or the order of work.
The compiled episode releases the GIL, so plain threads run its episodes in parallel: the
tabular learners' (``kernel.run_episode``) and those of the built-in navigators with a
compiled episode loop (``engine.navloop``: ``gradient``, ``texplore``, ``texplore-table1``,
``bayes``, ``bayes-ptx``, with results identical to their Python loop). Other Python
navigators hold the GIL, so their batches go to spawned processes, in chunks.
"""

from __future__ import annotations

import functools
import itertools
import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from rfseek.agents import TabularAgent
from rfseek.agents.base import Navigator
from rfseek.errors import ConfigError

from .kernel import LOG_COLUMNS, EpisodeOutcome, EpisodeParams, run_episode
from .navloop import CompiledRunner, compiled_runner
from .pyloop import run_python_episode
from .spec import EpisodeSpec

RESULT_COLUMNS = (
    "episode",
    "time_s",
    "success",
    "epochs",
    "metres_flown",
    "redraws",
    "final_distance_m",
    "oracle_time_s",
    "time_ratio",
)
T = TypeVar("T")

STATE1_COLUMN = "state1_time_s"  # appended under the radius rule only (docs/model.md §5.2)


def result_columns(radius_rule: bool) -> tuple[str, ...]:
    """The per-episode columns: ``RESULT_COLUMNS``, plus the s = 1 time under the radius rule."""
    return (*RESULT_COLUMNS, STATE1_COLUMN) if radius_rule else RESULT_COLUMNS


def episode_rng(seed: int, index: int, stream: Sequence[int] = ()) -> np.random.Generator:
    """The generator of episode ``index`` under root ``seed`` (and an optional sub-stream)."""
    ss = np.random.SeedSequence(seed, spawn_key=(*stream, index))
    return np.random.Generator(np.random.PCG64(ss))


@dataclass(frozen=True)
class EpisodeTrace:
    """What one logged episode did, epoch by epoch (for plots, logs and the env tests).

    Attributes:
        log: (epochs, len(LOG_COLUMNS)) one row per epoch, columns ``LOG_COLUMNS``.
        samples_dbm: (epochs·n,) every RSS sample.
        q: (n_states, 8) the final Q-table.
        belief: (K, 3) [x [m], y [m], probability] of the source, for navigators with one.
    """

    log: npt.NDArray[np.float64]
    samples_dbm: npt.NDArray[np.float64]
    q: npt.NDArray[np.float64]
    belief: npt.NDArray[np.float64] | None = None

    def column(self, name: str) -> npt.NDArray[np.float64]:
        """One log column by name."""
        return self.log[:, LOG_COLUMNS.index(name)]


@dataclass(frozen=True)
class BatchResult:
    """Per-episode outcomes of a batch (arrays of shape (n_episodes,) unless stated)."""

    episode: npt.NDArray[np.int64]
    time_s: npt.NDArray[np.float64]  # flight time at success, or T_max when truncated
    success: npt.NDArray[np.bool_]  # terminated at the source (False = truncated, censored)
    epochs: npt.NDArray[np.int64]
    metres_flown: npt.NDArray[np.float64]
    redraws: npt.NDArray[np.int64]
    final_distance_m: npt.NDArray[np.float64]
    q_tables: npt.NDArray[np.float64]  # (n_episodes, n_states, 8)
    oracle_time_s: float
    # First time [s] P̄ reached s = 1 (NaN: never), kept under the radius rule only; under
    # the paper's rule s = 1 is the success itself and this is None.
    state1_time_s: npt.NDArray[np.float64] | None = None

    @property
    def n(self) -> int:
        """Number of episodes."""
        return int(self.episode.shape[0])

    @property
    def time_ratio(self) -> npt.NDArray[np.float64]:
        """Convergence time over the oracle's time (NaN where truncated; inf where the oracle's
        time is 0, a start inside the success disc)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.success, self.time_s / self.oracle_time_s, np.nan)

    @property
    def columns(self) -> tuple[str, ...]:
        """The columns of ``rows``."""
        return result_columns(self.state1_time_s is not None)

    def rows(self) -> list[dict[str, float | int | bool]]:
        """One dict per episode with the ``columns``."""
        ratio = self.time_ratio
        rows: list[dict[str, float | int | bool]] = [
            {
                "episode": int(self.episode[i]),
                "time_s": float(self.time_s[i]),
                "success": bool(self.success[i]),
                "epochs": int(self.epochs[i]),
                "metres_flown": float(self.metres_flown[i]),
                "redraws": int(self.redraws[i]),
                "final_distance_m": float(self.final_distance_m[i]),
                "oracle_time_s": float(self.oracle_time_s),
                "time_ratio": float(ratio[i]),
            }
            for i in range(self.n)
        ]
        if self.state1_time_s is not None:
            for row, t in zip(rows, self.state1_time_s, strict=True):
                row[STATE1_COLUMN] = float(t)
        return rows


def _episode(
    spec: EpisodeSpec,
    params: EpisodeParams,
    rng: np.random.Generator,
    q: npt.NDArray[np.float64],
    log: npt.NDArray[np.float64],
    samples: npt.NDArray[np.float64],
    runner: CompiledRunner | None = None,
) -> tuple[EpisodeOutcome, Navigator | None]:
    """One episode on the compiled loop, a navigator's compiled loop (``runner``, untraced
    batches only) or the Python loop; ``q`` receives the Q-table."""
    table, site = spec.draw_channel(rng)
    if isinstance(spec.agent, TabularAgent):
        return EpisodeOutcome._make(run_episode(params, table, site, rng, q, log, samples)), None
    if runner is not None:
        return EpisodeOutcome._make(runner(params, table, site, rng)), None
    out, nav = run_python_episode(
        spec, spec.agent, params, table, site, rng, log if log.shape[0] else None,
        samples if samples.shape[0] else None,
    )  # fmt: skip
    q_final = nav.q_table()
    if q_final is not None and q.size:
        q[...] = q_final
    return out, nav


def run_one(
    spec: EpisodeSpec, seed: int, index: int = 0, *, stream: Sequence[int] = ()
) -> tuple[EpisodeOutcome, EpisodeTrace]:
    """Run a single episode with its full trace (a batch of one, plus the log)."""
    params = spec.kernel_params()
    rng = episode_rng(seed, index, stream)
    q = np.zeros((spec.q_rows, 8))
    log = np.full((spec.max_epochs + 1, len(LOG_COLUMNS)), np.nan)
    samples = np.full((spec.max_epochs + 1) * spec.n_samples, np.nan)
    out, nav = _episode(spec, params, rng, q, log, samples)
    epochs = int(out.epochs)
    trace = EpisodeTrace(
        log=log[:epochs],
        samples_dbm=samples[: epochs * spec.n_samples],
        q=q,
        belief=None if nav is None else nav.belief(),
    )
    return out, trace


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


PROCESS_BREAK_EVEN_S = 5.0  # [s] of estimated serial work left before processes pay off


def _python_chunk(
    spec: EpisodeSpec, n: int, seed: int, first: int, stream: tuple[int, ...]
) -> BatchResult:
    """A chunk of a Python navigator's batch (run in a worker process, or here)."""
    return run_batch(spec, n, seed, first_episode=first, stream=stream, workers=1)


def _python_chunk_at(
    spec: EpisodeSpec, seed: int, stream: tuple[int, ...], first: int, n: int
) -> BatchResult:
    """``_python_chunk`` with the chunk's bounds last (``run_chunks_on_processes``' form)."""
    return _python_chunk(spec, n, seed, first, stream)


def run_chunks_on_processes(
    chunk: Callable[[int, int], T],
    first: int,
    n: int,
    n_workers: int,
    progress: Callable[[int], None] | None,
) -> list[T]:
    """Items ``first .. first + n − 1`` in up to 4·``n_workers`` runs of consecutive items on
    spawned processes: ``chunk(lo, count)`` (picklable: a module-level function or a
    ``functools.partial`` of one) returns the part of items lo .. lo + count − 1. Returns
    the parts in the order they finished; ``progress`` gets each part's item count."""
    n_chunks = min(n, 4 * n_workers)
    bounds = first + np.linspace(0, n, n_chunks + 1).round().astype(int)
    parts = []
    context = multiprocessing.get_context("spawn")  # never fork a threaded parent
    with ProcessPoolExecutor(max_workers=n_workers, mp_context=context) as pool:
        futures = {
            pool.submit(chunk, int(lo), int(hi - lo)): int(hi - lo)
            for lo, hi in itertools.pairwise(bounds)
            if hi > lo
        }
        for future in as_completed(futures):
            parts.append(future.result())
            if progress is not None:
                progress(futures[future])
    return parts


def _run_python_batch(
    spec: EpisodeSpec,
    n_episodes: int,
    seed: int,
    first_episode: int,
    stream: tuple[int, ...],
    n_workers: int,
    progress: Callable[[int], None] | None,
) -> BatchResult:
    """A Python navigator's batch: the first episodes here, timed; the rest on processes
    if the time they would take here repays starting the processes (about a second each).
    """
    t0 = time.perf_counter()
    head = _python_chunk(spec, n_workers, seed, first_episode, stream)
    if progress is not None:
        progress(n_workers)
    rest_n = n_episodes - n_workers
    rest_first = first_episode + n_workers
    estimate_s = (time.perf_counter() - t0) / n_workers * rest_n
    if estimate_s < PROCESS_BREAK_EVEN_S:
        rest = run_batch(spec, rest_n, seed, first_episode=rest_first, stream=stream,
                         workers=1, progress=progress)  # fmt: skip
        return _merge([head, rest])
    chunk = functools.partial(_python_chunk_at, spec, seed, stream)
    return _merge([head, *run_chunks_on_processes(chunk, rest_first, rest_n, n_workers, progress)])


def _merge(parts: list[BatchResult]) -> BatchResult:
    """Batches of consecutive episodes, in episode order, as one."""
    parts = sorted((p for p in parts if p.n), key=lambda r: int(r.episode[0]))

    def cat(name: str) -> npt.NDArray[Any]:
        return np.concatenate([getattr(r, name) for r in parts])

    state1 = None if parts[0].state1_time_s is None else cat("state1_time_s")
    return BatchResult(
        episode=cat("episode"),
        time_s=cat("time_s"),
        success=cat("success"),
        epochs=cat("epochs"),
        metres_flown=cat("metres_flown"),
        redraws=cat("redraws"),
        final_distance_m=cat("final_distance_m"),
        q_tables=cat("q_tables"),
        oracle_time_s=parts[0].oracle_time_s,
        state1_time_s=state1,
    )


def run_batch(
    spec: EpisodeSpec,
    n_episodes: int,
    seed: int,
    *,
    first_episode: int = 0,
    stream: Sequence[int] = (),
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> BatchResult:
    """Run episodes ``first_episode .. first_episode + n_episodes − 1`` of a cell.

    ``workers`` (default: all cores) share the work: threads for the compiled learners and the
    navigators with a compiled loop (numba releases the GIL), processes for other Python
    navigators (which hold it), whenever there are enough episodes to repay starting them.
    ``progress`` is called with the number of episodes just finished. Memory does not grow
    with episode length.
    """
    if n_episodes < 0 or int(n_episodes) != n_episodes:
        raise ConfigError(f"n_episodes must be a non-negative integer, got {n_episodes!r}")
    if workers is not None and workers < 1:
        raise ConfigError(f"workers must be >= 1, got {workers!r}")
    n_workers = min(workers or default_workers(), max(1, n_episodes))
    runner = compiled_runner(spec)
    if (
        not isinstance(spec.agent, TabularAgent)
        and runner is None
        and n_workers > 1
        and n_episodes > n_workers
        and not multiprocessing.current_process().daemon  # e.g. a Dask worker process
    ):
        return _run_python_batch(
            spec, n_episodes, seed, first_episode, tuple(stream), n_workers, progress
        )
    params = spec.kernel_params()
    n_states = spec.q_rows
    time_s = np.empty(n_episodes)
    success = np.zeros(n_episodes, dtype=np.bool_)
    epochs = np.zeros(n_episodes, dtype=np.int64)
    metres = np.empty(n_episodes)
    redraws = np.zeros(n_episodes, dtype=np.int64)
    final = np.empty(n_episodes)
    state1 = np.empty(n_episodes)
    q_tables = np.zeros((n_episodes, n_states, 8))
    empty_log = np.empty((0, len(LOG_COLUMNS)))
    empty_samples = np.empty(0)

    def work(k: int) -> int:
        rng = episode_rng(seed, first_episode + k, stream)
        out, _ = _episode(spec, params, rng, q_tables[k], empty_log, empty_samples, runner)
        time_s[k], success[k], epochs[k] = out.time_s, out.success, out.epochs
        metres[k], redraws[k], final[k] = out.metres_flown, out.redraws, out.final_distance_m
        state1[k] = out.state1_time_s
        if progress is not None:
            progress(1)
        return k

    if n_workers == 1:
        for k in range(n_episodes):
            work(k)
    else:
        with ThreadPoolExecutor(max_workers=n_workers) as pool:
            for _ in pool.map(work, range(n_episodes)):
                pass
    return BatchResult(
        episode=np.arange(first_episode, first_episode + n_episodes, dtype=np.int64),
        time_s=time_s,
        success=success,
        epochs=epochs,
        metres_flown=metres,
        redraws=redraws,
        final_distance_m=final,
        q_tables=q_tables,
        oracle_time_s=spec.oracle_time_s,
        state1_time_s=state1 if spec.success == "radius" else None,
    )
