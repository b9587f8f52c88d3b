"""rfseek: find a Rayleigh-fading radio source with an indoor UAV.

The physics lives in pure, compiled functions (``rfseek.radio``, ``rfseek.world``,
``rfseek.engine``); the command line, plots and environments are thin faces on them.
"""

from importlib.metadata import PackageNotFoundError, version

from rfseek import _numba_cache

_numba_cache.configure()  # before any kernel is compiled or loaded

try:
    __version__ = version("rfseek")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

# Registers the Gymnasium environment RfSeek-v0 (cheap: gymnasium's registry, no env built).
from rfseek.envs import registration as _registration  # noqa: E402, F401

__all__ = ["__version__"]
