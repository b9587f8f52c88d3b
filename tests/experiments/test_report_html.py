"""``report.html``: one self-contained page, checked as written and as a browser renders it.

The browser test drives Debian's ``chromium`` headless, without Python dependencies: a copy
of the page gets a small script that, after ``load``, writes what it found (images decoded,
rows of the claims table) into the DOM, and ``--dump-dom`` prints that DOM. A screenshot of
the page itself (1280 × 2000 px) is kept as the test's artefact: in pytest's ``tmp_path``
(the path is printed; see it with ``pytest -s`` or ``-rA``) and, when the environment
variable ``RFSEEK_ARTIFACTS`` names a folder, copied there as
``report_html_<kind>.png``. Without chromium the test skips, except in CI (``CI=true``),
where it fails: install it with ``apt-get install chromium``.
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest

from rfseek.experiments import read_summary, run_sweep
from rfseek.experiments.claims import evaluate_claims
from rfseek.experiments.report_html import HTML_FILE, redraw_folder, write_report_html
from rfseek.experiments.reproduce import reproduce

from .conftest import tiny_config

CHROMIUM_TIMEOUT_S = 60.0
SCREENSHOT_SIZE = "1280,2000"  # [px] width, height
CHECK_SCRIPT = """<script>
window.addEventListener("load", function () {
  var images = Array.prototype.slice.call(document.images);
  var out = document.createElement("pre");
  out.id = "rfseek-check";
  out.textContent = JSON.stringify({
    images: images.length,
    loaded: images.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length,
    widths: images.map(function (i) { return i.naturalWidth; }),
    claims: document.querySelectorAll("#claims-table tbody tr").length,
    verdicts: Array.prototype.map.call(
      document.querySelectorAll("#claims-table tbody tr"),
      function (r) { return r.getAttribute("data-verdict"); }),
  });
  document.body.appendChild(out);
});
</script>
"""


@pytest.fixture(scope="module")
def folders(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A plain sweep folder and a reproduction of the same tiny config, with their pages."""
    root = tmp_path_factory.mktemp("report_html")
    config = tiny_config(episodes=3)
    sweep = root / "sweep"
    run_sweep(config, sweep)
    redraw_folder(sweep)
    repro = root / "reproduce"
    reproduce(config, repro)
    write_report_html(repro)
    return {"sweep": sweep, "reproduce": repro}


class _Tags(HTMLParser):
    """Every start tag with its attributes."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))


def _tags(page: str) -> list[tuple[str, dict[str, str | None]]]:
    parser = _Tags()
    parser.feed(page)
    return parser.tags


@pytest.mark.parametrize("kind", ["sweep", "reproduce"])
def test_report_html_embeds_every_figure_and_reaches_for_nothing_outside(
    folders: dict[str, Path], kind: str
) -> None:
    folder = folders[kind]
    page = (folder / HTML_FILE).read_text(encoding="utf-8")
    tags = _tags(page)
    sources = [a.get("src") or "" for t, a in tags if t == "img"]
    pngs = sorted((folder / "figures").glob("*.png"))
    assert len(sources) == len(pngs) >= 2
    assert all(s.startswith("data:image/png;base64,") for s in sources)
    assert not [t for t, _ in tags if t in ("script", "link", "iframe", "object")]
    assert not re.search(r"(src|href)\s*=\s*\"(https?:)?//", page)
    assert "@import" not in page and "url(" not in page
    assert page.count('<table class="summary">') == 2  # one table per navigator's figure
    assert page.count("<figcaption>") == len(pngs)


def test_report_html_reproduction_mirrors_the_markdown_report(folders: dict[str, Path]) -> None:
    folder = folders["reproduce"]
    page = (folder / HTML_FILE).read_text(encoding="utf-8")
    verdicts = re.findall(r'<tr class="claim" data-verdict="([^"]+)">', page)
    assert verdicts == [c.verdict for c in evaluate_claims(read_summary(folder))]
    assert page.count("Rule: ") == 5
    for anchor in ("fig2", "fig4a", "fig4b", "claims", "settings"):
        assert f'id="{anchor}"' in page
    assert '<em class="assumed">assumed</em>' in page
    assert "<strong>changed</strong> (paper: 1000)" in page  # 3 episodes, not the paper's
    md = (folder / "report.md").read_text(encoding="utf-8")
    for claim in re.findall(r"### Claim \d: (.*) — \*\*", md):
        assert html.escape(claim) in page


def _chromium() -> str:
    """The chromium executable; skip here, fail in CI, when there is none."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        reason = "chromium is not installed (apt-get install chromium): report.html unchecked"
        if os.environ.get("CI", "").lower() not in ("", "0", "false", "no"):
            pytest.fail(f"CI: {reason}")
        pytest.skip(reason)
    return exe


