"""The reports' view-model: what ``report.md`` and ``report.html`` show, as frozen records.

``build_view`` reads a sweep folder's config, manifest, summary and claims into one
``ReportView``; the templates (``templates/report.md.j2``, ``templates/report.html.j2``, rendered
by ``report_render``) only lay it out. Numbers arrive here as the text the reports print
(``time_text``, ``ratio_text``, percentages); no other formatting is decided here.
"""

from __future__ import annotations

import base64
import io
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from .claims import (
    AISLE_WIDTH_M,
    DOES_NOT_HOLD,
    HOLDS,
    LATTICE_STEP_M,
    RULES,
    SIGNIFICANCE,
    UNDECIDED,
    evaluate_claims,
)
from .config import SweepConfig, dumps_config
from .provenance import NavigatorRow, SettingRow, manifest_line, navigator_rows, setting_rows
from .store import CONFIG_FILE, SUMMARY_FILE, CellSummary

__all__ = [
    "FIG2_DURATION_S",
    "FIG2_FILE",
    "FIG2_START_DISTANCE_M",
    "FIGURES_DIR",
    "LOW_SUCCESS",
    "SWEEP_FIGURE",
    "CellRow",
    "ClaimView",
    "Fig4Target",
    "FigureView",
    "Image",
    "ReportView",
    "SweepTarget",
    "VerdictCount",
    "build_view",
    "cell_note",
    "fig4_targets",
    "ratio_text",
    "state1_text",
    "sweep_note",
    "sweep_targets",
    "time_text",
]

FIGURES_DIR = "figures"
FIG2_FILE = "fig2_rss.png"
SWEEP_FIGURE = "convergence_{label}.png"  # under figures/, one per navigator of a plain sweep
FIG2_START_DISTANCE_M = 100.0  # as ``rfseek rss-trace``: start 100 m from the source
FIG2_DURATION_S = 20.0  # [s] of flight per speed
LOW_SUCCESS = 0.9  # cells below this success rate are flagged in the figures and tables
_VERDICT_CLASS = {HOLDS: "holds", DOES_NOT_HOLD: "fails"}  # anything else: undecided


# ---------------------------------------------------------------- numbers as text


def time_text(x: float) -> str:
    """A time [s] for the tables: ``—`` undefined, ``> T_max`` censored, ``−∞`` no lower bound."""
    if math.isnan(x):
        return "—"
    if math.isinf(x):
        return "> T_max" if x > 0 else "−∞"
    return f"{x:.0f}"


def ratio_text(time_s: float, oracle_s: float) -> str:
    """A time as a multiple of the oracle's (shortest-flight) time."""
    if math.isinf(time_s):
        return "> T_max / oracle"
    return f"{time_s / oracle_s:.1f}" if oracle_s > 0 else "—"


def _pct(x: float) -> str:
    return "—" if math.isnan(x) else f"{x:.0%}"


def state1_text(rate: float, median_s: float) -> str:
    """The share of episodes that reached s = 1, with the median first time [s] among them."""
    if math.isnan(rate):
        return "—"
    return f"{rate:.0%} ({time_text(median_s)})" if rate > 0 else f"{rate:.0%}"


def sweep_note(row: CellSummary) -> str:
    """Why a cell's numbers need care: low success, censored median."""
    s = row.summary
    notes = []
    if s.success_rate < LOW_SUCCESS:
        notes.append(f"low success (< {LOW_SUCCESS:.0%})")
    if math.isinf(s.median_time_s):
        notes.append("median censored")
    return "; ".join(notes)


def cell_note(row: CellSummary) -> str:
    """``sweep_note``, and lattice truncation for a long step that failed (a reproduction)."""
    notes = [sweep_note(row)] if sweep_note(row) else []
    if row.step_m >= LATTICE_STEP_M and row.summary.success_rate < LOW_SUCCESS:
        notes.append("step ≥ 2 × aisle: lattice truncation (§6)")
    return "; ".join(notes)


# ---------------------------------------------------------------- which figures


@dataclass(frozen=True)
class Fig4Target:
    """One Fig. 4 panel of a reproduction: its letter, navigator label and PNG path."""

    letter: str
    label: str
    png: Path


def fig4_targets(
    config: SweepConfig, rows: Sequence[CellSummary], folder: Path
) -> list[Fig4Target]:
    """Each Fig. 4 panel that has stored cells, one per navigator in config order."""
    targets = []
    for k, nav in enumerate(config.navigators):
        label = nav.resolved_label
        if not any(r.navigator == label for r in rows):
            continue
        letter = chr(ord("a") + k) if k < 26 else str(k)
        targets.append(
            Fig4Target(letter, label, folder / FIGURES_DIR / f"fig4{letter}_{label}.png")
        )
    return targets


@dataclass(frozen=True)
class SweepTarget:
    """One figure of a plain sweep: its navigator label and PNG path."""

    label: str
    png: Path


