"""Team navigators: the protocol of navigators that fly K UAVs together (issue 16).

A team navigator flies K UAVs in lockstep: every epoch each UAV asks for a heading, all K fly
their window T_S at the same time, and the team observes every UAV's readings at once (the
measurements are broadcast). It never sees a source position, only what the UAVs measure:

- **A record** (``TeamAgent``): a frozen parameter record with a ``label`` and
  ``team_navigator(view, rng)``, which makes a fresh ``TeamNavigator`` per mission. One record
  serves every mission of a cell, possibly in several processes: keep mission state in the
  ``TeamNavigator``.
- **What it receives**: a ``TeamView``: one ``NavigatorView`` per UAV (walls, that UAV's start,
  the channel *model*, speed, window), the number of sources M, whether readings are one per
  source (packets carry an ID) or the sum of the powers received, and the sources' motion
  model; never the sources' positions or paths.
- **What it returns**: ``choose(rng)`` returns K headings, integers 0..7 (a·45° CCW from
  east), one per UAV; the obstacle rule may fly others (``heading_flown``). The first epoch
  is the engine's random draw unless ``first_headings(rng)`` returns K headings (chosen
  before any reading, from the starts and the floor alone).
- **What it observes**: after every epoch, the first one included,
  ``observe(result, rng)`` gets one ``TeamEpochResult``: every UAV's position, headings,
  window averages and samples, and which sources have been found so far.
- **Seeding**: every draw from ``rng``, the mission's generator, so a mission's result depends
  on the seed and its index only, never on the worker count.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from .view import NavigatorView

SOURCE_MOTIONS = ("still", "walk", "path")
"""How sources move: ``still``; ``walk`` (random waypoints through free space at a walking
speed, never through walls); ``path`` (a scripted path from a file)."""


@dataclass(frozen=True)
class TeamView:
    """What a team navigator may know (no source, no oracle, no fading realisation).

    Attributes:
        uavs: one ``NavigatorView`` per UAV (K of them), each with that UAV's start.
        n_sources: M, the number of sources to find.
        per_source: True when every UAV reads one RSS per source (packets carry the source's
            ID: the default), False when it reads the sum of the powers it receives.
        source_motion: one of ``SOURCE_MOTIONS``.
        walk_speed_mps: (low, high) walking speed of a ``walk`` source [m/s], else None.
        p_tx_dbm: (M,) each source's transmit power [dBm] as the team's channel model knows
            it (a source's own power when it has one: packets carry its ID), or None: the
            channel model's P_tx for every source.
    """

    uavs: tuple[NavigatorView, ...]
    n_sources: int
    per_source: bool
    source_motion: str
    walk_speed_mps: tuple[float, float] | None
    p_tx_dbm: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if not self.uavs:
            raise ValueError("a team needs at least one UAV")
        if self.n_sources < 1:
            raise ValueError(f"n_sources must be >= 1, got {self.n_sources}")
        if self.source_motion not in SOURCE_MOTIONS:
            raise ValueError(f"source_motion must be one of {SOURCE_MOTIONS}")
        if self.p_tx_dbm is not None and len(self.p_tx_dbm) != self.n_sources:
            raise ValueError(f"p_tx_dbm needs one power per source ({self.n_sources})")

    @property
    def n_uavs(self) -> int:
        """K, the number of UAVs."""
        return len(self.uavs)

    @property
    def n_readings(self) -> int:
        """Readings per UAV and epoch: M per source, or 1 when the powers are summed."""
        return self.n_sources if self.per_source else 1


@dataclass(frozen=True)
class TeamEpochResult:
    """What a team observes after one epoch (K UAVs, R = M readings per UAV, or 1 if summed).

    Attributes:
        time_s: mission time at the end of the epoch [s] (the same for every UAV).
        x_m, y_m: (K,) positions at the end of the epoch [m].
        heading_chosen: (K,) the headings asked for (0..7).
        heading_flown: (K,) the headings actually flown after the obstacle rule.
        flown_m: (K,) metres flown in the epoch [m].
        rss_avg_dbm: (K, R) window-averaged RSS per UAV and reading [dBm].
        samples_dbm: (K, R, n) the window's RSS samples [dBm].
        found: (M,) True for the sources found so far (reached by some UAV by the success
            rule; the finding UAV reports it to the team).
        first: True for the random first epoch.
        redraws: (K,) blocked headings re-drawn in this epoch per UAV, or None.
        found_by: (M,) the UAV (0-based) that found each source, −1 while not found, or None.
    """

    time_s: float
    x_m: npt.NDArray[np.float64]
    y_m: npt.NDArray[np.float64]
    heading_chosen: npt.NDArray[np.int64]
    heading_flown: npt.NDArray[np.int64]
    flown_m: npt.NDArray[np.float64]
    rss_avg_dbm: npt.NDArray[np.float64]
    samples_dbm: npt.NDArray[np.float64]
    found: npt.NDArray[np.bool_]
    first: bool
    redraws: npt.NDArray[np.int64] | None = field(default=None)
    found_by: npt.NDArray[np.int64] | None = field(default=None)


class TeamNavigator(ABC):
    """One mission's team navigator: mutable state, created fresh per mission."""

    def first_headings(self, rng: np.random.Generator) -> npt.NDArray[np.int64] | None:
        """(K,) headings of the first epoch, chosen before any reading, or None (the default):
        the engine draws them at random, as a single navigator's first epoch (docs/model.md
        §10.5)."""
        return None

    @abstractmethod
    def choose(self, rng: np.random.Generator) -> npt.NDArray[np.int64]:
        """(K,) headings (0..7) for the next epoch, one per UAV."""

    @abstractmethod
    def observe(self, result: TeamEpochResult, rng: np.random.Generator) -> None:
        """Learn from the epoch just flown (also called after the random first epoch)."""

    def belief(self) -> list[npt.NDArray[np.float64]] | None:
        """Per source, (n, 3) [x [m], y [m], probability] of where it is, if the navigator has
        one (for ``rfseek fly``'s picture)."""
        return None


@runtime_checkable
class TeamAgent(Protocol):
    """A frozen parameter record that makes a fresh ``TeamNavigator`` for each mission."""

    @property
    def label(self) -> str:
        """Short name for tables and figures."""
        ...

    def team_navigator(self, view: TeamView, rng: np.random.Generator) -> TeamNavigator:
        """A fresh team navigator for one mission seen through ``view``."""
        ...
