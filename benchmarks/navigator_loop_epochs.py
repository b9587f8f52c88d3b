"""Epochs/s of a model-based navigator's Python loop or compiled loop, on any commit since
4ee5072 (issue 15's before), so that old and new can be alternated on a busy machine.

``PYTHONPATH=<worktree>/src python benchmarks/navigator_loop_epochs.py 4 python texplore``
(or ``compiled``, which needs ``engine/navloop.py``): the first N episodes of seed 1 on the
office, T_max 3600 s, thread CPU time of the episode calls only, three passes, the best
printed last. The same episodes on every commit whose channel draws them alike (4ee5072
and 122ebe8 both give 3104 epochs for four ``texplore`` episodes).

``... 4 compiled bayes --cold-legs``: ``bayes``' leg caches (which outlive a batch) emptied
before each pass, so that no pass reads back the legs of the warm-up or of an earlier pass
(a short batch of new episodes); the fields stay cached after the first pass, as for the
Python loop.
"""

from __future__ import annotations

import sys
import time

from rfseek.agents import make_agent
from rfseek.engine import EpisodeSpec, run_batch
from rfseek.engine.batch import episode_rng
from rfseek.engine.pyloop import run_python_episode
from rfseek.world import builtin_map


def _forget_legs() -> None:
    """Empty the compiled ``bayes`` loop's idle leg caches (absent before 122ebe8)."""
    try:
        from rfseek.engine import navloop
    except ImportError:
        return
    pool = getattr(navloop, "_LEG_CACHES", None)
    if pool is not None:
        with pool._lock:
            pool._idle.clear()
            pool.nbytes = 0


def main(argv: list[str]) -> None:
    cold_legs = "--cold-legs" in argv
    argv = [a for a in argv if a != "--cold-legs"]
    n, mode = int(argv[0]), argv[1]
    name = argv[2] if len(argv) > 2 else "texplore"
    spec = EpisodeSpec(plan=builtin_map("office-120x75"), agent=make_agent(name))
    params = spec.kernel_params()
    run_batch(spec, 1, seed=1, workers=1)  # compile
    new_api = hasattr(spec, "draw_channel")  # after 4ee5072: the site, and draw_channel
    if mode == "compiled":
        from rfseek.engine.navloop import compiled_runner

        runner = compiled_runner(spec)
        assert runner is not None
    best = 0.0
    for rnd in range(3):
        if cold_legs:
            _forget_legs()
        cpu_s, epochs = 0.0, 0
        for i in range(n):
            rng = episode_rng(1, i)
            if new_api:
                table, site = spec.draw_channel(rng)
            else:
                table, site = spec.channel.fading.draw(rng).table, None
            t0 = time.thread_time()
            if mode == "compiled":
                out = runner(params, table, site, rng)
            elif new_api:
                out = run_python_episode(spec, spec.agent, params, table, site, rng)[0]
            else:
                out = run_python_episode(spec, spec.agent, params, table, rng)[0]
            cpu_s += time.thread_time() - t0
            epochs += int(out[2])
        best = max(best, epochs / cpu_s)
        print(f"pass {rnd}: {epochs} epochs, {cpu_s:.2f} s, {epochs / cpu_s:.4g} epochs/s")
    print(f"{mode} {name}: best {best:.4g} epochs/s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