def sweep_targets(
    folder: Path, config: SweepConfig, rows: Sequence[CellSummary]
) -> list[SweepTarget]:
    """Each plain sweep's figure that has stored cells, one per navigator in config order."""
    labels = [n.resolved_label for n in config.navigators]
    return [
        SweepTarget(label, folder / FIGURES_DIR / SWEEP_FIGURE.format(label=label))
        for label in labels
        if any(r.navigator == label for r in rows)
    ]


# ---------------------------------------------------------------- the records


@dataclass(frozen=True)
class CellRow:
    """One row of a figure's table, every number as the reports print it."""

    speed: str
    window: str
    step: str
    n: str
    success: str
    success_low: str
    success_high: str
    median: str
    median_low: str
    median_high: str
    mean: str
    mean_low: str
    mean_high: str
    oracle: str
    ratio: str
    state1: str  # the paper's s = 1 event under the radius rule: "62 % (340)", or "—"
    note: str
    low_success: bool


@dataclass(frozen=True)
class Image:
    """A PNG embedded as a data URI, with its size [px] (None: not a readable image)."""

    uri: str
    width: int | None
    height: int | None


@dataclass(frozen=True)
class FigureView:
    """One figure with its files, the table behind it (none for Fig. 2) and its image."""

    anchor: str
    key: str  # "2", "4a" (a reproduction) or "1", "2", ... (a plain sweep)
    label: str  # the navigator's label ("" for Fig. 2)
    png: str  # relative to the folder, e.g. figures/fig4a_q-varying.png
    png_name: str  # fig4a_q-varying.png
    pdf: str
    image: Image | None  # None: the PNG is missing
    table: tuple[CellRow, ...]


@dataclass(frozen=True)
class ClaimView:
    """One claim with its verdict (and the verdict's class: holds, fails, undecided)."""

    number: int
    claim: str
    verdict: str
    verdict_class: str
    rule: str
    evidence: tuple[str, ...]


@dataclass(frozen=True)
class VerdictCount:
    """How many claims got one verdict (and the verdict's class)."""

    verdict: str
    verdict_class: str
    n: int


@dataclass(frozen=True)
class ReportView:
    """Everything a report of one sweep folder shows."""

    reproduction: bool  # made by ``rfseek reproduce`` (claims, Fig. 2 and Fig. 4a–c)
    name: str
    stored: int
    total: int
    episodes: int
    seed: int
    map_name: str
    t_max: str  # [s]
    radius_rule: bool  # success within r_v; the paper's s = 1 event is reported beside it
    success_radius: str  # r_v [m]
    pathloss: str
    domain: str
    generator: str
    fig2_channel: str  # the channel Fig. 2 flies, in words
    fig2_on_floor: bool  # Fig. 2 flies the floor's site (walls, shadowing), not distance alone
    manifest: str
    aisle_width: str  # [m]
    lattice_step: str  # [m]
    low_success: str  # a percentage
    fig2_start: str  # [m]
    fig2_duration: str  # [s]
    significance: str
    settings: tuple[SettingRow, ...]
    navigators: tuple[NavigatorRow, ...]
    fig2: FigureView | None  # a reproduction's Fig. 2
    figures: tuple[FigureView, ...]  # one per navigator with stored cells
    claims: tuple[ClaimView, ...]  # a reproduction's
    verdict_counts: tuple[VerdictCount, ...]  # holds, does not hold, undecided
    config_toml: str
    config_file: str
    summary_file: str
    figures_dir: str
    version: str


def _rows(rows: Sequence[CellSummary], note: Callable[[CellSummary], str]) -> tuple[CellRow, ...]:
    out = []
    for r in sorted(rows, key=lambda r: (r.speed_mps, r.window_s)):
        s = r.summary
        out.append(
            CellRow(
                speed=f"{r.speed_mps:g}",
                window=f"{r.window_s:g}",
                step=f"{r.step_m:g}",
                n=str(s.n),
                success=_pct(s.success_rate),
                success_low=_pct(s.success_ci_low),
                success_high=_pct(s.success_ci_high),
                median=time_text(s.median_time_s),
                median_low=time_text(s.median_time_ci_low_s),
                median_high=time_text(s.median_time_ci_high_s),
                mean=time_text(s.mean_time_s),
                mean_low=time_text(s.mean_time_ci_low_s),
                mean_high=time_text(s.mean_time_ci_high_s),
                oracle=f"{s.oracle_time_s:.0f}",
                ratio=ratio_text(s.median_time_s, s.oracle_time_s),
                state1=state1_text(s.state1_rate, s.median_state1_time_s),
                note=note(r),
                low_success=s.success_rate < LOW_SUCCESS,
            )
        )
    return tuple(out)


