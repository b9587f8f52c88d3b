"""Navigators: the paper's tabular learners, their baselines, and the registry by name.

The tabular learners run inside the compiled episode loop; ``texplore``, ``gradient``,
``bayes``, ``bayes-ptx``, ``bayes-robust`` and the map-free ``bayes-nomap`` and
``bayes-robust-nomap`` are ``PythonAgent`` records on the same epoch kernel: the built-in
``gradient``, ``texplore(-table1)`` and ``bayes(-ptx)`` in their compiled episode loops
(``rfseek.engine.navloop``, bit-identical), the others in ``rfseek.engine.pyloop``. All of
them produce the same per-episode record. ``bayes-team`` is a team navigator (``--uavs K``,
``agents/team_base.py``); flown alone it is ``bayes``.

Your own navigators come in by ``agents/plugins.py`` (docs/model.md §4.10): a
``package.module:factory`` spec, an installed package's entry point in the group
``rfseek.navigators``, or a ``scheme:rest`` spec (``sb3:policy.zip``); ``make_agent``
resolves every one of them, and ``agent_names`` lists the installed ones after the built-ins.
"""

from __future__ import annotations

from .base import PythonAgent
from .bayes import BayesAgent
from .bayes_robust import RobustBayesAgent
from .bayes_team import BayesTeamAgent
from .gradient import GradientAgent
from .plugins import PluginAgent, plugin_names, register_builtins, resolve_agent
from .tabular import N_ACTIONS, TABLE1_EDGES_DBM, TabularAgent
from .texplore import TexploreAgent
from .view import NavigatorView, WallGrid

# A navigator's record: the compiled learners' or any Python navigator's (plugins included).
Agent = (
    TabularAgent
    | BayesAgent
    | RobustBayesAgent
    | BayesTeamAgent
    | GradientAgent
    | TexploreAgent
    | PythonAgent
)

AGENTS: dict[str, Agent] = {
    "q-varying": TabularAgent(learning_rate="varying"),
    "q-fixed": TabularAgent(learning_rate="fixed", alpha=0.5),
    "single-state": TabularAgent(states="single", learning_rate="varying"),
    "random-walk": TabularAgent(kind="random-walk"),
    "texplore": TexploreAgent(states="single"),
    "texplore-table1": TexploreAgent(states="table1"),
    "gradient": GradientAgent(),
    "bayes": BayesAgent(),
    "bayes-ptx": BayesAgent(estimate_p_tx=True),
    "bayes-robust": RobustBayesAgent(),
    "bayes-nomap": BayesAgent(map_known=False),
    "bayes-robust-nomap": RobustBayesAgent(map_known=False),
    # A team navigator (docs/model.md §4.12): one shared posterior per source for --uavs K;
    # flown alone it is `bayes`.
    "bayes-team": BayesTeamAgent(),
}
register_builtins(AGENTS)  # the names agents/plugins.py resolves first (built-ins win)


def agent_names() -> tuple[str, ...]:
    """Names of the built-in navigators, then those of the installed ones (entry points)."""
    return (*AGENTS, *plugin_names())


def make_agent(name: str, **overrides: object) -> Agent:
    """A navigator by name with parameters overridden (e.g. ``alpha=1.0``): a built-in, an
    installed one, ``package.module:factory`` or ``scheme:rest`` (``plugins.resolve_agent``)."""
    return resolve_agent(name, **overrides)


__all__ = [
    "AGENTS",
    "N_ACTIONS",
    "TABLE1_EDGES_DBM",
    "Agent",
    "BayesAgent",
    "BayesTeamAgent",
    "GradientAgent",
    "NavigatorView",
    "PluginAgent",
    "PythonAgent",
    "RobustBayesAgent",
    "TabularAgent",
    "TexploreAgent",
    "WallGrid",
    "agent_names",
    "make_agent",
    "resolve_agent",
]
