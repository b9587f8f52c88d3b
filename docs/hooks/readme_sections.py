"""MkDocs hook: pages that show a section of README.md, so its prose is written once.

A line ``<!-- README: Title -->`` in a page is replaced by the body of README's heading
``Title`` (any level, exact title), up to the next heading of the same or a higher level;
``<!-- README: Title (lead) -->`` by its text up to the next heading of any level. The
section's subheadings move up so that they sit under the page's own title, and its relative
links, written from the repository's root, are rewritten from the page's folder
(``docs/model.md`` becomes ``model.md`` on a page of docs/; ``src/x.py`` becomes
``../src/x.py``, which the github_markdown hook then reduces to its text: the site holds only
docs/). A title that README does not have stops the build, naming it.
"""

from __future__ import annotations

import posixpath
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


def section(readme: str, title: str, page_uri: str = "index.md") -> str:
    """The body of README's section ``title`` for the page ``page_uri`` (relative to docs/),
    its headings moved up under the page's title and its links made relative to the page."""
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
            return _adapt(lines[start:k], prose[start:k], level, page_uri)
    if start is None or level is None:
        raise PluginError(f"readme_sections: README.md has no section titled {title!r}")
    return _adapt(lines[start:], prose[start:], level, page_uri)


def _rebase(target: str, page_uri: str) -> str:
    """A link target written from the repository's root, as seen from the page in docs/."""
    if re.match(r"^[a-z][a-z0-9+.-]*:|^#|^/", target, re.IGNORECASE):  # URL, anchor: as is
        return target
    cut = min((k for k in (target.find("#"), target.find("?")) if k >= 0), default=len(target))
    page_dir = posixpath.dirname(posixpath.join("docs", page_uri))
    return posixpath.relpath(target[:cut], page_dir) + target[cut:]


def _adapt(lines: list[str], prose: list[bool], level: int, page_uri: str) -> str:
    def link(match: re.Match[str]) -> str:
        bang, text, target = match.groups()
        return f"{bang}[{text}]({_rebase(target, page_uri)})"

    out = []
    for line, is_prose in zip(lines, prose, strict=True):
        if is_prose:
            match = HEADING.match(line)
            if match:
                depth = max(len(match.group(1)) - level + 1, 2)
                line = f"{'#' * depth} {match.group(2)}"
            line = LINK.sub(link, line)
        out.append(line)
    return "\n".join(out).strip("\n") + "\n"


def on_page_markdown(markdown: str, page: Page, config: MkDocsConfig, files: Files) -> str:
    """Replace every README marker of the page by its section."""
    if not MARKER.search(markdown):
        return markdown
    readme = (Path(config.config_file_path).resolve().parent / "README.md").read_text("utf-8")
    return MARKER.sub(lambda m: section(readme, m.group(1), page.file.src_uri), markdown)
