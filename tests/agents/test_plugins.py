"""Your own navigator (agents/plugins.py): specs, entry points, errors, workers, labels."""

from __future__ import annotations

import os
import pickle
import re
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

from rfseek.agents import (
    AGENTS,
    BayesAgent,
    PluginAgent,
    PythonAgent,
    TabularAgent,
    agent_names,
    make_agent,
    plugins,
)
from rfseek.agents.plugins import PluginWarning, default_label, plugin_names, resolve_agent
from rfseek.engine import EpisodeSpec, run_batch
from rfseek.errors import ConfigError
from rfseek.experiments.config_schema import LABEL_PATTERN
from rfseek.world import builtin_map

from ._plugin_helpers import EXAMPLE, EXAMPLE_SPEC, install_dist_info, install_example

# A module of bad and odd factories, written to a temporary folder on the path.
ODD_FACTORIES = '''
from dataclasses import dataclass
import os

from rfseek.agents import GradientAgent, TabularAgent
from rfseek.agents.gradient import GradientNavigator

NOT_CALLABLE = 3


def returns_int():
    return 42


def returns_navigator():
    return GradientNavigator.__new__(GradientNavigator)


def raises():
    raise RuntimeError("boom\\nsecond line")


def tabular(epsilon=0.1):
    return TabularAgent(epsilon=epsilon)


@dataclass(frozen=True)
class Unlabelled:
    label: str = ""

    def navigator(self, view, rng):
        raise AssertionError("never flown")


def unlabelled():
    return Unlabelled()


def from_text(rest, k=1):
    """A scheme's function: the rest of the spec, then keyword parameters."""
    return Unlabelled(label=f"{rest}-{k}")


def local_class(log=""):
    """A navigator whose class is made here: it cannot be pickled, only resolved again."""
    if log:
        with open(log, "a") as fh:
            fh.write(f"{os.getpid()}\\n")

    class Local:
        label = "local-gradient"

        def navigator(self, view, rng):
            return GradientAgent().navigator(view, rng)

    return Local()
'''


@pytest.fixture
def odd(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """The module name of ``ODD_FACTORIES`` (a fresh name per test), importable."""
    folder = tmp_path / "odd"
    folder.mkdir()
    name = f"odd_factories_{abs(hash(str(tmp_path))) % 10**8}"
    (folder / f"{name}.py").write_text(textwrap.dedent(ODD_FACTORIES))
    (folder / "broken_on_import.py").write_text("raise RuntimeError('cannot start')\n")
    (folder / "needs_missing.py").write_text("import not_installed_pkg_rfseek\n")
    monkeypatch.syspath_prepend(str(folder))
    return name


@pytest.fixture(autouse=True)
def _forget_installed() -> object:
    plugins.refresh_plugins()
    yield
    plugins.refresh_plugins()


def test_resolve_agent_module_factory_gives_the_factorys_record(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLE))
    from my_navigator import BestOfLastK

    agent = make_agent(EXAMPLE_SPEC, k=3)
    assert isinstance(agent, PluginAgent) and isinstance(agent, PythonAgent)
    assert agent.agent == BestOfLastK(k=3)
    assert agent.spec == EXAMPLE_SPEC and agent.overrides == (("k", 3),)
    assert agent.label == "best-of-k"
    assert agent == resolve_agent(EXAMPLE_SPEC, k=3) != resolve_agent(EXAMPLE_SPEC, k=4)
    assert make_agent("q-fixed", alpha=1.0) == TabularAgent(learning_rate="fixed", alpha=1.0)


def test_resolve_agent_factory_may_return_a_tabular_learner(odd: str) -> None:
    agent = make_agent(f"{odd}:tabular", epsilon=0.3)
    assert agent == TabularAgent(epsilon=0.3)  # runs in the compiled loop, as it is


@pytest.mark.parametrize(
    ("spec", "kwargs", "words"),
    [
        ("no_such_pkg_rfseek.mod:make", {}, ["no module named 'no_such_pkg_rfseek'", "PYTHONPATH"]),
        ("{odd}:nope", {}, ["has no attribute 'nope'", "returns_int"]),
        ("{odd}:NOT_CALLABLE", {}, ["is int 3, not a factory"]),
        ("{odd}:returns_int", {}, ["returned int 42, not a navigator", "PythonAgent"]),
        ("{odd}:returns_navigator", {}, ["a Navigator: return the PythonAgent record"]),
        ("{odd}:raises", {}, ["failed (RuntimeError: boom second line)"]),
        ("{odd}:unlabelled", {}, [".label is ''"]),
        ("{odd}:tabular", {"gamma": 0.5}, ["bad parameter", "'gamma'", "parameters epsilon"]),
        ("broken_on_import:make", {}, ["importing 'broken_on_import' failed", "cannot start"]),
        ("needs_missing:make", {}, ["needs 'not_installed_pkg_rfseek'"]),
        ("not a spec:x", {}, ["not package.module:factory"]),
        ("q-fixd", {}, ["unknown agent", "did you mean 'q-fixed'", "package.module:factory"]),
    ],
)  # fmt: skip
def test_resolve_agent_refuses_in_one_line(
    odd: str, spec: str, kwargs: dict[str, object], words: list[str]
) -> None:
    with pytest.raises(ConfigError) as info:
        make_agent(spec.format(odd=odd), **kwargs)
    message = str(info.value)
    assert "\n" not in message
    for word in words:
        assert word in message


