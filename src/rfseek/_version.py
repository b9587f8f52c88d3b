"""rfseek's version, from the package metadata (a root module: every floor may read it)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rfseek")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"
