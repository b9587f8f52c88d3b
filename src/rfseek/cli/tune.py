"""``rfseek tune``: an Optuna search over a navigator's parameters, stored and resumable.

The face only: a tune config → ``rfseek.experiments.tune.run_tune`` (the folder, the
objective, the pruning and the seeding are described there) → the printed table of trials
and ``best.toml``; ``--confirm N`` then flies the best against the default on fresh seeds.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import Progress, TaskID
from rich.table import Table

from ._app import app
from .sweep import _Bar, _progress, _resume_hint

if TYPE_CHECKING:
    from rfseek.engine import Summary
    from rfseek.experiments.tune import Confirmation, TuneOutcome

__all__: list[str] = []

SHOWN_TRIALS = 10  # the table's rows: the best trials, and trial 0


class _TrialBar:
    """One bar over the trials, one over the current trial's episodes."""

    def __init__(self, progress: Progress) -> None:
        self.progress = progress
        self.trials: TaskID | None = None
        self.episodes: TaskID | None = None

    def start(self, total_trials: int, done_trials: int) -> None:
        self.trials = self.progress.add_task("trials", total=total_trials, completed=done_trials)

    def trial(self, index: int, params: dict[str, float | int | str | bool], episodes: int) -> None:
        if self.episodes is not None:
            self.progress.remove_task(self.episodes)
            if self.trials is not None:
                self.progress.advance(self.trials, 1)
        shown = ", ".join(f"{k}={_fmt(v)}" for k, v in params.items())
        self.episodes = self.progress.add_task(escape(f"trial {index}: {shown}"), total=episodes)

    def cell(self, cell_id: str, stored: bool) -> None:
        pass

    def advance(self, episodes: int) -> None:
        if self.episodes is not None:
            self.progress.advance(self.episodes, episodes)


def _fmt(value: object) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


@app.command("tune")
def tune_command(
    config: Annotated[
        Path, typer.Argument(help="A tune config (.toml): a sweep's world and cells, [tune].")
    ],
    out: Annotated[Path, typer.Option("--out", help="Tune folder (created if needed).")],
    trials: Annotated[
        int,
        typer.Option("--trials", help="Trials in the folder when done (complete or pruned)."),
    ] = 20,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue a tune: its trials and stored cells.")
    ] = False,
    workers: Annotated[
        int | None, typer.Option("--workers", help="Threads per cell (default: all cores).")
    ] = None,
    confirm: Annotated[
        int | None,
        typer.Option(
            "--confirm",
            help="Then fly the best and the default, this many episodes a cell, on fresh "
            "seeds ([tune] confirm_seed) and test them cell by cell.",
        ),
    ] = None,
) -> None:
    """Search a navigator's parameters with Optuna (TPE, pruning) over a sweep's cells.

    Each trial's cells are scored by the censored median time over the oracle and the
    success rate (docs/model.md §5.6); every trial is stored as a sweep in DIR/trials/, the
    best as DIR/best.toml.

    Example: rfseek tune configs/tune-calibration.toml --trials 30 --out out/tune
    """
    from rfseek.errors import ConfigError
    from rfseek.experiments.tune import load_tune_config, require_optuna, run_tune

    cfg = load_tune_config(config)
    require_optuna()  # before the header: without the extra, one line and nothing else
    if confirm is not None and confirm < 1:
        raise ConfigError(f"--confirm must be >= 1 episodes, got {confirm}")
    console = Console()
    console.print(
        f"tune {escape(cfg.base.name)}: {cfg.settings.navigator}, "
        f"{len(cfg.settings.parameters)} parameters, {trials} trials × "
        f"{cfg.base.n_cells} cells × {cfg.base.episodes} episodes → {escape(str(out))}"
    )
    with _progress(console) as progress:
        try:
            outcome = run_tune(
                cfg, out, trials=trials, resume=resume, workers=workers,
                monitor=_TrialBar(progress),
            )  # fmt: skip
        except KeyboardInterrupt:
            progress.stop()
            console.print(
                f"[bold yellow]stopped:[/] the finished trials and cells are kept in "
                f"{escape(str(out))}; resume with:\n  "
                f"{escape(_resume_hint(sys.argv[1:], add_resume=True))}"
            )
            raise
    _print_trials(console, outcome)
    if confirm is not None:
        from rfseek.experiments.tune import confirm_best

        with _progress(console) as progress:
            result = confirm_best(cfg, out, confirm, workers=workers, monitor=_Bar(progress))
        _print_confirmation(console, result)


def _print_trials(console: Console, outcome: TuneOutcome) -> None:
    records = list(outcome.trials)
    if not records:
        return
    names = list(records[0].params)
    ranked = sorted(records, key=lambda r: (r.state != "complete", _key(r.value), r.index))
    shown = ranked[:SHOWN_TRIALS]
    shown += [r for r in records if r.index == 0 and r not in shown]
    table = Table(title=f"{len(records)} trials (objective: lower is better)")
    for head in ("trial", "state", "objective", "cells", *names):
        table.add_column(head, justify="right")
    for r in shown:
        table.add_row(
            str(r.index), r.state, f"{r.value:.4f}", str(r.cells),
            *(_fmt(r.params.get(n)) for n in names),
        )  # fmt: skip
    console.print(table)
    pruned = sum(r.state == "pruned" for r in records)
    console.print(f"{outcome.ran} trials run now, {pruned} pruned in all")
    if outcome.best is not None:
        b = outcome.best
        shown_params = ", ".join(f"{k} = {_fmt(v)}" for k, v in b.params.items())
        console.print(
            f"best: trial {b.index} ({b.value:.4f}): {escape(shown_params)}; "
            f"wrote {escape(str(outcome.root / 'best.toml'))}"
        )


def _key(value: float) -> float:
    return value if math.isfinite(value) else math.inf


def _print_confirmation(console: Console, result: Confirmation) -> None:
    table = Table(
        title=escape(
            f"confirmation: {result.episodes} episodes a cell, seed {result.seed} "
            "(median [s], success; Mann–Whitney U, Holm)"
        )
    )
    for head in ("v [m/s]", "T_S [s]", "default", "tuned", "p", "p (Holm)", "intervals"):
        table.add_column(escape(head), justify="right")
    verdict = {1: "tuned better", -1: "default better", 0: "cannot tell"}
    for c in result.cells:
        table.add_row(
            f"{c.speed_mps:g}", f"{c.window_s:g}", _median(c.default), _median(c.tuned),
            f"{c.p_value:.2g}", f"{c.p_holm:.2g}", verdict[c.interval],
        )  # fmt: skip
    console.print(table)
    word = "significant" if result.significant else "not significant"
    console.print(
        f"tuned against default: {result.wins} cells faster, {result.losses} slower at "
        f"p < 0.05 (Holm): {word}"
    )


def _median(summary: Summary) -> str:
    median, rate = summary.median_time_s, summary.success_rate
    text = f"{median:.0f}" if math.isfinite(median) else "> T_max"
    return f"{text} ({rate:.0%})"