def test_resolve_agent_scheme_without_its_module_names_the_extra(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(plugins.AGENT_SCHEMES, "sb3", "rfseek.agents._absent_module:load_policy")
    with pytest.raises(ConfigError) as info:
        make_agent("sb3:policy.zip")
    message = str(info.value)
    assert "\n" not in message
    assert "sb3 extra" in message and "pip install 'rfseek[sb3]'" in message
    with pytest.raises(ConfigError, match="needs what follows"):
        make_agent("sb3:")


def test_resolve_agent_scheme_calls_its_function_with_the_rest(
    odd: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(plugins.AGENT_SCHEMES, "text", f"{odd}:from_text")
    agent = make_agent("text:runs/a.zip", k=2)
    assert isinstance(agent, PluginAgent) and agent.label == "runs/a.zip-2"
    assert plugins.agent_parameters("text:x") == ("k",)
    with pytest.raises(ConfigError, match="takes the keyword parameters k"):
        make_agent("text:x", n=2)


def test_plugins_entry_point_is_listed_and_resolved(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    install_example(tmp_path, monkeypatch)
    from my_navigator import BestOfLastK

    assert "best-of-k" in plugin_names()
    assert agent_names()[: len(AGENTS)] == tuple(AGENTS)  # built-ins first
    assert "best-of-k" in agent_names()[len(AGENTS) :]
    agent = make_agent("best-of-k", explore=0.0)
    assert isinstance(agent, PluginAgent) and agent.agent == BestOfLastK(explore=0.0)
    assert plugins.agent_parameters("best-of-k") == ("k", "explore")


def test_plugins_broken_entry_point_is_listed_and_refused_in_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    install_dist_info(
        tmp_path / "site", "broken-nav", {"broken-nav": "no_such_mod_rfseek:make"}, monkeypatch
    )
    assert "broken-nav" in plugin_names()  # listing imports nothing
    with pytest.raises(ConfigError) as info:
        make_agent("broken-nav")
    message = str(info.value)
    assert "\n" not in message
    assert "installed navigator 'broken-nav' is broken" in message
    assert "of broken-nav" in message and "reinstall or fix that package" in message


def test_plugins_builtin_name_wins_with_one_warning(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLE))
    install_dist_info(
        tmp_path / "site", "clash-nav",
        {"bayes": EXAMPLE_SPEC, "bad:name": EXAMPLE_SPEC, "fine-nav": EXAMPLE_SPEC},
        monkeypatch,
    )  # fmt: skip
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        names = agent_names()
        agent_names()
        make_agent("bayes")
    messages = [str(w.message) for w in caught if issubclass(w.category, PluginWarning)]
    assert len(messages) == 2, messages  # once each: the clash, the bad name
    assert any("built-in 'bayes' is used" in m for m in messages)
    assert any("bad:name" in m and "is ignored" in m for m in messages)
    assert names.count("bayes") == 1 and "fine-nav" in names and "bad:name" not in names
    assert make_agent("bayes") == BayesAgent()


def test_plugin_agent_pickles_as_its_spec(odd: str, tmp_path: Path) -> None:
    log = tmp_path / "calls.txt"
    agent = make_agent(f"{odd}:local_class", log=str(log))
    with pytest.raises((AttributeError, pickle.PicklingError)):
        pickle.dumps(agent.agent)  # type: ignore[union-attr]  # the factory's own record cannot
    copy = pickle.loads(pickle.dumps(agent))
    assert copy == agent and copy.label == "local-gradient"
    assert log.read_text().splitlines() == [str(os.getpid())] * 2  # resolved again


def test_plugin_agent_same_seed_same_result_on_one_and_two_worker_processes(
    odd: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import rfseek.engine.batch as batch

    log = tmp_path / "calls.txt"
    agent = make_agent(f"{odd}:local_class", log=str(log))
    spec = EpisodeSpec(plan=builtin_map("toy"), agent=agent, t_max_s=60.0)
    one = run_batch(spec, 6, seed=5, workers=1)
    monkeypatch.setattr(batch, "PROCESS_BREAK_EVEN_S", 0.0)  # processes for any batch
    two = run_batch(spec, 6, seed=5, workers=2)
    for name in ("episode", "time_s", "success", "epochs", "metres_flown", "redraws"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name), err_msg=name)
    np.testing.assert_allclose(one.final_distance_m, two.final_distance_m, rtol=0, atol=0)
    pids = set(log.read_text().split())
    assert len(pids - {str(os.getpid())}) >= 1  # a worker process resolved the spec itself


@pytest.mark.parametrize(
    ("spec", "label"),
    [
        ("q-varying", "q-varying"),
        ("best-of-k", "best-of-k"),
        ("my_navigator.agent:make", "my_navigator.agent-make"),
        ("sb3:runs/ppo policy.zip", "sb3-runs-ppo-policy.zip"),
        ("_private.mod:make", "n_private.mod-make"),
    ],
)
def test_default_label_is_file_name_safe(spec: str, label: str) -> None:
    assert default_label(spec) == label
    assert re.fullmatch(LABEL_PATTERN, label)


def test_default_label_of_a_long_spec_is_cut_and_keeps_it_apart() -> None:
    long_a, long_b = "pkg." + "a" * 80 + ":make", "pkg." + "a" * 79 + "b:make"
    made = default_label(long_a)
    assert re.fullmatch(LABEL_PATTERN, made) and len(made) == 64
    assert made != default_label(long_b)
