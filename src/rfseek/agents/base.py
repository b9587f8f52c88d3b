"""Navigators that run in Python around the compiled epoch kernel: the navigator protocol.

The paper's tabular learners run entirely inside the compiled episode loop. Navigators that
need richer state (a tree model, a particle filter, a planner on the map) implement
``Navigator`` instead: the engine's Python episode loop (``rfseek.engine.pyloop``) calls the
same epoch kernel for the physics and hands the navigator one ``EpochResult`` per epoch.
This is also the protocol of your own navigator (docs/model.md §4.10):

- **A record** (``PythonAgent``): a frozen parameter record with a ``label`` (text) and
  ``navigator(view, rng)``, which makes a fresh ``Navigator`` for each episode. One record
  serves every episode of a cell, possibly in several processes: keep episode state in the
  ``Navigator``, never in the record.
- **What it receives**: a ``NavigatorView`` (``rfseek.agents.view``), not the episode spec:
  it knows the floor plan's walls, its start and own position (odometry: it knows where it
  flew) and the channel's *model* (``NavigatorView.channel``: path loss, transmit power,
  fading statistics), but never the source position, the oracle or the fading realisation;
  the view does not hold them. After every epoch, the random first one included,
  ``observe(result, rng)`` gets that epoch's ``EpochResult``.
- **What it returns**: ``choose(rng)`` returns the next heading, an integer 0..7 (a·45°
  counter-clockwise from east); the obstacle rule may fly another (``heading_flown``).
- **Seeding**: every random draw comes from ``rng``, the episode's generator passed to every
  call (``engine.batch.episode_rng``), never from a generator of its own; so an episode's
  result depends on the seed and the episode index only, not on the worker count.
- **A factory** (for ``--agent package.module:factory`` and the entry-point group
  ``rfseek.navigators``): a callable taking no arguments, or keyword arguments only (a
  config table's parameters), that returns the record (``agents/plugins.py``).
- **Its label in tables**: ``compare`` and the sweep summaries show the name it was given
  (``package.module:factory`` or the entry point's name); a sweep's cell files use its
  ``label`` from the config, or the name made file-name safe; ``rfseek fly`` prints the
  record's own ``label``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from .view import NavigatorView


@dataclass(frozen=True)
class EpochResult:
    """What a navigator observes after one epoch (positions are its own odometry).

    Attributes:
        time_s: flight time at the end of the epoch [s].
        x_m, y_m: position at the end of the epoch [m].
        heading_chosen: the heading the navigator asked for (0..7, a·45° CCW from east).
        heading_flown: the heading actually flown after the obstacle rule.
        flown_m: metres flown in the epoch [m].
        redraws: blocked headings re-drawn by the obstacle rule.
        rss_avg_dbm: the window-averaged RSS P̄ [dBm].
        state: the 0-based Table 1 state of P̄ (0 is s = 1).
        reward_db: P̄ minus the previous epoch's P̄ [dB] (0 for the first epoch).
        samples_dbm: (n,) the window's RSS samples [dBm].
        first: True for the random first epoch.
    """

    time_s: float
    x_m: float
    y_m: float
    heading_chosen: int
    heading_flown: int
    flown_m: float
    redraws: int
    rss_avg_dbm: float
    state: int
    reward_db: float
    samples_dbm: npt.NDArray[np.float64]
    first: bool


class Navigator(ABC):
    """One episode's navigator: mutable state, created fresh per episode by its agent."""

    @abstractmethod
    def choose(self, rng: np.random.Generator) -> int:
        """The heading (0..7) for the next epoch."""

    @abstractmethod
    def observe(self, result: EpochResult, rng: np.random.Generator) -> None:
        """Learn from the epoch just flown (also called after the random first epoch)."""

    def q_table(self) -> npt.NDArray[np.float64] | None:
        """The navigator's Q-table for records and plots, if it has one."""
        return None

    def belief(self) -> npt.NDArray[np.float64] | None:
        """(K, 3) [x [m], y [m], probability] of where the source is, if the navigator has one."""
        return None


@runtime_checkable
class PythonAgent(Protocol):
    """A frozen parameter record that makes a fresh ``Navigator`` for each episode."""

    @property
    def label(self) -> str:
        """Short name for tables and figures."""
        ...

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> Navigator:
        """A fresh navigator for one episode seen through ``view`` (no source, no oracle)."""
        ...
