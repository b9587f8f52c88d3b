"""``rfseek sweep``, ``config show``, ``reproduce`` and ``plot``: sweeps into a store, and
their figures and reports (``report.html``; ``report.md`` for a reproduction)."""

from __future__ import annotations

import shlex
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal, cast

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from rfseek.errors import ConfigError, WriteError

from ._app import app
from ._options import BackendOpt, ReproducePresetOpt

if TYPE_CHECKING:
    from rfseek.experiments import SweepConfig

config_app = typer.Typer(
    help="Sweep configs: show the built-in presets as TOML.\n\nExample: rfseek config show quick"
)
app.add_typer(config_app, name="config")

OutDirOpt = Annotated[Path, typer.Option("--out", help="Sweep folder (created if needed).")]
WorkersOpt = Annotated[
    int | None,
    typer.Option("--workers", help="Threads per cell (local: default all cores; dask: 1)."),
]


class _Bar:
    """One rich progress bar over the whole sweep (total = all episodes)."""

    def __init__(self, progress: Progress) -> None:
        self.progress = progress
        self.task: TaskID | None = None

    def start(self, total_episodes: int, done_episodes: int) -> None:
        self.task = self.progress.add_task("sweep", total=total_episodes)
        self.progress.update(self.task, completed=done_episodes)

    def cell(self, cell_id: str) -> None:
        if self.task is not None:
            self.progress.update(self.task, description=escape(cell_id))

    def advance(self, episodes: int) -> None:
        if self.task is not None:
            self.progress.advance(self.task, episodes)


def _progress(console: Console) -> Progress:
    return Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        "left",
        TimeRemainingColumn(),
        console=console,
        transient=True,
    )


def _resume_hint(argv: list[str], add_resume: bool) -> str:
    args = list(argv)
    if add_resume and "--resume" not in args:
        args.append("--resume")
    return "rfseek " + " ".join(shlex.quote(a) for a in args)


def _load(config: str) -> SweepConfig:
    """A config file, or a preset by name."""
    from rfseek.experiments import load_config, preset, preset_names

    path = Path(config)
    if not path.exists() and config in preset_names():
        return preset(config)
    if not path.exists() and "." not in config and "/" not in config:
        preset(config)  # raises, naming the presets
    return load_config(path)


@app.command("sweep")
def sweep_command(
    config: Annotated[str, typer.Argument(help="A sweep config (.toml) or a preset name.")],
    out: OutDirOpt,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue a sweep: skip the stored cells.")
    ] = False,
    workers: WorkersOpt = None,
    backend: BackendOpt = "local",
    address: Annotated[
        str | None,
        typer.Option("--address", help="Dask scheduler tcp://HOST:PORT (default: local)."),
    ] = None,
) -> None:
    """Run every navigator × speed × window cell of a sweep into a result folder.

    Example: rfseek sweep quick --out runs/quick
    """
    from rfseek.experiments import run_sweep
    from rfseek.experiments.report_html import redraw_folder

    cfg = _load(config)
    if backend not in ("local", "dask"):
        raise ConfigError(f"--backend must be local or dask, got {backend!r}")
    chosen = cast(Literal["local", "dask"], backend)
    console = Console()
    console.print(
        f"sweep {escape(cfg.name)}: {cfg.n_cells} cells × {cfg.episodes} episodes "
        f"→ {escape(str(out))}"
    )
    with _progress(console) as progress:
        try:
            outcome = run_sweep(
                cfg, out, resume=resume, workers=workers, backend=chosen,
                address=address, monitor=_Bar(progress), on_warning=_warner(console),
            )  # fmt: skip
        except KeyboardInterrupt as exc:
            progress.stop()
            _interrupted(console, out, cfg, sys.argv[1:], add_resume=True, exc=exc)
        except WriteError as exc:
            progress.stop()
            _write_failed(exc, out, cfg, sys.argv[1:], add_resume=True)
    console.print(
        f"{len(outcome.ran)} cells run, {len(outcome.skipped)} already stored; "
        f"summary: {escape(str(out / 'summary.csv'))}"
    )
    written = redraw_folder(out)
    console.print(f"report: {escape(str(written[-1]))} (figures in {escape(str(out / 'figures'))})")


