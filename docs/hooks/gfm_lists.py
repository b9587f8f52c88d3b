"""MkDocs hook: a list may start right after a paragraph line, as on GitHub.

The repository's markdown (docs/model.md, README.md) is written for GitHub, where a bullet
list (or an ordered list from 1) may follow a paragraph without a blank line; Python-Markdown
would run such a list into the paragraph. The hook inserts the blank line, outside fenced
code, so the pages render as they do on GitHub without editing their sources.
"""

from __future__ import annotations

import re

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import Files
from mkdocs.structure.pages import Page

FENCE = re.compile(r"^\s*(```|~~~)")
LIST_ITEM = re.compile(r"^(?:[-*+]|1[.)])\s+\S")
BLOCK_START = re.compile(r"^(?:\s|[-*+]\s|\d+[.)]\s|#|>|\||<|!\[|\[)")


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


def on_page_markdown(markdown: str, page: Page, config: MkDocsConfig, files: Files) -> str:
    """Every page (README sections included: this hook runs after readme_sections)."""
    return gfm_lists(markdown)
