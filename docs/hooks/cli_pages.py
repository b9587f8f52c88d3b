"""MkDocs hook: one page per ``rfseek`` command, written from the Typer app at build time.

``commands/index.md`` lists every command; ``commands/<name>.md`` holds a command's usage
line, its help text and a table of its arguments and options, exactly as ``--help`` words
them; a group (``map``, ``config``, ...) holds its subcommands as sections. The pages are
generated (nothing is written into docs/) and appended to the "Commands" section of the nav,
so a command added to the app appears on the next build without an edit here.

mkdocs-click is not used: it recognises ``click.Command`` objects, and Typer builds its
commands on its own vendored copy of click, so it would find no options.
"""

from __future__ import annotations

import html
import inspect
import re
import sys
from pathlib import Path
from typing import Any

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File, Files

PROG = "rfseek"
COMMANDS_DIR = "commands"
NAV_SECTION = "Commands"

_MARKDOWN_SPECIAL = re.compile(r"([\\`*_{}\[\]|#])")
_EXAMPLE = re.compile(r"^(Examples?):\s*(.*)$", re.DOTALL)


def _root_command() -> Any:
    """The click command that ``rfseek`` runs (Typer's, on its vendored click)."""
    import typer.main

    from rfseek.cli import app

    return typer.main.get_command(app)


def _context(command: Any, name: str, parent: Any = None) -> Any:
    return command.context_class(command, info_name=name, parent=parent)


def _subcommands(group: Any, ctx: Any) -> list[tuple[str, Any]]:
    """(name, command) of a group's visible subcommands, in their order of registration."""
    if not hasattr(group, "list_commands"):
        return []
    found = []
    for name in group.list_commands(ctx):
        command = group.get_command(ctx, name)
        if command is not None and not command.hidden:
            found.append((name, command))
    return found


def command_names() -> list[str]:
    """The names of the app's top-level commands: one page each."""
    root = _root_command()
    return [name for name, _ in _subcommands(root, _context(root, PROG))]


def _escape(text: str) -> str:
    """Plain help text as markdown that renders literally (units like [m/s], names like a_b)."""
    return _MARKDOWN_SPECIAL.sub(r"\\\1", html.escape(text, quote=False))


def _cell(text: str) -> str:
    return _escape(" ".join(text.split()))


def _help_markdown(text: str) -> list[str]:
    """A help text or epilog: click's paragraphs; ``\\b`` blocks and examples kept verbatim."""
    out: list[str] = []
    for paragraph in re.split(r"\n\s*\n", inspect.cleandoc(text).partition("\f")[0]):
        lines = paragraph.strip("\n").splitlines()
        if not lines:
            continue
        if lines[0].strip() == "\b":  # click: do not rewrap this block
            out += ["```text", *lines[1:], "```", ""]
            continue
        example = _EXAMPLE.match(paragraph.strip())
        if example and example.group(2).strip():
            body = inspect.cleandoc(example.group(2))
            out += [f"**{example.group(1)}:**", "", "```sh", body, "```", ""]
            continue
        out += [_escape(" ".join(paragraph.split())), ""]
    return out


def _params_table(ctx: Any, kind: str) -> list[str]:
    """A markdown table of the command's parameters of ``kind`` ("argument" or "option")."""
    rows = []
    for param in ctx.command.get_params(ctx):
        if param.param_type_name != kind or getattr(param, "hidden", False):
            continue
        record = param.get_help_record(ctx)
        if record is None:  # an argument without help text
            record = (param.human_readable_name, "")
        names, help_text = record
        rows.append(f"| `{' '.join(names.split())}` | {_cell(help_text)} |")
    if not rows:
        return []
    title = "Argument" if kind == "argument" else "Option"
    return [
        '<div class="rfseek-cli-params" markdown>',
        "",
        f"| {title} | Description |",
        "|---|---|",
        *rows,
        "",
        "</div>",
        "",
    ]


def _command_markdown(command: Any, ctx: Any, level: int) -> list[str]:
    """Heading, usage, help, parameters and (for a group) every subcommand, recursively."""
    lines = [f"{'#' * level} `{ctx.command_path}`", ""]
    usage = command.get_usage(ctx).removeprefix("Usage:").strip()
    lines += ["```text", usage, "```", ""]
    if command.help:
        lines += _help_markdown(command.help)
    lines += _params_table(ctx, "argument")
    lines += _params_table(ctx, "option")
    if command.epilog:
        lines += _help_markdown(command.epilog)
    for name, sub in _subcommands(command, ctx):
        lines += _command_markdown(sub, _context(sub, name, ctx), level + 1)
    return lines


def _summary(command: Any) -> str:
    """A command's short help, or the first paragraph of its help (click's cuts at "Fig.")."""
    if command.short_help:
        return str(command.short_help)
    return re.split(r"\n\s*\n", inspect.cleandoc(command.help or ""))[0]


def _index_markdown(root: Any, ctx: Any) -> str:
    lines = [
        "# Commands",
        "",
        "Every `rfseek` command, with its options as `rfseek COMMAND --help` prints them. "
        "Errors are one line naming the problem and the fix; exit codes: 0 done, 2 bad input, "
        "1 a runtime failure, 130 Ctrl-C, 143 SIGTERM.",
        "",
        "```text",
        root.get_usage(ctx).removeprefix("Usage:").strip(),
        "```",
        "",
        *_params_table(ctx, "option"),
        "| command | what it does |",
        "|---|---|",
    ]
    for name, command in _subcommands(root, ctx):
        lines.append(f"| [`{name}`]({name}.md) | {_cell(_summary(command))} |")
    return "\n".join(lines) + "\n"


def pages() -> dict[str, str]:
    """src_uri → markdown of every generated page (the index and one page per command)."""
    root = _root_command()
    ctx = _context(root, PROG)
    out = {f"{COMMANDS_DIR}/index.md": _index_markdown(root, ctx)}
    for name, command in _subcommands(root, ctx):
        text = "\n".join(_command_markdown(command, _context(command, name, ctx), 1))
        out[f"{COMMANDS_DIR}/{name}.md"] = text + "\n"
    return out


def on_config(config: MkDocsConfig) -> MkDocsConfig:
    """Append one nav entry per command to the "Commands" section.

    The checkout's ``src/`` goes first on the path (as mkdocstrings' ``paths``), so the pages
    describe the source being built, whichever rfseek the environment has installed.
    """
    src = str(Path(config.config_file_path).resolve().parent / "src")
    if src not in sys.path:
        sys.path.insert(0, src)
    for item in config.nav or []:
        if isinstance(item, dict) and NAV_SECTION in item:
            section = item[NAV_SECTION]
            section += [{f"{PROG} {name}": f"{COMMANDS_DIR}/{name}.md"} for name in command_names()]
            return config
    raise PluginError(f"cli_pages: mkdocs.yml's nav has no {NAV_SECTION!r} section to fill")


def on_files(files: Files, config: MkDocsConfig) -> Files:
    """Add the generated pages (they replace nothing in docs/: the folder holds none)."""
    for src_uri, text in pages().items():
        if files.get_file_from_path(src_uri) is not None:
            raise PluginError(f"cli_pages: docs/{src_uri} exists; the hook writes that page")
        files.append(File.generated(config, src_uri, content=text))
    return files
