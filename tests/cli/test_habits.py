"""The CLI fits people's habits (issue 14): --version, typed choices, completion, examples."""

from __future__ import annotations

import re
import shlex
from collections.abc import Iterator
from importlib.metadata import version
from pathlib import Path
from typing import Any

import pytest
import typer.main

from rfseek.cli import _options
from rfseek.cli._app import app
from rfseek.experiments.presets import preset_names

from ._main_runner import assert_one_line_error, run_main


def _commands() -> Iterator[tuple[tuple[str, ...], Any]]:
    """(path, click command) of every group and command of the app, the root included."""

    def walk(path: tuple[str, ...], cmd: Any) -> Iterator[tuple[tuple[str, ...], Any]]:
        yield path, cmd
        for name, sub in sorted(getattr(cmd, "commands", {}).items()):
            yield from walk((*path, name), sub)

    yield from walk((), typer.main.get_command(app))


COMMANDS = list(_commands())


def _leaf(tokens: list[str]) -> tuple[tuple[str, ...], Any, list[str]]:
    """The command an example line names, and the arguments left for it."""
    cmd: Any = typer.main.get_command(app)
    path: list[str] = []
    while hasattr(cmd, "commands") and tokens and tokens[0] in cmd.commands:
        name = tokens.pop(0)
        path.append(name)
        cmd = cmd.commands[name]
    return tuple(path), cmd, tokens


def test_habits_the_walk_finds_every_command() -> None:
    paths = {" ".join(p) for p, _ in COMMANDS}
    assert {"run", "fly", "compare", "sweep", "reproduce", "export", "map show",
            "study robustness", "config show", "radiomap build"} <= paths  # fmt: skip
    assert len(paths) >= 20


@pytest.mark.parametrize(
    ("path", "cmd"), [pytest.param(p, c, id=" ".join(p) or "rfseek") for p, c in COMMANDS]
)
def test_habits_every_help_ends_with_an_example_that_parses(
    path: tuple[str, ...], cmd: Any
) -> None:
    lines = [line.strip() for line in (cmd.help or "").strip().splitlines() if line.strip()]
    assert lines, f"rfseek {' '.join(path)}: no help text"
    example = lines[-1]
    own = " ".join(("rfseek", *path))
    assert example.startswith(f"Example: {own} ") or example == f"Example: {own}", (
        f"{own}: the help must end with a line 'Example: {own} ...' (got {example!r})"
    )
    shown = run_main([*path, "--help"])
    assert shown.code == 0 and " ".join(example.split()) in " ".join(shown.out.split())
    tokens = shlex.split(example.removeprefix("Example: "))
    assert tokens[0] == "rfseek"
    leaf_path, leaf, rest = _leaf(tokens[1:])
    assert leaf_path[: len(path)] == path and not hasattr(leaf, "commands"), example
    leaf.make_context(leaf_path[-1], rest)  # every option and value of the example exists


def test_habits_version_comes_from_the_package_metadata() -> None:
    outcome = run_main(["--version"])
    assert outcome.code == 0 and outcome.out.strip() == f"rfseek {version('rfseek')}"
    assert "--version" in run_main(["--help"]).out


def test_habits_show_completion_prints_a_bash_script(monkeypatch: pytest.MonkeyPatch) -> None:
    # Typer's own switch: the shell is the one named, not the one detected (under make or CI
    # the parent is sh, which Typer does not complete).
    monkeypatch.setenv("_TYPER_COMPLETE_TEST_DISABLE_SHELL_DETECTION", "1")
    outcome = run_main(["--show-completion", "bash"])
    assert outcome.code == 0, outcome.text
    assert "_RFSEEK_COMPLETE=complete_bash" in outcome.out
    assert re.search(r"^complete .*rfseek", outcome.out, flags=re.MULTILINE)
    assert "--install-completion" in run_main(["--help"]).out


def _complete(monkeypatch: pytest.MonkeyPatch, words: str) -> list[str]:
    monkeypatch.setenv("_RFSEEK_COMPLETE", "complete_bash")
    monkeypatch.setenv("COMP_WORDS", words)
    monkeypatch.setenv("COMP_CWORD", str(len(words.split()) - (0 if words.endswith(" ") else 1)))
    outcome = run_main([])
    assert outcome.code == 0, outcome.text
    return outcome.out.split()