def _warner(console: Console) -> Callable[[str], None]:
    def warn(message: str) -> None:
        console.print(f"[bold yellow]warning:[/] {escape(message)}", soft_wrap=True)

    return warn


def _kept(out: Path, cfg: SweepConfig) -> int:
    """Cells stored whole in ``out`` (damaged files not counted)."""
    from rfseek.experiments import SweepStore

    return len(SweepStore(out, cfg).completed())


def _interrupted(
    console: Console,
    out: Path,
    cfg: SweepConfig,
    argv: list[str],
    *,
    add_resume: bool,
    exc: KeyboardInterrupt,
) -> None:
    """Say what was kept and how to go on; exit 130 for Ctrl-C, 143 for SIGTERM."""
    from rfseek.experiments.sweep import Terminated

    code = Terminated.exit_code if isinstance(exc, Terminated) else 130
    what = "terminated" if isinstance(exc, Terminated) else "interrupted"
    console.print(
        f"[bold yellow]{what}:[/] {_kept(out, cfg)} finished cells kept in "
        f"{escape(str(out))}; resume with:\n  {escape(_resume_hint(argv, add_resume))}"
    )
    raise typer.Exit(code)


def _write_failed(exc: WriteError, out: Path, cfg: SweepConfig, argv: list[str], *,
                  add_resume: bool) -> None:  # fmt: skip
    """A write failed mid-sweep (a full disk): one line with what was kept and the resume."""
    raise WriteError(
        f"{exc}; {_kept(out, cfg)} finished cells kept in {out}; make room, then resume with: "
        f"{_resume_hint(argv, add_resume)}"
    ) from None


@config_app.command("show")
def show_command(
    name: Annotated[
        str, typer.Argument(help="Preset name (paper, quick, calibration) or a .toml file.")
    ],
) -> None:
    """Print a preset (or a checked config file) as TOML, every default written out.

    Example: rfseek config show paper
    """
    from rfseek.experiments import dumps_config

    typer.echo(dumps_config(_load(name)), nl=False)


@app.command("reproduce")
def reproduce_command(
    out: OutDirOpt,
    episodes: Annotated[
        int | None, typer.Option("--episodes", help="Episodes per cell (default: the preset's).")
    ] = None,
    preset_name: ReproducePresetOpt = "paper",
    workers: WorkersOpt = None,
    t_max_s: Annotated[
        float | None, typer.Option("--t-max-s", hidden=True, help="Override T_max [s] (tests).")
    ] = None,
) -> None:
    """Run the paper's sweep (resumable); write Fig. 2, Fig. 4a–c, report.md and report.html.

    Example: rfseek reproduce --preset quick --out out/reproduce-quick
    """
    from rfseek.experiments.report_html import write_report_html
    from rfseek.experiments.reproduce import reproduce, reproduce_config

    cfg = reproduce_config(preset_name, episodes=episodes, t_max_s=t_max_s)
    console = Console()
    console.print(
        f"reproduce {escape(cfg.name)}: {cfg.n_cells} cells × {cfg.episodes} episodes "
        f"→ {escape(str(out))}"
    )
    with _progress(console) as progress:
        try:
            written = reproduce(
                cfg, out, workers=workers, monitor=_Bar(progress), on_warning=_warner(console)
            )
        except KeyboardInterrupt as exc:
            progress.stop()
            _interrupted(console, out, cfg, sys.argv[1:], add_resume=False, exc=exc)
        except WriteError as exc:
            progress.stop()
            _write_failed(exc, out, cfg, sys.argv[1:], add_resume=False)
    written.append(write_report_html(out))
    for path in written:
        console.print(f"wrote {escape(str(path))}")


@app.command("plot")
def plot_command(
    folder: Annotated[
        Path, typer.Argument(help="A sweep folder: the --out of rfseek sweep or reproduce.")
    ],
) -> None:
    """Redraw a sweep's figures (PNG, PDF) and reports from its stored tables; runs nothing.

    Writes figures/ and report.html; for a reproduce folder Fig. 2, 4a–c and report.md too.

    A sweep still running or interrupted is drawn from its finished cells.

    Example: rfseek plot out/reproduce-quick
    """
    from rfseek.experiments.report_html import redraw_folder

    console = Console()
    for path in redraw_folder(folder):
        console.print(f"wrote {escape(str(path))}")
