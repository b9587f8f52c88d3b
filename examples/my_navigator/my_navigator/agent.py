"""``best-of-k``: fly the heading of the best of the last k epochs, sometimes a random one.

Use it without installing: ``PYTHONPATH=examples/my_navigator rfseek run --agent
my_navigator.agent:make``; installed (``pip install -e examples/my_navigator``), by the name
of its entry point: ``rfseek compare --agents best-of-k,gradient``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from rfseek.agents import NavigatorView
from rfseek.agents.base import EpochResult, Navigator


@dataclass(frozen=True)
class BestOfLastK:
    """The parameters (a frozen record: one per navigator table, shared by its episodes)."""

    k: int = 4  # epochs remembered
    explore: float = 0.2  # probability of a random heading instead [-]

    def __post_init__(self) -> None:
        if int(self.k) != self.k or self.k < 1:
            raise ValueError(f"k must be an integer >= 1, got {self.k!r}")
        if not 0.0 <= self.explore <= 1.0:
            raise ValueError(f"explore must lie in [0, 1], got {self.explore!r}")

    @property
    def label(self) -> str:
        return "best-of-k"

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> Navigator:
        return _Climber(self)


class _Climber(Navigator):
    """One episode: the (P̄ [dBm], heading flown) of the last k epochs."""

    def __init__(self, params: BestOfLastK) -> None:
        self.params = params
        self.recent: deque[tuple[float, int]] = deque(maxlen=int(params.k))

    def observe(self, result: EpochResult, rng: np.random.Generator) -> None:
        self.recent.append((result.rss_avg_dbm, result.heading_flown))

    def choose(self, rng: np.random.Generator) -> int:
        if rng.random() < self.params.explore:
            return int(rng.integers(0, 8))
        _, heading = max(self.recent)
        return heading


def make(k: int = 4, explore: float = 0.2) -> BestOfLastK:
    """The factory rfseek calls (a config's ``params = {k = 6}`` become its arguments)."""
    return BestOfLastK(k=k, explore=explore)