def _headless(exe: str, profile: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """Run headless chromium offline-minded, with its own throw-away profile."""
    command = [
        exe,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-extensions",
        f"--user-data-dir={profile}",
        *args,
    ]
    return subprocess.run(
        command, capture_output=True, text=True, timeout=CHROMIUM_TIMEOUT_S, check=False
    )


@pytest.mark.parametrize("kind", ["sweep", "reproduce"])
def test_report_html_renders_in_headless_chromium(
    folders: dict[str, Path], kind: str, tmp_path: Path
) -> None:
    exe = _chromium()
    page = (folders[kind] / HTML_FILE).read_text(encoding="utf-8")
    checked = tmp_path / "checked.html"
    checked.write_text(page.replace("</body>", CHECK_SCRIPT + "</body>"), encoding="utf-8")
    dump = _headless(
        exe, tmp_path / "profile-dom", "--virtual-time-budget=5000", "--dump-dom",
        checked.as_uri(),
    )  # fmt: skip
    found = re.search(r'<pre id="rfseek-check">(.*?)</pre>', dump.stdout, re.S)
    assert found, f"no check results in the DOM (rc {dump.returncode}): {dump.stderr[-2000:]}"
    result = json.loads(html.unescape(found.group(1)))
    n_figures = len(list((folders[kind] / "figures").glob("*.png")))
    assert result["images"] == n_figures and result["loaded"] == n_figures, result
    assert all(w > 0 for w in result["widths"]), result
    if kind == "reproduce":
        expected = [c.verdict for c in evaluate_claims(read_summary(folders[kind]))]
        assert result["claims"] == 5 and result["verdicts"] == expected, result

    shot = tmp_path / f"report_html_{kind}.png"
    run = _headless(
        exe, tmp_path / "profile-shot", f"--screenshot={shot}", f"--window-size={SCREENSHOT_SIZE}",
        "--hide-scrollbars", (folders[kind] / HTML_FILE).as_uri(),
    )  # fmt: skip
    assert shot.is_file(), f"no screenshot (rc {run.returncode}): {run.stderr[-2000:]}"
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 20_000
    print(f"screenshot: {shot}")
    artifacts = os.environ.get("RFSEEK_ARTIFACTS")
    if artifacts:
        Path(artifacts).mkdir(parents=True, exist_ok=True)
        shutil.copy2(shot, Path(artifacts) / shot.name)


@pytest.mark.parametrize("kind", ["sweep", "reproduce"])
def test_report_html_images_are_the_figures_with_their_pixel_size(
    folders: dict[str, Path], kind: str
) -> None:
    import base64
    import io

    from PIL import Image

    folder = folders[kind]
    images = [a for t, a in _tags((folder / HTML_FILE).read_text(encoding="utf-8")) if t == "img"]
    files = {p.read_bytes(): p for p in (folder / "figures").glob("*.png")}
    embedded = [base64.b64decode((a["src"] or "").split(",", 1)[1]) for a in images]
    assert sorted(files[data].name for data in embedded) == sorted(p.name for p in files.values())
    for attrs, data in zip(images, embedded, strict=True):
        with Image.open(io.BytesIO(data)) as im:
            assert (int(attrs["width"] or 0), int(attrs["height"] or 0)) == im.size
        assert im.size[0] > 100 and im.size[1] > 100


def test_report_templates_ship_with_the_package() -> None:
    from importlib import resources

    templates = resources.files("rfseek.experiments") / "templates"
    for name in ("report.md.j2", "report.html.j2", "report.css"):
        assert (templates / name).is_file(), name
    css = (templates / "report.css").read_text(encoding="utf-8")
    assert ".v-holds" in css and "url(" not in css and "@import" not in css


class _Text(HTMLParser):
    """The text of a page as a browser shows it (no style), whitespace collapsed."""

    def __init__(self) -> None:
        super().__init__()
        self.parts: list[str] = []
        self._skip = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self._skip += tag in ("style", "script")

    def handle_endtag(self, tag: str) -> None:
        self._skip -= tag in ("style", "script")

    def handle_data(self, data: str) -> None:
        if not self._skip:
            self.parts.append(data)

    def text(self) -> str:
        return re.sub(r"\s+", " ", "".join(self.parts))


def _md_plain(text: str) -> str:
    """A markdown line as its text: emphasis, strong and code marks dropped."""
    text = re.sub(r"\*\*(.+?)\*\*", r"\1", text)
    text = re.sub(r"(?<![\w*])\*(\S[^*]*?)\*(?![\w*])", r"\1", text)  # *assumed*, not T*
    text = re.sub(r"`([^`]*)`", r"\1", text)
    return re.sub(r"\s+", " ", text).strip()


def _md_prose(md: str) -> list[str]:
    """The prose of report.md: every paragraph and bullet (not headings, tables, file lists)."""
    prose = []
    for block in md.split("\n\n"):
        for line in block.strip().splitlines():
            if not line or line.startswith(("#", "|")) or line.endswith(":"):
                continue
            if line.startswith("- Fig. "):  # the figure list: its caption, after the files
                _, _, line = line.partition("(and `.pdf`).")
                if not line:
                    continue
            line = line.removeprefix("- ").removeprefix("How to read the numbers: ")
            prose.append(_md_plain(line))
    return prose


@pytest.mark.parametrize("rule", ["state", "radius"])
def test_report_prose_of_the_markdown_is_in_the_page(
    tmp_path: Path, folders: dict[str, Path], rule: str
) -> None:
    folder = folders["reproduce"]
    if rule == "radius":
        folder = tmp_path / "radius"
        config = tiny_config(episodes=2, episode={"t_max_s": 300.0, "success": "radius"})
        reproduce(config, folder)
        write_report_html(folder)
    md = (folder / "report.md").read_text(encoding="utf-8")
    parser = _Text()
    parser.feed((folder / HTML_FILE).read_text(encoding="utf-8"))
    page = parser.text()
    prose = _md_prose(md)
    assert len(prose) >= 10 + 4 * (rule == "radius")  # lede, manifest, reading, claims ...
    assert any(p.startswith("The time of a cell is the censored median") for p in prose)
    assert any("Received signal strength along a straight flight" in p for p in prose)
    assert ("The paper's event, P̄ above −40 dBm (s = 1)" in md) == (rule == "radius")
    missing = [p for p in prose if p not in page]
    assert not missing, missing
