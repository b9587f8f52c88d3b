"""The one Typer application; each command module registers itself on it.

Every command's (and sub-command's) help ends with an example line, ``Example: rfseek ...``
(``tests/cli/test_habits.py`` walks the whole app and checks it). Shell completion is Typer's
own: ``rfseek --install-completion`` / ``rfseek --show-completion bash``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated

import typer

app = typer.Typer(
    name="rfseek",
    help="Find a Rayleigh-fading radio source with an indoor UAV.\n\n"
    "Example: rfseek reproduce --preset quick --out out/reproduce-quick",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_show_locals=False,
    rich_markup_mode=None,  # help texts carry units like [m/s]: not rich markup
)


def _version(value: bool) -> None:
    if value:
        from rfseek._version import __version__

        typer.echo(f"rfseek {__version__}")
        raise typer.Exit(0)


@app.callback()
def _global_options(
    debug: Annotated[
        bool,
        typer.Option("--debug", help="Print the traceback of an error (or set RFSEEK_DEBUG=1)."),
    ] = False,
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print rfseek's version and exit."
        ),
    ] = False,
) -> None:
    """Find a Rayleigh-fading radio source with an indoor UAV.

    Example: rfseek reproduce --preset quick --out out/reproduce-quick
    """


def debug_requested(argv: Sequence[str]) -> bool:
    """True if ``--debug`` comes before the command name (the global option's place)."""
    for arg in argv:
        if arg == "--debug":
            return True
        if not arg.startswith("-"):
            return False
    return False
