"""rfseek: find a Rayleigh-fading radio source with an indoor UAV.

The physics lives in pure, compiled functions (``rfseek.radio``, ``rfseek.world``,
``rfseek.engine``); the command line, plots and environments are thin faces on them.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from rfseek import _numba_cache

if TYPE_CHECKING:
    import pandas

_numba_cache.configure()  # before any kernel is compiled or loaded
_numba_cache.guard_concurrent_writers()

from rfseek._version import __version__  # noqa: E402

# Registers the Gymnasium environment RfSeek-v0 (cheap: gymnasium's registry, no env built).
from rfseek.envs import registration as _registration  # noqa: E402, F401


def load(path: str | os.PathLike[str]) -> pandas.DataFrame:
    """Every stored episode of a result as one tidy pandas DataFrame, read-only.

    ``path``: the ``--out`` of ``rfseek sweep``, ``reproduce``, ``compare``, ``study`` or
    ``run``. One row per episode, the cell's parameters as columns; a truncated episode has
    ``censored`` True and its ``time_s`` is only a lower bound (``rfseek.experiments.load``).
    Needs the ``data`` extra (``pip install 'rfseek[data]'``).
    """
    from rfseek.experiments.load import load as _load

    return _load(path)


def load_summary(path: str | os.PathLike[str]) -> pandas.DataFrame:
    """One row per stored cell of a result: its parameters and its ``Summary``, read-only."""
    from rfseek.experiments.load import load_summary as _load_summary

    return _load_summary(path)


__all__ = ["__version__", "load", "load_summary"]
