"""``report.md`` and ``report.html`` from a ``ReportView``, through the package's templates.

The templates (``templates/report.md.j2``, ``templates/report.html.j2``, both importing their
prose from ``templates/_prose.j2``) and the page's
stylesheet (``templates/report.css``, inlined into the page) ship with the package. The HTML is
autoescaped; the settings' sources carry inline markdown (``*assumed*``), rendered by
markdown-it-py with raw HTML off.
"""

from __future__ import annotations

from functools import cache
from importlib import resources
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import jinja2
    from markdown_it import MarkdownIt

    from .report_view import ReportView

__all__ = ["render_html", "render_markdown"]

_TEMPLATES = "templates"


def _paragraph(text: str) -> str:
    """A paragraph written over several template lines as one line (single spaces).

    Markup stays Markup: the HTML prose (``_prose.j2``) is escaped once, when rendered.
    """
    from markupsafe import Markup

    joined = " ".join(line.strip() for line in text.strip().splitlines())
    return Markup(joined) if isinstance(text, Markup) else joined


@cache
def _markdown() -> MarkdownIt:
    from markdown_it import MarkdownIt

    md = MarkdownIt("commonmark", {"html": False})

    def em_open(self: object, tokens: object, idx: int, options: object, env: object) -> str:
        return '<em class="assumed">'  # the only emphasis in a source: *assumed*

    md.add_render_rule("em_open", em_open)
    return md


def _inline(text: str) -> str:
    from markupsafe import Markup

    return Markup(_markdown().renderInline(text))  # markdown-it escapes; raw HTML is off


@cache
def _environment(autoescape: bool) -> jinja2.Environment:
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("rfseek.experiments", _TEMPLATES),
        autoescape=autoescape,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
    )
    env.filters["paragraph"] = _paragraph
    env.filters["inline"] = _inline
    return env


def _css() -> str:
    return (resources.files("rfseek.experiments") / _TEMPLATES / "report.css").read_text(
        encoding="utf-8"
    )


def render_markdown(view: ReportView) -> str:
    """``report.md`` of a reproduction."""
    text = _environment(False).get_template("report.md.j2").render(v=view)
    return text.rstrip() + "\n"


def render_html(view: ReportView) -> str:
    """``report.html``: one self-contained page (no scripts, no fonts, no network)."""
    from markupsafe import Markup

    css = Markup(_css())  # the package's own stylesheet
    return _environment(True).get_template("report.html.j2").render(v=view, css=css)
