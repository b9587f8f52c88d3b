"""Independent copies: K single-UAV navigators, each flying alone (docs/model.md §10.7).

``IndependentTeam(agent)`` is the team navigator of K copies of any single-UAV navigator — the
paper's tabular learners (their ε-greedy choice and Q update, the compiled
``tabular.epsilon_greedy`` / ``tabular.q_update``, run per UAV on its own Q-table) or any
``PythonAgent`` (one fresh ``Navigator`` per UAV, made from that UAV's ``NavigatorView``).
The copies share nothing: each sees only its own UAV's reading.

Which reading a single-UAV navigator sees:

- per-source readings: each copy follows one source, the strongest (highest window average)
  among those not yet found at its first epoch, until that source is found (by any UAV);
  then it follows the strongest among the rest, as a new episode from where it is: a tabular
  copy takes its state from the new reading and keeps its Q-table, a Python navigator is made
  afresh from its UAV's view with the start moved to the UAV's position and observes the
  epoch as its first;
- summed readings: the sum, the only reading there is (a copy that has found a source keeps
  hearing it: with summed readings independent copies do not know whom they found).

Its reward is the difference of its last two readings of the source it follows (as alone),
its Table 1 state that of its reading. A tabular copy's update is terminal (no bootstrap) in
the epoch in which its own UAV found a source, as a single episode's last update is;
truncation still bootstraps. With K = M = 1 this is the single-UAV episode, draw for draw.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .base import EpochResult, Navigator, PythonAgent
from .tabular import KIND_Q, TabularAgent, epsilon_greedy, q_update, rss_state
from .team_base import TeamEpochResult, TeamNavigator, TeamView

if TYPE_CHECKING:
    from .view import NavigatorView

__all__ = ["IndependentTeam", "pick_reading"]


def pick_reading(result: TeamEpochResult, k: int) -> int:
    """The reading UAV ``k``'s copy turns to: the strongest among the sources not yet found
    (per-source readings; all of them once every one is found), or the only one (summed)."""
    rss = result.rss_avg_dbm[k]
    if rss.shape[0] == 1:
        return 0
    open_ = ~result.found
    candidates = np.flatnonzero(open_) if open_.any() else np.arange(rss.shape[0])
    return int(candidates[np.argmax(rss[candidates])])


@dataclass(frozen=True)
class IndependentTeam:
    """K independent copies of the single-UAV navigator ``agent`` (see the module doc)."""

    agent: TabularAgent | PythonAgent

    @property
    def label(self) -> str:
        """The copies' label (the single-UAV navigator's)."""
        return self.agent.label

    def team_navigator(self, view: TeamView, rng: np.random.Generator) -> TeamNavigator:
        """Fresh copies for one mission, in UAV order."""
        if isinstance(self.agent, TabularAgent):
            return _TabularCopies(self.agent, view)
        return _PythonCopies(self.agent, view, rng)


def _found_now(
    result: TeamEpochResult, before: npt.NDArray[np.bool_], k: int, source: int | None
) -> bool:
    """True if UAV ``k`` found ``source`` (None: any source) in this epoch."""
    if result.found_by is None:
        return False
    mine = result.found & ~before & (result.found_by == k)
    return bool(mine.any() if source is None else mine[source])


class _Follow:
    """Which reading each copy follows (per-source readings) and when it turns to another."""

    def __init__(self, view: TeamView) -> None:
        self.per_source = view.per_source and view.n_sources > 1
        self.target = np.zeros(view.n_uavs, dtype=np.int64)
        self.found = np.zeros(view.n_sources, dtype=np.bool_)

    def reading(self, result: TeamEpochResult, k: int) -> int:
        """The reading copy ``k`` followed in this epoch (chosen at the first)."""
        if result.first and self.per_source:
            self.target[k] = pick_reading(result, k)
        return int(self.target[k]) if self.per_source else 0

    def terminal(self, result: TeamEpochResult, k: int) -> bool:
        """Copy ``k``'s own UAV found the source it followed (summed: any source)."""
        return _found_now(result, self.found, k, int(self.target[k]) if self.per_source else None)

    def turn(self, result: TeamEpochResult, k: int) -> int | None:
        """The new reading of copy ``k`` if its source has just been found and others remain."""
        if not self.per_source or not result.found[self.target[k]] or result.found.all():
            return None
        self.target[k] = pick_reading(result, k)
        return int(self.target[k])

    def done(self, result: TeamEpochResult) -> None:
        """End of the epoch: remember which sources were found."""
        self.found = result.found.copy()


