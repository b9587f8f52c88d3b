"""The ``rfseek`` command line: thin faces over the library, no physics here.

Exit codes (``main``): 0 done; 2 bad input (a typed ``RfseekError``, or a usage error of
click: an unknown option, a value that is not one of an option's choices, printed as one
``error:`` line naming the command's ``--help``); 1 a runtime failure (an unexpected
exception, out of memory), printed as one line naming its type; 130 Ctrl-C; 143 SIGTERM.
``RFSEEK_DEBUG=1`` or ``rfseek --debug`` prints the traceback as well. ``rfseek --version``
prints the version (package metadata); ``--install-completion`` / ``--show-completion``
are Typer's shell completion, answered by ``main`` (``_RFSEEK_COMPLETE``).
"""

from __future__ import annotations

import os
import signal
import sys
import traceback
from collections.abc import Sequence
from types import FrameType
from typing import Any

import typer
import typer.main
from rich.console import Console
from rich.markup import escape
from typer._click import exceptions as click_exceptions  # typer's vendored click

from rfseek._numba_cache import raise_outside_compiler
from rfseek.errors import (
    EXIT_INTERRUPTED,
    EXIT_RUNTIME,
    EXIT_TERMINATED,
    EXIT_USAGE,
    RfseekError,
    Terminated,
)

from . import _app
from . import bench as _bench  # noqa: F401  (each module registers its commands)
from . import compare as _compare  # noqa: F401
from . import export as _export  # noqa: F401
from . import fly as _fly  # noqa: F401
from . import maps as _maps  # noqa: F401
from . import radiomap as _radiomap  # noqa: F401
from . import rss_trace as _rss_trace  # noqa: F401
from . import run as _run  # noqa: F401
from . import study as _study  # noqa: F401
from . import sweep as _sweep  # noqa: F401
from . import train as _train  # noqa: F401
from . import tune as _tune  # noqa: F401
from ._app import app

__all__ = ["app", "main"]

DEBUG_HINT = "run with RFSEEK_DEBUG=1 for the traceback"


def _debug(argv: Sequence[str]) -> bool:
    flag = os.environ.get("RFSEEK_DEBUG", "").strip().lower() not in ("", "0", "false", "no")
    return flag or _app.debug_requested(argv)


_SIGNALS_SEEN: list[int] = []  # typer turns KeyboardInterrupt into exit 130: remember which


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    _SIGNALS_SEEN.append(signum)
    raise_outside_compiler(signum, frame, lambda: Terminated(f"signal {signum}"))


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    _SIGNALS_SEEN.append(signum)
    raise_outside_compiler(signum, frame, KeyboardInterrupt)


def _error(message: str) -> None:
    Console(stderr=True, soft_wrap=True).print(f"[bold red]error:[/] {escape(message)}")


def _one_line(text: str) -> str:
    return " ".join(text.split())


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of the console script: every error one line, with its exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = _debug(args)
    previous: list[tuple[int, Any]] = []
    _SIGNALS_SEEN.clear()
    try:
        for signum, handler in ((signal.SIGTERM, _raise_terminated),
                                (signal.SIGINT, _raise_interrupt)):  # fmt: skip
            previous.append((int(signum), signal.signal(signum, handler)))
    except ValueError:  # not the main thread: leave the signals alone
        pass
    code = 0
    try:
        # Click's own main loop turns KeyboardInterrupt into exit 130 and hides which signal
        # it was; run the command here so Ctrl-C and SIGTERM (``Terminated``) stay apart.
        command = typer.main.get_command(app)
        # Typer's shell completion (_RFSEEK_COMPLETE=complete_bash …, what the script from
        # --show-completion runs): answers and exits; nothing otherwise.
        command._main_shell_completion({}, "rfseek")
        with command.make_context("rfseek", args) as ctx:
            command.invoke(ctx)
    except typer.Exit as exc:  # a command's own exit status (``--help`` included)
        code = exc.exit_code
        if code in (EXIT_INTERRUPTED, EXIT_TERMINATED) and _SIGNALS_SEEN:
            code = EXIT_TERMINATED if signal.SIGTERM in _SIGNALS_SEEN else EXIT_INTERRUPTED
    except (KeyboardInterrupt, typer.Abort) as exc:
        code = _interrupted(exc)
    except click_exceptions.UsageError as exc:  # usage errors: click's message, one line, exit 2
        if debug:
            traceback.print_exc()
        if isinstance(exc, click_exceptions.NoArgsIsHelpError):
            exc.show()  # a group called without a command: its help
        else:
            _error(_usage_line(exc))
        code = exc.exit_code
    except click_exceptions.ClickException as exc:
        if debug:
            traceback.print_exc()
        exc.show()
        code = exc.exit_code
    except RfseekError as exc:
        if debug:
            traceback.print_exc()
        _error(str(exc))
        code = exc.exit_code
    except MemoryError:
        if debug:
            traceback.print_exc()
        _error(
            "out of memory: the run needs more memory than this machine has; lower "
            f"--episodes (or --t-max-s, the sample rate) and try again ({DEBUG_HINT})"
        )
        code = EXIT_RUNTIME
    except Exception as exc:
        if debug:
            traceback.print_exc()
        if _SIGNALS_SEEN:
            # Raised while unwinding from a signal: an interrupt that lands inside a lock's
            # wait (the thread pool's, CPython's Condition.wait) can surface as another error
            # ("release unlocked lock"); the run was stopped, so say so and exit 130/143.
            code = _interrupted(exc)
        else:
            detail = _one_line(str(exc))
            _error(f"{type(exc).__name__}: {detail} ({DEBUG_HINT})" if detail else
                   f"{type(exc).__name__} ({DEBUG_HINT})")  # fmt: skip
            code = EXIT_RUNTIME
    finally:
        for number, old in previous:
            signal.signal(number, old)
    sys.exit(code)


def _usage_line(exc: click_exceptions.UsageError) -> str:
    """Click's usage error as one line, naming the command's help."""
    message = _one_line(exc.format_message()).replace("Value error, ", "")
    where = exc.ctx.command_path if exc.ctx is not None else "rfseek"
    return f"{message} (see {where} --help)"


def _interrupted(exc: BaseException) -> int:
    """The one line and exit code of a run stopped by Ctrl-C (130) or SIGTERM (143)."""
    sigterm = getattr(exc, "exit_code", None) == EXIT_TERMINATED  # any SIGTERM interrupt class
    if isinstance(exc, Terminated) or sigterm or signal.SIGTERM in _SIGNALS_SEEN:
        _error("terminated (SIGTERM)")
        return EXIT_TERMINATED
    _error("interrupted (Ctrl-C)")
    return EXIT_INTERRUPTED


assert click_exceptions.UsageError.exit_code == EXIT_USAGE  # usage errors keep exit code 2
