"""Model-based navigators per epoch: the compiled loop (``engine.navloop``) against the Python
loop (``engine.pyloop``, what a batch ran before), and 1 against 2 threads (issue 15, item 2).

Run: ``make bench`` (or ``python -m pytest benchmarks/test_bench_navigators.py
--benchmark-only -p no:xdist``). Each benchmark times the compiled batch; ``extra_info`` holds
its epochs/s, the Python loop's on the same episodes in the same process (the before figure:
``pyloop`` and the navigator classes are the code every batch of these navigators ran until
the compiled loops), their ratio (target ≥ 10), and for two threads the ratio to one.
Measurements, not assertions; the results themselves are held identical by
``tests/engine/test_navloop.py``.
"""

from __future__ import annotations

import time

import pytest

from rfseek.agents import make_agent
from rfseek.engine import EpisodeSpec, run_batch
from rfseek.engine.batch import episode_rng
from rfseek.engine.navloop import compiled_runner
from rfseek.engine.pyloop import run_python_episode
from rfseek.world import builtin_map

NAVIGATORS = ("bayes", "bayes-ptx", "gradient", "texplore")
EPISODES = 8  # per round: the first episodes of seed 1 on the paper's office, T_max 3600 s
PLAN = builtin_map("office-120x75")


def _python_epochs_per_s(spec: EpisodeSpec, episodes: int) -> float:
    """Epochs/s of the Python loop on episodes 0..episodes − 1 of seed 1."""
    params = spec.kernel_params()
    epochs = 0
    t0 = time.perf_counter()
    for i in range(episodes):
        rng = episode_rng(1, i)
        table, site = spec.draw_channel(rng)
        epochs += run_python_episode(spec, spec.agent, params, table, site, rng)[0].epochs
    return epochs / (time.perf_counter() - t0)


@pytest.mark.parametrize("name", NAVIGATORS)
def test_bench_navigator_compiled_vs_python_loop(benchmark, name: str) -> None:  # type: ignore[no-untyped-def]
    spec = EpisodeSpec(plan=PLAN, agent=make_agent(name))
    run_batch(spec, 1, seed=1, workers=1)  # compile, and the fields of the first targets
    before = _python_epochs_per_s(spec, EPISODES)
    result = benchmark.pedantic(
        run_batch, args=(spec, EPISODES, 1), kwargs={"workers": 1}, rounds=3
    )
    after = int(result.epochs.sum()) / benchmark.stats.stats.mean
    benchmark.extra_info.update(
        navigator=name,
        epochs=int(result.epochs.sum()),
        python_loop_epochs_per_s=before,
        compiled_epochs_per_s=after,
        speedup=after / before,
        target_speedup=10.0,
    )


@pytest.mark.parametrize("name", NAVIGATORS)
def test_bench_navigator_two_threads(benchmark, name: str) -> None:  # type: ignore[no-untyped-def]
    spec = EpisodeSpec(plan=PLAN, agent=make_agent(name))
    run_batch(spec, 2 * EPISODES, seed=1, workers=1)  # compile; every target's field cached
    t0 = time.perf_counter()
    one = run_batch(spec, 2 * EPISODES, seed=1, workers=1)
    one_s = time.perf_counter() - t0
    result = benchmark.pedantic(
        run_batch, args=(spec, 2 * EPISODES, 1), kwargs={"workers": 2}, rounds=3
    )
    two_s = benchmark.stats.stats.mean
    benchmark.extra_info.update(
        navigator=name,
        epochs=int(result.epochs.sum()),
        one_thread_epochs_per_s=int(one.epochs.sum()) / one_s,
        two_thread_epochs_per_s=int(result.epochs.sum()) / two_s,
        two_vs_one_thread=one_s / two_s,
    )


def _forget_caches(fields: bool) -> None:
    """Empty the compiled ``bayes`` loop's leg caches (they outlive a batch) and, with
    ``fields``, the process's geodesic fields: what a fresh process starts with. Tolerant
    of older code (the bench runs on a worktree of an earlier commit for the before)."""
    from rfseek.engine import navloop
    from rfseek.world import distance

    pool = getattr(navloop, "_LEG_CACHES", None)
    if pool is not None:
        with pool._lock:
            pool._idle.clear()
            pool.nbytes = 0
    if fields:
        cache = distance._GEODESIC_FIELDS
        with cache._lock:
            cache._items.clear()
            cache.nbytes = 0


