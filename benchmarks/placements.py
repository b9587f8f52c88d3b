"""``bayes-robust`` on held-out source placements: per placement, the median time / oracle.

The realistic preset has one start and one source, so a planner tuned on it may be tuned to
that pair (issue 13). This draws K source placements from the free cells inside the rooms of
``office-rooms-120x75`` with ``numpy.random.default_rng(placement_seed)`` (cells within r_v
of the start left out; the start is the preset's), and runs the realistic preset's world at
one speed and window on each, for every variant of ``RobustBayesAgent`` named:

    PYTHONPATH=<worktree>/src python benchmarks/placements.py run --placement-seed 1 \\
        --placements 10 --episodes 2 --out runs.jsonl commit='{"planner": "commit"}' \\
        info='{"planner": "info"}'

(``--source-m X,Y`` instead of drawn placements: those sources, e.g. the preset's
117.75,72.75; ``--seed`` the episode seed, default 0; ``--speed-mps`` 4, ``--window-s`` 1,
``--t-max-s`` 600 by default; ``--first-episode F``: episodes F .. F + N − 1.) One JSON line
per placement and variant: the placement, each episode's time / oracle ratio, success and
metres, and the median ratio. Episode i of a placement is episode i of ``rfseek compare
--preset realistic --agents bayes-robust --speeds-mps V --windows-s W --episodes N --seed S
--t-max-s T --source-m X,Y`` (it draws from ``(seed, i)``), so one placement can be re-run
or traced there. Lines already in ``--out`` for the same (placement seed, placement, variant,
first episode, episodes, seed, speed, window) are skipped, so a run cut short resumes. Keep
one file per speed, window and episode seed: ``pair`` pools a variant's episodes at a
placement over the file's lines.

    python benchmarks/placements.py pair runs.jsonl commit info

pairs two variants per placement: how many placements the second is better / worse in (by
the per-placement median ratio), the median of the per-placement ratios, and the Wilcoxon
signed-rank test on the per-placement log ratios (two-sided, ties dropped).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy import ndimage, stats

from rfseek.agents.bayes_robust import RobustBayesAgent
from rfseek.engine import run_batch
from rfseek.experiments.cells import build_cells
from rfseek.experiments.presets import realistic_preset
from rfseek.world import office_rooms_floor
from rfseek.world.maps import office_floor

SUCCESS_RADIUS_M = 5.0  # r_v of the realistic preset (its radius rule)


def room_cells_m() -> np.ndarray:
    """(N, 2) centres [m] of the free cells inside the rooms of ``office-rooms-120x75``: the
    interiors of the solid blocks of ``office-120x75`` (which ``office_rooms_floor`` turns
    into rooms), free on the rooms floor, none within r_v of the start."""
    base = office_floor()
    rooms = office_rooms_floor()
    ny, nx = base.shape
    labels, _ = ndimage.label(base.walls)
    inside = np.zeros((ny, nx), dtype=np.bool_)
    for rows, cols in ndimage.find_objects(labels):
        if rows.start > 0 and cols.start > 0 and rows.stop < ny and cols.stop < nx:
            inside[rows.start + 1 : rows.stop - 1, cols.start + 1 : cols.stop - 1] = True
    iy, ix = np.nonzero(inside & ~rooms.walls)
    xy = (np.stack([ix, iy], axis=1) + 0.5) * rooms.cell_m
    sx, sy = rooms.start_m
    return xy[np.hypot(xy[:, 0] - sx, xy[:, 1] - sy) > SUCCESS_RADIUS_M]


def placements(seed: int, k: int) -> list[tuple[float, float]]:
    """K room cells drawn without replacement by ``default_rng(seed)`` [m]."""
    cells = room_cells_m()
    if not 1 <= k <= cells.shape[0]:
        raise SystemExit(f"placements: --placements must be in 1..{cells.shape[0]}, got {k}")
    pick = np.random.default_rng(seed).choice(cells.shape[0], size=k, replace=False)
    return [(float(cells[i, 0]), float(cells[i, 1])) for i in pick]


def spec_for(source_m: tuple[float, float], args: argparse.Namespace, agent: RobustBayesAgent):
    """The realistic preset's cell at one speed and window, with this source and agent."""
    changes = {
        "speeds_mps": [args.speed_mps],
        "windows_s": [args.window_s],
        "navigators": [{"name": "bayes-robust"}],
        "episodes": args.episodes,
        "episode.t_max_s": args.t_max_s,
        "map.source_m": list(source_m),
    }
    spec = build_cells(realistic_preset().with_changes(changes))[0].spec
    return dataclasses.replace(spec, agent=agent)


def _variants(items: list[str]) -> dict[str, RobustBayesAgent]:
    out = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise SystemExit(f"placements: a variant is NAME='{{json}}', got {item!r}")
        try:
            out[name] = RobustBayesAgent(**json.loads(text))
        except (ValueError, TypeError) as exc:
            raise SystemExit(f"placements: variant {name}: {exc}") from None
    return out