class _TabularCopies(TeamNavigator):
    """K tabular learners, each with its own Q-table (Algorithm 1 per UAV)."""

    def __init__(self, agent: TabularAgent, view: TeamView) -> None:
        self.agent = agent
        k = view.n_uavs
        self.q = np.zeros((k, agent.n_states, 8))
        self.edges = agent.edges
        self.alpha = agent.alpha_by_state
        self.state = np.zeros(k, dtype=np.int64)
        self.mean = np.zeros(k)
        self.follow = _Follow(view)
        self.rows = np.zeros(k, dtype=np.int64)

    def _row(self, s: int) -> int:
        return s if self.agent.n_states > 1 else 0

    def choose(self, rng: np.random.Generator) -> npt.NDArray[np.int64]:
        out = np.empty(self.q.shape[0], dtype=np.int64)
        for k in range(out.shape[0]):
            row = self._row(int(self.state[k]))
            self.rows[k] = row
            if self.agent.kind_code == KIND_Q:
                out[k] = epsilon_greedy(self.q[k, row], float(self.agent.epsilon), rng)
            else:
                out[k] = int(rng.integers(0, 8))
        return out

    def observe(self, result: TeamEpochResult, rng: np.random.Generator) -> None:
        for k in range(self.q.shape[0]):
            r = self.follow.reading(result, k)
            mean = float(result.rss_avg_dbm[k, r])
            s_next = int(rss_state(mean, self.edges))
            if not result.first and self.agent.kind_code == KIND_Q:
                q_update(
                    self.q[k], int(self.rows[k]), int(result.heading_flown[k]),
                    mean - float(self.mean[k]), self._row(s_next), float(self.alpha[s_next]),
                    float(self.agent.gamma), self.follow.terminal(result, k),
                )  # fmt: skip
            turned = self.follow.turn(result, k)
            if turned is not None:  # a new episode from here, on the next source
                mean = float(result.rss_avg_dbm[k, turned])
                s_next = int(rss_state(mean, self.edges))
            self.state[k] = s_next
            self.mean[k] = mean
        self.follow.done(result)

    def q_tables(self) -> npt.NDArray[np.float64]:
        """(K, n_states, 8) the copies' Q-tables."""
        return self.q


class _PythonCopies(TeamNavigator):
    """K copies of a Python navigator, each made from its own UAV's view."""

    def __init__(self, agent: PythonAgent, view: TeamView, rng: np.random.Generator) -> None:
        self.agent = agent
        self.navs: list[Navigator] = [agent.navigator(v, rng) for v in view.uavs]
        self.views: tuple[NavigatorView, ...] = view.uavs
        self.edges = TabularAgent().edges  # the state Python navigators see (EpisodeSpec's)
        self.mean = np.zeros(len(self.navs))
        self.follow = _Follow(view)

    def choose(self, rng: np.random.Generator) -> npt.NDArray[np.int64]:
        return np.array([int(nav.choose(rng)) for nav in self.navs], dtype=np.int64)

    def _epoch(self, result: TeamEpochResult, k: int, r: int, first: bool) -> EpochResult:
        mean = float(result.rss_avg_dbm[k, r])
        redraws = 0 if result.redraws is None else int(result.redraws[k])
        return EpochResult(
            time_s=float(result.time_s), x_m=float(result.x_m[k]), y_m=float(result.y_m[k]),
            heading_chosen=int(result.heading_chosen[k]),
            heading_flown=int(result.heading_flown[k]), flown_m=float(result.flown_m[k]),
            redraws=redraws, rss_avg_dbm=mean, state=int(rss_state(mean, self.edges)),
            reward_db=0.0 if first else mean - float(self.mean[k]),
            samples_dbm=np.array(result.samples_dbm[k, r]), first=first,
        )  # fmt: skip

    def observe(self, result: TeamEpochResult, rng: np.random.Generator) -> None:
        for k, nav in enumerate(self.navs):
            r = self.follow.reading(result, k)
            nav.observe(self._epoch(result, k, r, result.first), rng)
            self.mean[k] = float(result.rss_avg_dbm[k, r])
            turned = self.follow.turn(result, k)
            if turned is not None:  # a new episode from here, on the next source
                here = (float(result.x_m[k]), float(result.y_m[k]))
                fresh = self.agent.navigator(replace(self.views[k], start_m=here), rng)
                fresh.observe(self._epoch(result, k, turned, True), rng)
                self.navs[k] = fresh
                self.mean[k] = float(result.rss_avg_dbm[k, turned])
        self.follow.done(result)

    def uav_beliefs(self) -> list[npt.NDArray[np.float64] | None]:
        """Each copy's own belief (one per UAV, not per source: the copies do not share)."""
        return [nav.belief() for nav in self.navs]