def test_habits_completion_offers_choices_commands_and_maps(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    pathloss = _options._BY_PATH["channel.pathloss"].choices
    assert _complete(monkeypatch, "rfseek run --pathloss ") == list(pathloss)
    assert _complete(monkeypatch, "rfseek run --preset ") == list(preset_names())
    assert "export" in _complete(monkeypatch, "rfseek ex")
    assert _complete(monkeypatch, "rfseek fly --map office") == [
        "office-120x75", "office-rooms-120x75",
    ]  # fmt: skip
    assert "bayes-robust" in _complete(monkeypatch, "rfseek run --agent bayes")


SCHEMA_CHOICES = [opt for opt in _options.EPISODE_OPTIONS if opt.choices]


def test_habits_the_schema_choice_fields_are_the_expected_ones() -> None:
    flags = {opt.flag for opt in SCHEMA_CHOICES}
    assert {"--pathloss", "--generator", "--domain", "--average", "--los-rule",
            "--obstacle-rule", "--success"} <= flags  # fmt: skip


@pytest.mark.parametrize("opt", SCHEMA_CHOICES, ids=lambda o: o.flag)
def test_habits_schema_choices_are_listed_and_a_wrong_one_is_one_line(
    tmp_path: Path, opt: _options.SchemaOption
) -> None:
    shown = run_main(["run", "--help"]).out
    assert f"{opt.flag} <{'|'.join(opt.choices)}>" in shown
    out = tmp_path / "r.csv"
    line = assert_one_line_error(run_main(["run", "--map", "toy", opt.flag, "nope", "--out",
                                           str(out)]))  # fmt: skip
    assert opt.flag in line and all(f"'{c}'" in line for c in opt.choices), line
    assert "rfseek run --help" in line and not out.exists()


@pytest.mark.parametrize(
    ("argv", "flag", "choices"),
    [
        (["rss-trace", "--out", "{tmp}/r.png"], "--generator", ("sos", "iid")),
        (["rss-trace", "--out", "{tmp}/r.png"], "--domain", ("spatial", "temporal")),
        (["rss-trace", "--out", "{tmp}/r.png"], "--pathloss", None),
        (["compare", "--out", "{tmp}/c"], "--success", ("state", "radius")),
        (["compare", "--out", "{tmp}/c"], "--preset", tuple(preset_names())),
        (["fly", "--out", "{tmp}/f.png"], "--preset", tuple(preset_names())),
        (["reproduce", "--out", "{tmp}/p"], "--preset", tuple(preset_names())),
        (["sweep", "quick", "--out", "{tmp}/s"], "--backend", ("local", "dask")),
        (["map", "show", "toy", "--out", "{tmp}/m.png"], "--los-rule", None),
    ],
)
def test_habits_hand_declared_choices_are_typed_too(
    tmp_path: Path, argv: list[str], flag: str, choices: tuple[str, ...] | None
) -> None:
    if choices is None:
        path = {"--pathloss": "channel.pathloss", "--los-rule": "channel.los_rule"}[flag]
        choices = _options._BY_PATH[path].choices
    args = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    shown = run_main([*args[: args.index("--out")], "--help"]).out
    assert f"{flag} <{'|'.join(choices)}>" in shown
    line = assert_one_line_error(run_main([*args, flag, "nope"]))
    assert flag in line and all(f"'{c}'" in line for c in choices), line
    assert list(tmp_path.iterdir()) == []


def test_habits_rss_trace_generator_offers_only_what_it_can_draw() -> None:
    line = assert_one_line_error(run_main(["rss-trace", "--generator", "none"]))
    assert "'sos', 'iid'" in line


def test_habits_a_choice_option_is_declared_once() -> None:
    """The same flag shows the same help line (declaration) wherever it appears."""

    def help_line(argv: list[str], flag: str) -> str:
        text = run_main([*argv, "--help"]).out
        start = text.index(f"  {flag} <")
        return " ".join(text[start:].split("\n  -")[0].split())

    pathloss = {help_line(a, "--pathloss") for a in (["run"], ["fly"], ["compare"],
                                                     ["rss-trace"], ["map", "show"])}  # fmt: skip
    assert len(pathloss) == 1, pathloss
    preset = {help_line(a, "--preset") for a in (["run"], ["fly"], ["compare"])}
    assert len(preset) == 1, preset