def run(args: argparse.Namespace) -> None:
    variants = _variants(args.variants)
    out = Path(args.out)
    key_fields = ("placement_seed", "source_m", "variant", "first_episode", "episodes", "seed")
    done = set()
    if out.exists():
        for line in out.read_text().splitlines():
            row = json.loads(line)
            done.add(
                tuple(json.dumps(row.get(f, 0)) for f in (*key_fields, "speed_mps", "window_s"))
            )
    if args.source_m:
        sources = [tuple(float(t) for t in text.split(",")) for text in args.source_m]
        if any(len(s) != 2 for s in sources):
            raise SystemExit("placements: --source-m is X,Y [m]")
    elif args.placement_seed is None:
        raise SystemExit("placements: give --placement-seed S or --source-m X,Y")
    else:
        sources = placements(args.placement_seed, args.placements)
    for source in sources:
        for name, agent in variants.items():
            row = {
                "placement_seed": None if args.source_m else args.placement_seed,
                "source_m": list(source),
                "variant": name,
                "first_episode": args.first_episode,
                "episodes": args.episodes,
                "seed": args.seed,
                "speed_mps": args.speed_mps,
                "window_s": args.window_s,
            }
            if tuple(json.dumps(row[f]) for f in (*key_fields, "speed_mps", "window_s")) in done:
                continue
            t0 = time.process_time()
            spec = spec_for(source, args, agent)
            r = run_batch(
                spec, args.episodes, args.seed, first_episode=args.first_episode, workers=1
            )
            ratios = (np.asarray(r.time_s) / r.oracle_time_s).tolist()
            row.update(
                agent=dataclasses.asdict(agent),
                ratios=[round(x, 4) for x in ratios],
                success=[bool(s) for s in r.success],
                metres=[round(float(m), 1) for m in r.metres_flown],
                median_ratio=round(float(np.median(ratios)), 4),
                cpu_s=round(time.process_time() - t0, 1),
            )
            with out.open("a") as f:
                f.write(json.dumps(row) + "\n")
            print(f"{name:>12} {source} median {row['median_ratio']:.2f} {row['ratios']}")


def pair(args: argparse.Namespace) -> None:
    rows = [json.loads(line) for line in Path(args.runs).read_text().splitlines()]
    by: dict[tuple[str, tuple[float, ...]], dict] = {}
    for row in rows:  # the episodes of one (variant, placement), over runs of several chunks
        pooled = by.setdefault(
            (row["variant"], tuple(row["source_m"])), {"ratios": [], "success": []}
        )
        pooled["ratios"] += row["ratios"]
        pooled["success"] += row["success"]
    for pooled in by.values():
        pooled["median_ratio"] = float(np.median(pooled["ratios"]))
    sources = [s for (v, s) in by if v == args.base and (args.other, s) in by]
    if not sources:
        raise SystemExit(f"placements: no placement has both {args.base} and {args.other}")
    base = np.array([by[(args.base, s)]["median_ratio"] for s in sources])
    other = np.array([by[(args.other, s)]["median_ratio"] for s in sources])
    diff = np.log(other) - np.log(base)
    better, worse = int((diff < 0).sum()), int((diff > 0).sum())
    nonzero = diff[diff != 0.0]
    p = float(stats.wilcoxon(nonzero).pvalue) if nonzero.size else math.nan
    ok = [all(by[(v, s)]["success"]) for v in (args.base, args.other) for s in sources]
    for s, b, o in zip(sources, base, other, strict=True):
        print(f"  ({s[0]:6.2f}, {s[1]:5.2f}) m  {args.base} {b:5.2f}  {args.other} {o:5.2f}")
    print(
        f"{len(sources)} placements: {args.other} better in {better}, worse in {worse}, "
        f"same in {len(sources) - better - worse}; median of medians {args.base} "
        f"{np.median(base):.2f}× / {args.other} {np.median(other):.2f}×; geometric mean of "
        f"{args.other}/{args.base} {math.exp(diff.mean()):.3f}; Wilcoxon signed-rank on the "
        f"log ratios p = {p:.3f}; every episode succeeded: {all(ok)}"
    )


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("--placement-seed", type=int, default=None)
    r.add_argument("--placements", type=int, default=10)
    r.add_argument("--episodes", type=int, default=2)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--first-episode", type=int, default=0)
    r.add_argument("--speed-mps", type=float, default=4.0)
    r.add_argument("--window-s", type=float, default=1.0)
    r.add_argument("--t-max-s", type=float, default=600.0)
    r.add_argument("--source-m", action="append", help="X,Y [m] instead of drawn placements")
    r.add_argument("--out", required=True)
    r.add_argument("variants", nargs="+", help="NAME='{json of RobustBayesAgent fields}'")
    p = sub.add_parser("pair")
    p.add_argument("runs")
    p.add_argument("base")
    p.add_argument("other")
    args = ap.parse_args(argv)
    if args.command == "run":
        run(args)
    else:
        pair(args)


if __name__ == "__main__":
    main(sys.argv[1:])