def _image(png: Path) -> Image | None:
    """The PNG as a data URI with its size from Pillow; None when the file is missing."""
    from PIL import Image as PILImage
    from PIL import UnidentifiedImageError

    try:
        data = png.read_bytes()
    except OSError:
        return None
    width: int | None = None
    height: int | None = None
    try:
        with PILImage.open(io.BytesIO(data)) as im:
            width, height = im.size
    except (UnidentifiedImageError, OSError, ValueError):
        pass  # not an image Pillow reads: the page leaves the size to the browser
    uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
    return Image(uri, width, height)


def _figure(
    folder: Path, png: Path, anchor: str, key: str, label: str, table: tuple[CellRow, ...]
) -> FigureView:
    return FigureView(
        anchor=anchor,
        key=key,
        label=label,
        png=png.relative_to(folder).as_posix(),
        png_name=png.name,
        pdf=png.with_suffix(".pdf").relative_to(folder).as_posix(),
        image=_image(png),
        table=table,
    )


def fig2_on_floor(config: SweepConfig) -> bool:
    """Whether a reproduction's Fig. 2 flies the floor's site (``traces.floor_flight_traces``)."""
    from .config_schema import _load_plan
    from .traces import floor_has_site

    return floor_has_site(_load_plan(config.map), config.channel.build())


def fig2_channel_text(config: SweepConfig, on_floor: bool) -> str:
    """The channel of Fig. 2 in words, for its caption."""
    c = config.channel
    if on_floor:
        return (
            f"{c.pathloss} path loss on {config.map.name} with its walls, one shadowing "
            f"realisation and LOS/NLOS fading"
        )
    return f"{c.pathloss} path loss, {c.domain} {c.generator} Rayleigh fading"


def _verdict_class(verdict: str) -> str:
    return _VERDICT_CLASS.get(verdict, "undecided")


def build_view(
    folder: Path, config: SweepConfig, rows: Sequence[CellSummary], *, reproduction: bool
) -> ReportView:
    """The view of a sweep folder: a reproduction's (claims, Fig. 2, Fig. 4) or a plain sweep's."""
    from rfseek._version import __version__

    fig2: FigureView | None = None
    claims: tuple[ClaimView, ...] = ()
    if reproduction:
        fig2 = _figure(folder, folder / FIGURES_DIR / FIG2_FILE, "fig2", "2", "", ())
        figures = tuple(
            _figure(
                folder,
                t.png,
                f"fig4{t.letter}",
                f"4{t.letter}",
                t.label,
                _rows([r for r in rows if r.navigator == t.label], cell_note),
            )
            for t in fig4_targets(config, rows, folder)
        )
        claims = tuple(
            ClaimView(
                c.number,
                c.claim,
                c.verdict,
                _verdict_class(c.verdict),
                RULES[c.number - 1],
                c.evidence,
            )
            for c in evaluate_claims(rows)
        )
    else:
        figures = tuple(
            _figure(
                folder,
                t.png,
                f"nav-{k}",
                str(k),
                t.label,
                _rows([r for r in rows if r.navigator == t.label], sweep_note),
            )
            for k, t in enumerate(sweep_targets(folder, config, rows), start=1)
        )
    counts = tuple(
        VerdictCount(
            v, _verdict_class(v), sum(c.verdict_class == _verdict_class(v) for c in claims)
        )
        for v in (HOLDS, DOES_NOT_HOLD, UNDECIDED)
    )
    on_floor = reproduction and fig2_on_floor(config)
    return ReportView(
        reproduction=reproduction,
        name=config.name,
        stored=len(rows),
        total=config.n_cells,
        episodes=config.episodes,
        seed=config.seed,
        map_name=config.map.name,
        t_max=f"{config.episode.t_max_s:g}",
        radius_rule=config.episode.success == "radius",
        success_radius=f"{config.episode.success_radius_m:g}",
        pathloss=config.channel.pathloss,
        domain=config.channel.domain,
        generator=config.channel.generator,
        fig2_channel=fig2_channel_text(config, on_floor),
        fig2_on_floor=on_floor,
        manifest=manifest_line(folder),
        aisle_width=f"{AISLE_WIDTH_M:g}",
        lattice_step=f"{LATTICE_STEP_M:g}",
        low_success=f"{LOW_SUCCESS:.0%}",
        fig2_start=f"{FIG2_START_DISTANCE_M:g}",
        fig2_duration=f"{FIG2_DURATION_S:g}",
        significance=SIGNIFICANCE,
        settings=tuple(setting_rows(config)),
        navigators=tuple(navigator_rows(config)),
        fig2=fig2,
        figures=figures,
        claims=claims,
        verdict_counts=counts,
        config_toml=dumps_config(config),
        config_file=CONFIG_FILE,
        summary_file=SUMMARY_FILE,
        figures_dir=FIGURES_DIR,
        version=__version__,
    )
