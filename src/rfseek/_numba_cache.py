"""Keep numba's on-disk cache honest across edits of the compiled kernels.

numba's ``cache=True`` re-validates a cached function against its own source file only: when a
kernel in one file calls a kernel in another that has changed, the stale machine code would
be loaded. rfseek therefore points numba at a cache folder named by a digest of the whole
package's source, so any edit starts a fresh cache. An explicit ``NUMBA_CACHE_DIR`` in the
environment is respected as it is.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path


def source_digest(package_dir: Path) -> str:
    """A short digest of every ``.py`` file of the package (paths and contents)."""
    digest = hashlib.sha256()
    for path in sorted(package_dir.rglob("*.py")):
        digest.update(path.relative_to(package_dir).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def configure() -> None:
    """Set numba's cache folder to one keyed by the package source (unless the user set one)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "rfseek"
    folder = base / "numba" / source_digest(Path(__file__).parent)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        folder = Path(tempfile.gettempdir()) / "rfseek-numba" / folder.name
        folder.mkdir(parents=True, exist_ok=True)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    try:  # numba already imported: its config was read; update it too
        import sys

        if "numba" in sys.modules:
            sys.modules["numba"].config.CACHE_DIR = str(folder)
    except AttributeError:  # pragma: no cover - numba without a config module
        pass
