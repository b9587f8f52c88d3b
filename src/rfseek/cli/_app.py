"""The one Typer application; each command module registers itself on it."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="rfseek",
    help="Find a Rayleigh-fading radio source with an indoor UAV.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
    rich_markup_mode=None,  # help texts carry units like [m/s]: not rich markup
)
