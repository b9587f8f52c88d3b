"""MkDocs hook: markdown written for GitHub renders the same in the site.

The repository's markdown (docs/model.md, README.md's sections) is read on GitHub, and two of
its habits differ under mkdocs:

- a bullet list (or an ordered list from 1) may follow a paragraph line without a blank
  line; Python-Markdown would run it into the paragraph: the hook inserts the blank line;
- a link may point at a file of the repository outside docs/ (``../README.md``, a source
  file): on GitHub it opens the file, in the site there is no such page, and ``mkdocs build
  --strict`` refuses every link it cannot resolve. The hook keeps such a link's text and
  drops its target (an image outside docs/ becomes its alt text). This is deliberate and only
  for targets outside docs/: a broken link between pages of docs/ still stops the build.

Fenced code and inline code are left as they are.
"""

from __future__ import annotations

import posixpath
import re

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import Files
from mkdocs.structure.pages import Page

FENCE = re.compile(r"^\s*(```|~~~)")
LIST_ITEM = re.compile(r"^(?:[-*+]|1[.)])\s+\S")
BLOCK_START = re.compile(r"^(?:\s|[-*+]\s|\d+[.)]\s|#|>|\||<|!\[|\[)")
CODE_SPAN = re.compile(r"(`+).*?\1")
LINK = re.compile(r"(!?)\[([^\]]*)\]\(([^)\s]+)\)")
URL = re.compile(r"^(?:[a-z][a-z0-9+.-]*:|#|/)", re.IGNORECASE)


def gfm_lists(markdown: str) -> str:
    """``markdown`` with a blank line before each list that interrupts a paragraph."""
    out: list[str] = []
    inside = False
    for line in markdown.split("\n"):
        if FENCE.match(line):
            inside = not inside
        elif not inside and LIST_ITEM.match(line) and out:
            previous = out[-1]
            if previous.strip() and not BLOCK_START.match(previous):
                out.append("")
        out.append(line)
    return "\n".join(out)


def outside_docs(target: str, page_uri: str) -> bool:
    """True if a relative link ``target`` of the page ``page_uri`` leaves docs/."""
    if URL.match(target):
        return False
    path = re.split(r"[#?]", target, maxsplit=1)[0]
    resolved = posixpath.normpath(posixpath.join(posixpath.dirname(page_uri), path))
    return resolved == ".." or resolved.startswith("../")


def repo_links(markdown: str, page_uri: str) -> str:
    """``markdown`` with every link that leaves docs/ reduced to its text (code untouched)."""

    def link(match: re.Match[str]) -> str:
        return match.group(2) if outside_docs(match.group(3), page_uri) else match.group(0)

    def prose(text: str) -> str:
        pieces, last = [], 0
        for span in CODE_SPAN.finditer(text):
            pieces += [LINK.sub(link, text[last : span.start()]), span.group(0)]
            last = span.end()
        return "".join([*pieces, LINK.sub(link, text[last:])])

    out, inside = [], False
    for line in markdown.split("\n"):
        if FENCE.match(line):
            inside = not inside
            out.append(line)
        else:
            out.append(line if inside else prose(line))
    return "\n".join(out)


def on_page_markdown(markdown: str, page: Page, config: MkDocsConfig, files: Files) -> str:
    """Every page (README sections included: this hook runs after readme_sections)."""
    return repo_links(gfm_lists(markdown), page.file.src_uri)
