"""Trained policies against the built-in navigators, with the engine's censored statistics.

    python examples/trained_policies.py ppo-toy.zip dqn-toy.zip --against q-varying,bayes \
        --episodes 100 --seed 1000 [--source-m X,Y]

Every navigator flies the same episodes (root seed ``--seed``: its fading fields, first
headings and re-draws) of the world the first policy was trained in (its map, channel,
episode rules, speed and window, read from the policy file; ``--source-m`` moves the source,
which a policy cannot see: it was trained with the source in one place). The table gives the success
rate, the median time over all episodes with truncated ones ranked last (``> T_max`` when
the median falls among them) and its ratio to the oracle, and the mean over successes:
``rfseek.engine.summarize``, as ``rfseek run`` and ``rfseek compare`` report. Until the
command line takes ``--agent sb3:FILE`` this is the way to put a policy in the table.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections.abc import Sequence

from rfseek.agents import make_agent
from rfseek.agents.sb3_policy import load_policy, read_policy_meta
from rfseek.engine import EpisodeSpec, Summary, run_batch, summarize
from rfseek.experiments.config import validate_run


def _time(value: float) -> str:
    return "> T_max" if math.isinf(value) else ("–" if math.isnan(value) else f"{value:.0f} s")


def row(label: str, s: Summary, wall_s: float) -> str:
    """One markdown table row of a navigator's summary."""
    ratio = s.median_time_s / s.oracle_time_s
    ratio_text = "–" if math.isinf(ratio) else f"{ratio:.2f}×"
    median = _time(s.median_time_s)
    if not math.isinf(s.median_time_s):
        median += f" ({_time(s.median_time_ci_low_s)}–{_time(s.median_time_ci_high_s)})"
    return (
        f"| {label} | {s.success_rate:.0%} ({s.success_ci_low:.0%}–{s.success_ci_high:.0%}) "
        f"| {median} | {ratio_text} | {_time(s.mean_time_s)} | {wall_s:.0f} s |"
    )


def main(argv: Sequence[str] | None = None) -> None:
    """Print the comparison table (markdown)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policies", nargs="+", help="policy files written by rfseek train")
    parser.add_argument("--against", default="q-varying,bayes", help="built-in navigators")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=1000, help="root seed of the episodes")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument(
        "--source-m", default=None, help="move the source to 'x,y' [m] (a world not trained in)"
    )
    args = parser.parse_args(argv)
    data = read_policy_meta(args.policies[0])["world"]
    if args.source_m is not None:
        data["map"]["source_m"] = [float(v) for v in args.source_m.split(",")]
    world = validate_run(data)
    spec: EpisodeSpec = world.build_spec()
    agents = [load_policy(p) for p in args.policies]
    agents += [make_agent(name) for name in args.against.split(",") if name]  # type: ignore[misc]
    print(
        f"{spec.plan.name}, v = {spec.speed_mps:g} m/s, T_S = {spec.window_s:g} s, "
        f"T_max = {spec.t_max_s:g} s, success by {spec.success}; {args.episodes} episodes, "
        f"seed {args.seed}; oracle {spec.oracle_time_s:.1f} s\n"
    )
    print("| navigator | success (95 % CI) | median time (95 % CI) | median / oracle "
          "| mean time (successes) | wall |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for agent in agents:
        start = time.perf_counter()
        result = run_batch(
            dataclasses.replace(spec, agent=agent), args.episodes, args.seed, workers=args.workers
        )
        print(row(agent.label, summarize(result), time.perf_counter() - start), flush=True)


if __name__ == "__main__":
    main()
