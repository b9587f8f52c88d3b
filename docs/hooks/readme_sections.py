"""MkDocs hook: pages that show a section of README.md, so its prose is written once.

A line ``<!-- README: Title -->`` in a page is replaced by the body of README's heading
``Title`` (any level, exact title), up to the next heading of the same or a higher level;
``<!-- README: Title (lead) -->`` by its text up to the next heading of any level. The
section's subheadings move up so that they sit under the page's own title, and its links
are made to work from docs/: ``docs/x`` becomes ``x``; a link to any other file of the
repository keeps its text and loses its target (the site holds only docs/). A title that
README does not have stops the build, naming it.
"""

from __future__ import annotations

import re
from pathlib import Path

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.exceptions import PluginError
from mkdocs.structure.files import Files
from mkdocs.structure.pages import Page

MARKER = re.compile(r"^<!--\s*README:\s*(.+?)\s*-->\s*$", re.MULTILINE)
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
FENCE = re.compile(r"^\s*(```|~~~)")
LINK = re.compile(r"(!?)\[([^\]]*)\]\(([^)\s]+)\)")


def _lines_outside_fences(lines: list[str]) -> list[bool]:
    """For each line: True where it is prose, False inside a fenced code block."""
    prose, inside = [], False
    for line in lines:
        if FENCE.match(line):
            prose.append(False)
            inside = not inside
        else:
            prose.append(not inside)
    return prose


def section(readme: str, title: str) -> str:
    """The body of README's section ``title``, its headings moved up under a page's title."""
    lead = title.endswith(" (lead)")
    title = title.removesuffix(" (lead)")
    lines = readme.splitlines()
    prose = _lines_outside_fences(lines)
    start = level = None
    for k, line in enumerate(lines):
        match = HEADING.match(line) if prose[k] else None
        if match is None:
            continue
        if start is None and match.group(2) == title:
            start, level = k + 1, len(match.group(1))
        elif start is not None and level is not None and (lead or len(match.group(1)) <= level):
            return _adapt(lines[start:k], prose[start:k], level)
    if start is None or level is None:
        raise PluginError(f"readme_sections: README.md has no section titled {title!r}")
    return _adapt(lines[start:], prose[start:], level)


def _link(match: re.Match[str]) -> str:
    bang, text, target = match.groups()
    if re.match(r"^[a-z][a-z0-9+.-]*:|^#", target):  # a URL or an anchor: as it is
        return match.group(0)
    if target.startswith("docs/"):
        return f"{bang}[{text}]({target.removeprefix('docs/')})"
    return text  # a file outside docs/: not in the site


def _adapt(lines: list[str], prose: list[bool], level: int) -> str:
    out = []
    for line, is_prose in zip(lines, prose, strict=True):
        if is_prose:
            match = HEADING.match(line)
            if match:
                depth = max(len(match.group(1)) - level + 1, 2)
                line = f"{'#' * depth} {match.group(2)}"
            line = LINK.sub(_link, line)
        out.append(line)
    return "\n".join(out).strip("\n") + "\n"


def on_page_markdown(markdown: str, page: Page, config: MkDocsConfig, files: Files) -> str:
    """Replace every README marker of the page by its section."""
    if not MARKER.search(markdown):
        return markdown
    readme = (Path(config.config_file_path).resolve().parent / "README.md").read_text("utf-8")
    return MARKER.sub(lambda m: section(readme, m.group(1)), markdown)