def main(argv: list[str]) -> None:
    """Old against new on the same episodes, alternated, CPU time (for a busy machine), then
    1 against 2 threads (wall time, the fastest of three alternated runs each).
    ``python benchmarks/test_bench_navigators.py 4 bayes``"""
    n = int(argv[0])
    for name in argv[1:] or NAVIGATORS:
        spec = EpisodeSpec(plan=PLAN, agent=make_agent(name))
        params = spec.kernel_params()
        run_batch(spec, 2 * n, seed=1, workers=1)  # compile, cache the fields
        old_s = new_s = 0.0
        epochs = 0
        for _ in range(2):
            _forget_caches(fields=False)  # bayes: its leg caches start empty each round
            runner = compiled_runner(spec)
            assert runner is not None
            for i in range(n):
                rng = episode_rng(1, i)
                table, site = spec.draw_channel(rng)
                t0 = time.process_time()
                out = run_python_episode(spec, spec.agent, params, table, site, rng)[0]
                old_s += time.process_time() - t0
                rng = episode_rng(1, i)
                table, site = spec.draw_channel(rng)
                t0 = time.process_time()
                runner(params, table, site, rng)
                new_s += time.process_time() - t0
                epochs += out.epochs
        walls: dict[int, list[float]] = {1: [], 2: []}
        for _ in range(3):  # alternated; the fastest of each (a tiny batch is noisy)
            for workers in (1, 2):
                t0 = time.perf_counter()
                run_batch(spec, 2 * n, seed=1, workers=workers)
                walls[workers].append(time.perf_counter() - t0)
        print(
            f"{name}: {epochs} epochs; Python loop {epochs / old_s:.3g} epochs/s, compiled "
            f"{epochs / new_s:.3g} epochs/s: {old_s / new_s:.2f}x; 2 threads vs 1 "
            f"{min(walls[1]) / min(walls[2]):.2f}x",
            flush=True,
        )


def main_cell(argv: list[str]) -> None:
    """CPU time of one compiled batch of N episodes (seed 1) from a cold start (compiled on
    2 episodes of seed 2, then no cached field or leg): a cell's first batch, where the
    fields and ``bayes``' leg caches meet what recurs across its episodes. With
    ``--python``, the Python loop on the same episodes from a cold start too, and the ratio.
    ``python benchmarks/test_bench_navigators.py cell 40 --python bayes bayes-ptx``"""
    python = "--python" in argv
    argv = [a for a in argv if a != "--python"]
    n = int(argv[0])
    for name in argv[1:] or NAVIGATORS:
        spec = EpisodeSpec(plan=PLAN, agent=make_agent(name))
        run_batch(spec, 2, seed=2, workers=1)
        _forget_caches(fields=True)
        t0 = time.process_time()
        result = run_batch(spec, n, seed=1, workers=1)
        cpu_s = time.process_time() - t0
        epochs = int(result.epochs.sum())
        line = (f"{name}: {n} episodes, {epochs} epochs, compiled {cpu_s:.2f} s CPU, "
                f"{epochs / cpu_s:.3g} epochs/s")  # fmt: skip
        if python:
            _forget_caches(fields=True)
            old_s = _python_cpu_s(spec, n)
            line += (f"; Python loop {old_s:.2f} s CPU, {epochs / old_s:.3g} epochs/s: "
                     f"{old_s / cpu_s:.2f}x")  # fmt: skip
        print(line, flush=True)


def _python_cpu_s(spec: EpisodeSpec, episodes: int) -> float:
    """CPU time of the Python loop on episodes 0..episodes − 1 of seed 1."""
    params = spec.kernel_params()
    t0 = time.process_time()
    for i in range(episodes):
        rng = episode_rng(1, i)
        table, site = spec.draw_channel(rng)
        run_python_episode(spec, spec.agent, params, table, site, rng)
    return time.process_time() - t0


def main_fields(argv: list[str]) -> None:
    """Thread CPU time per geodesic field of the office: ``grid_dijkstra`` against SciPy's
    Dijkstra on ``free_cell_graph`` (what ``geodesic_field`` ran before), N targets, three
    rounds. ``python benchmarks/test_bench_navigators.py fields 100``"""
    import numpy as np
    from scipy.sparse import csgraph

    from rfseek.world.distance import free_cell_graph, free_cells, grid_dijkstra

    n = int(argv[0])
    edges, edge_m = free_cells(PLAN)
    nx = PLAN.walls.shape[1]
    graph = free_cell_graph(PLAN)
    targets = np.flatnonzero(edges)[:: max(1, int(np.count_nonzero(edges)) // n)][:n]
    field = np.empty(edges.shape[0])
    grid_dijkstra(edges, nx, edge_m, int(targets[0]), field)  # compile
    for _ in range(3):
        t0 = time.thread_time()
        for t in targets:
            grid_dijkstra(edges, nx, edge_m, int(t), field)
        ours = (time.thread_time() - t0) / len(targets)
        t0 = time.thread_time()
        for t in targets:
            csgraph.dijkstra(graph, directed=False, indices=int(t))
        scipy = (time.thread_time() - t0) / len(targets)
        print(f"grid_dijkstra {ours * 1e3:.2f} ms, SciPy {scipy * 1e3:.2f} ms a field "
              f"({scipy / ours:.1f}x)", flush=True)  # fmt: skip


if __name__ == "__main__":
    import sys

    if sys.argv[1:2] == ["cell"]:
        main_cell(sys.argv[2:])
    elif sys.argv[1:2] == ["fields"]:
        main_fields(sys.argv[2:])
    else:
        main(sys.argv[1:])
