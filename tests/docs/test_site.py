"""The documentation site: ``mkdocs build --strict`` passes and has a page for every command.

The build runs as ``make docs`` does (``python -m mkdocs build --strict``), into a temporary
folder, with this checkout's ``src/`` first on the path. Without the ``docs`` extra the test
skips here and fails in CI (``CI=true``).
"""

from __future__ import annotations

import html
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _need_docs_extra() -> None:
    missing = [
        name
        for name in ("mkdocs", "material", "mkdocstrings_handlers.python", "mkdocs_jupyter")
        if importlib.util.find_spec(name.split(".")[0]) is None
        or importlib.util.find_spec(name) is None
    ]
    if missing:
        reason = f"the docs extra is not installed (pip install -e '.[docs]'): no {missing[0]}"
        if os.environ.get("CI", "").lower() not in ("", "0", "false", "no"):
            pytest.fail(f"CI: {reason}")
        pytest.skip(reason)


def _app_commands() -> list[tuple[str, Any, Any]]:
    """(command path, command, context) of every visible command of the app, recursively."""
    import typer.main

    from rfseek.cli import app

    root = typer.main.get_command(app)
    found: list[tuple[str, Any, Any]] = []

    def walk(group: Any, ctx: Any) -> None:
        for name in group.list_commands(ctx):
            command = group.get_command(ctx, name)
            if command is None or command.hidden:
                continue
            sub_ctx = command.context_class(command, info_name=name, parent=ctx)
            found.append((sub_ctx.command_path, command, sub_ctx))
            if hasattr(command, "list_commands"):
                walk(command, sub_ctx)

    walk(root, root.context_class(root, info_name="rfseek"))
    return found


def _text(page: str) -> str:
    """The visible text of an HTML page: tags dropped, entities decoded."""
    return html.unescape(re.sub(r"<[^>]+>", "", page))


@pytest.mark.slow
def test_site_builds_strict_with_every_command_page_figure_and_section(tmp_path: Path) -> None:
    _need_docs_extra()
    site = tmp_path / "site"
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT / "src"), *filter(None, [os.environ.get("PYTHONPATH")])]
    )
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(site)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, f"mkdocs build --strict failed:\n{done.stderr[-4000:]}"
    assert "WARNING" not in done.stderr, done.stderr[-4000:]

    # One page per top-level command, in the nav; subcommands as sections of their group's.
    home = (site / "index.html").read_text(encoding="utf-8")
    commands = _app_commands()
    assert {"rfseek run", "rfseek fly", "rfseek compare", "rfseek map list"} <= {
        path for path, _, _ in commands
    }
    for path, command, ctx in commands:
        top = path.split()[1]
        page_file = site / "commands" / f"{top}.html"
        assert page_file.is_file(), f"no page for {path!r} (expected {page_file})"
        assert f'href="commands/{top}.html"' in home, f"{path!r} is not in the nav"
        page = _text(page_file.read_text(encoding="utf-8"))
        assert re.search(rf"^\s*{re.escape(path)}¶?\s*$", page, re.MULTILINE), (
            f"no heading {path!r}"
        )
        for param in command.get_params(ctx):
            if getattr(param, "hidden", False):  # hidden from --help: not documented
                continue
            for name in [*param.opts, *param.secondary_opts]:
                if name.startswith("-"):
                    assert name in page, f"{path!r}: option {name} is not on its page"
        if command.help:
            first_line = " ".join(command.help.strip().splitlines()[0].split())
            assert first_line in " ".join(page.split()), f"{path!r}: help text missing"

    # The model, README's sections, the API reference and every figure of docs/figures.
    model = _text((site / "model.html").read_text(encoding="utf-8"))
    assert "1.1 Floor plans" in model and "5.3 Statistics" in model
    architecture = _text((site / "architecture.html").read_text(encoding="utf-8"))
    assert "typed errors (one line each" in architecture and "One epoch" in architecture
    quickstart = _text((site / "quickstart.html").read_text(encoding="utf-8"))
    assert "make run" in quickstart and "rfseek compare --out" in quickstart
    agents = (site / "api" / "agents.html").read_text(encoding="utf-8")
    assert 'id="rfseek.agents.make_agent"' in agents
    assert 'id="rfseek.agents.base.Navigator"' in agents
    experiments = (site / "api" / "experiments.html").read_text(encoding="utf-8")
    assert 'id="rfseek.experiments.compare.run_compare"' in experiments
    pages = "".join(p.read_text(encoding="utf-8") for p in site.rglob("*.html"))
    for figure in sorted((ROOT / "docs" / "figures").iterdir()):
        assert (site / "figures" / figure.name).is_file(), f"{figure.name} not in the site"
        assert f"figures/{figure.name}" in pages, f"no page shows docs/figures/{figure.name}"
