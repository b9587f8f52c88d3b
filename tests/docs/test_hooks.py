"""The site's MkDocs hooks (docs/hooks/): README sections, GitHub-style lists, command pages,
notebooks. Fast: no site is built (tests/docs/test_site.py builds one)."""

from __future__ import annotations

import enum
import importlib.util
import json
from pathlib import Path
from types import ModuleType, SimpleNamespace
from typing import Annotated

import pytest
import typer

ROOT = Path(__file__).resolve().parents[2]
HOOKS = ROOT / "docs" / "hooks"

pytest.importorskip("mkdocs", reason="the docs extra is not installed (pip install '.[docs]')")


def _hook(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"rfseek_docs_hook_{name}", HOOKS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


README = """# proj

Lead text with [the model](docs/model.md).

## Quick start

```sh
make run   # comment
## not a heading
```

### Sub part

See [model](docs/model.md#3-uav), [code](src/x.py), [web](https://example.org),
[here](#sub-part) and ![fig](docs/figures/a.png).

## Next

Other text.
"""


def test_readme_section_stops_at_the_next_heading_of_its_level() -> None:
    section = _hook("readme_sections").section(README, "Quick start")
    assert "Other text" not in section
    assert "## not a heading" in section  # inside the fence: kept as it is
    assert "make run   # comment" in section
    assert "\n## Sub part\n" in section  # ### under ## becomes ## under the page's title


def test_readme_section_links_are_rebased_on_the_page() -> None:
    section = _hook("readme_sections").section(README, "Quick start")
    assert "[model](model.md#3-uav)" in section
    assert "![fig](figures/a.png)" in section
    assert "[web](https://example.org)" in section and "[here](#sub-part)" in section
    assert "[code](../src/x.py)" in section
    deeper = _hook("readme_sections").section(README, "Quick start", "api/page.md")
    assert "[model](../model.md#3-uav)" in deeper and "[code](../../src/x.py)" in deeper


def test_repo_links_outside_docs_keep_their_text_only() -> None:
    repo_links = _hook("github_markdown").repo_links
    text = (
        "See [the README](../README.md#safety), [code](../src/x.py), ![a fig](../fig.png),\n"
        "[a page](model.md#2-radio), [web](https://example.org/a.md), [top](#top) and\n"
        "`[in code](../README.md)`.\n"
        "```\n[fenced](../README.md)\n```\n"
    )
    assert repo_links(text, "model.md") == (
        "See the README, code, a fig,\n"
        "[a page](model.md#2-radio), [web](https://example.org/a.md), [top](#top) and\n"
        "`[in code](../README.md)`.\n"
        "```\n[fenced](../README.md)\n```\n"
    )
    assert repo_links("[up](../model.md)", "api/agents.md") == "[up](../model.md)"  # in docs/
    assert repo_links("[out](../../README.md)", "api/agents.md") == "out"


def test_readme_section_lead_is_the_text_before_the_first_subheading() -> None:
    lead = _hook("readme_sections").section(README, "proj (lead)")
    assert lead == "Lead text with [the model](model.md).\n"


def test_readme_section_unknown_title_stops_the_build() -> None:
    from mkdocs.exceptions import PluginError

    with pytest.raises(PluginError, match="no section titled 'Nope'"):
        _hook("readme_sections").section(README, "Nope")


def test_readme_section_markers_of_the_pages_exist_in_readme() -> None:
    hook = _hook("readme_sections")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    titles = [
        m.group(1)
        for page in sorted((ROOT / "docs").rglob("*.md"))
        for m in hook.MARKER.finditer(page.read_text(encoding="utf-8"))
    ]
    assert "Architecture" in titles and "Quick start" in titles
    for title in titles:
        assert hook.section(readme, title).strip()


def test_gfm_lists_opens_a_list_that_follows_a_paragraph() -> None:
    gfm = _hook("github_markdown").gfm_lists
    assert gfm("Over a run\n- first\n- second\n") == "Over a run\n\n- first\n- second\n"
    assert gfm("text\n1. one\n") == "text\n\n1. one\n"
    unchanged = [
        "- a\n- b\n",  # a list already
        "text\n\n- a\n",  # a blank line already
        "```\ncode\n- not a list\n```\n",  # inside a fence
        "text\n2. not a list start on GitHub\n",
        "- item\n  continued\n- next\n",
    ]
    for text in unchanged:
        assert gfm(text) == text


def test_cli_help_markdown_keeps_units_names_and_examples_literal() -> None:
    help_markdown = _hook("cli_pages")._help_markdown
    lines = help_markdown(
        "Speed 0 < v ≤ 100 [m/s] of speed_mps_x | pipe.\n\n"
        "Example: rfseek run --map toy --out r.csv\n\n"
        "\b\nrfseek a\n  rfseek b"
    )
    text = "\n".join(lines)
    assert "Speed 0 &lt; v ≤ 100 \\[m/s\\] of speed\\_mps\\_x \\| pipe." in text
    assert "**Example:**\n\n```sh\nrfseek run --map toy --out r.csv\n```" in text
    assert "```text\nrfseek a\n  rfseek b\n```" in text


def test_cli_pages_one_per_command_and_an_index() -> None:
    hook = _hook("cli_pages")
    pages = hook.pages()
    names = hook.command_names()
    assert {"run", "fly", "compare", "map"} <= set(names)
    assert set(pages) == {"commands/index.md", *(f"commands/{n}.md" for n in names)}
    for name in names:
        assert f"[`{name}`]({name}.md)" in pages["commands/index.md"]
    assert "# `rfseek map`" in pages["commands/map.md"]
    assert "## `rfseek map list`" in pages["commands/map.md"]
    assert "`--speed-mps <float>`" in pages["commands/run.md"]


def test_notebook_hook_hands_examples_to_mkdocs_jupyter(tmp_path: Path) -> None:
    pytest.importorskip("mkdocs_jupyter")
    from mkdocs.structure.files import Files
    from mkdocs_jupyter.plugin import NotebookFile, Plugin

    (tmp_path / "examples").mkdir()
    notebook = tmp_path / "examples" / "quickstart.ipynb"
    notebook.write_text(json.dumps({"cells": [], "metadata": {}, "nbformat": 4,
                                    "nbformat_minor": 5}))  # fmt: skip
    config = SimpleNamespace(
        config_file_path=str(tmp_path / "mkdocs.yml"),
        site_dir=str(tmp_path / "site"),
        use_directory_urls=False,
    )
    files = _hook("notebooks").on_files(Files([]), config)
    (added,) = list(files)
    assert added.src_uri == "examples/quickstart.ipynb"
    plugin = Plugin()
    plugin.load_config({"include": ["*.ipynb"]})
    assert plugin.should_include(added)
    wrapped = NotebookFile(added, use_directory_urls=False, site_dir=config.site_dir)
    assert wrapped.abs_src_path == str(notebook)  # what mkdocs-jupyter converts
    assert wrapped.url == "examples/quickstart.html"


class Algo(enum.StrEnum):
    """A choice for the Typer app below (module level: Typer resolves the annotations)."""

    ppo = "ppo"
    dqn = "dqn"


def test_cli_command_page_renders_choices_ranges_and_examples() -> None:
    import markdown
    import typer.main

    app = typer.Typer(rich_markup_mode=None)

    @app.command()
    def train(
        algo: Annotated[Algo, typer.Option(help="Algorithm.")] = Algo.ppo,
        steps: Annotated[int, typer.Option(min=1, help="Time steps.")] = 5,
    ) -> None:
        """Train a policy.

        Example: rfseek train --algo ppo --steps 10
        """

    @app.command()
    def other() -> None:
        """Another command (a group needs two)."""

    root = typer.main.get_command(app)
    root_ctx = root.context_class(root, info_name="rfseek")
    command = root.get_command(root_ctx, "train")
    ctx = command.context_class(command, info_name="train", parent=root_ctx)
    page = markdown.markdown(
        "\n".join(_hook("cli_pages")._command_markdown(command, ctx, 1)),
        extensions=["tables", "md_in_html", "fenced_code"],
    )
    assert "<h1><code>rfseek train</code></h1>" in page
    assert "<td><code>--algo &lt;ppo|dqn&gt;</code></td>" in page  # the | keeps its cell
    assert "<td>Algorithm. [default: ppo]</td>" in page
    assert "<td>Time steps. [default: 5; x&gt;=1]</td>" in page
    assert '<code class="language-sh">rfseek train --algo ppo --steps 10\n</code>' in page
