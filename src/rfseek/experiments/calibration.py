"""The calibration study: ε, γ and the α schedule of the Fig. 4a learner, and how to pick one.

docs/model.md §4 marks ε, γ and the varying-α schedule as *assumed* (its first guess: ε 0.1, γ 0.9,
α 0.1 at s' = 10 rising to 1.0 at s' = 1; rounds 1–3 moved α to 0.1 → 0.2, rounds 4–5 to the
tuned 0.04 → 0.035, ε 0.002, γ 0.35). The
``calibration`` preset varies them one at a time around the current defaults (the ``default``
navigator), on the paper's map, channel and speeds, at the windows where the paper's obstacle
rule leaves the source reachable at every speed (v·T_S < 6 m). The preset itself is built
in ``rfseek.experiments.presets`` (``calibration_preset``) from the settings here.

``pick_best`` reads a stored summary and ranks the settings: in every cell (speed × window)
the navigators are ranked by the best-window key of docs/model.md §5.5 (censored median time,
then higher success rate, then lower mean time of the successes; equal keys share their
mean rank), and the best setting has the lowest mean rank. It also counts, against
``default``, the cells it wins and loses by disjoint 95 % intervals (``claims.compare``), so
a "best" that is no better than the default within the noise is reported as such.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from scipy import stats

from rfseek.errors import ConfigError

from .best import best_key
from .claims import compare
from .store import CellSummary

__all__ = [
    "CALIBRATION_EPISODES",
    "CALIBRATION_WINDOWS_S",
    "DEFAULT_LABEL",
    "CalibrationChoice",
    "calibration_navigators",
    "pick_best",
]

DEFAULT_LABEL = "default"
CALIBRATION_WINDOWS_S = (0.5, 1.0)  # [s]: v·T_S ≤ 4 m at v ≤ 4 m/s, below the lattice limit
CALIBRATION_EPISODES = 300  # per cell
EPSILONS = (0.02, 0.05, 0.2, 0.3)  # besides the default (0.1 when chosen)
GAMMAS = (0.5, 0.7, 0.99)  # besides the default (0.9 when chosen)
ALPHA_SCHEDULES: tuple[tuple[str, dict[str, object]], ...] = (
    ("alpha0.3-1", {"alpha_worst": 0.3, "alpha_best": 1.0}),
    ("alpha0.5-1", {"alpha_worst": 0.5, "alpha_best": 1.0}),
    ("alpha0.1-0.5", {"alpha_worst": 0.1, "alpha_best": 0.5}),
    ("fixed0.5", {"learning_rate": "fixed", "alpha": 0.5}),
    ("fixed1", {"learning_rate": "fixed", "alpha": 1.0}),
)


def calibration_navigators() -> list[dict[str, object]]:
    """The default learner and its one-at-a-time variations."""
    navs: list[dict[str, object]] = [{"name": "q-varying", "label": DEFAULT_LABEL}]
    navs += [{"name": "q-varying", "label": f"eps{e:g}", "epsilon": e} for e in EPSILONS]
    navs += [{"name": "q-varying", "label": f"gamma{g:g}", "gamma": g} for g in GAMMAS]
    navs += [{"name": "q-varying", "label": label, **ch} for label, ch in ALPHA_SCHEDULES]
    return navs


@dataclass(frozen=True)
class CalibrationChoice:
    """The chosen setting and the numbers behind the choice."""

    best: str  # navigator label
    mean_rank: dict[str, float]  # label → mean rank over cells (1 = best)
    wins: int  # cells where ``best`` beats the default (disjoint 95 % intervals)
    losses: int  # cells where the default beats ``best``
    cells: int  # cells compared

    @property
    def better_than_default(self) -> bool:
        """Whether the choice beats the default somewhere and loses nowhere."""
        return self.best != DEFAULT_LABEL and self.wins > 0 and self.losses == 0


def _key(row: CellSummary) -> tuple[float, float, float, float]:
    return best_key(row.summary, row.window_s)


def pick_best(rows: Sequence[CellSummary]) -> CalibrationChoice:
    """The setting with the lowest mean rank over the cells (see the module docstring)."""
    cells: dict[tuple[float, float], list[CellSummary]] = {}
    for r in rows:
        cells.setdefault((r.speed_mps, r.window_s), []).append(r)
    if not cells:
        raise ConfigError("no summary rows: run the calibration sweep first")
    ranks: dict[str, list[float]] = {}
    for group in cells.values():
        keys = [_key(r) for r in group]
        order = {key: i for i, key in enumerate(sorted(set(keys)))}
        # Equal keys share their mean rank (1 = best).
        cell_ranks = stats.rankdata([order[key] for key in keys], method="average")
        for r, rank in zip(group, cell_ranks, strict=True):
            ranks.setdefault(r.navigator, []).append(float(rank))
    mean_rank = {label: sum(v) / len(v) for label, v in ranks.items()}
    best = min(mean_rank, key=lambda label: (mean_rank[label], label != DEFAULT_LABEL, label))
    wins = losses = compared = 0
    for group in cells.values():
        mine = next((r for r in group if r.navigator == best), None)
        base = next((r for r in group if r.navigator == DEFAULT_LABEL), None)
        if mine is None or base is None:
            continue
        c = compare(mine, base)
        wins, losses, compared = wins + (c > 0), losses + (c < 0), compared + 1
    return CalibrationChoice(best, mean_rank, wins, losses, compared)
