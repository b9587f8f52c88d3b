"""Keep numba's on-disk cache honest across edits of the compiled kernels.

numba's ``cache=True`` re-validates a cached function against its own source file only: when a
kernel in one file calls a kernel in another that has changed, the stale machine code would
be loaded. rfseek therefore points numba at a cache folder named by a digest of the whole
package's source, so any edit starts a fresh cache. An explicit ``NUMBA_CACHE_DIR`` in the
environment is respected as it is.

numba's index is also unsafe when several processes fill one cold cache at once (a fresh
clone under pytest-xdist, with test subprocesses beside the workers): each writer reads the
index, picks the first free data file number and writes both back, so two processes compiling
*different* signatures of one kernel both pick ``….1.nbc``, and the index can end up naming
one signature's machine code for the other. numba then runs that code on the wrong argument
types: a float array summed as int64 gave −6755399441055744 instead of 8.0; a scalar for an
array is refused, other mixes read past an array. ``guard_concurrent_writers`` therefore
names each data file by a digest of its index key (signature, target, bytecode), writes it
before the index entry, and re-reads the index just before saving: a lost index entry only
costs a recompile, and an entry can only name its own code.

``raise_outside_compiler`` keeps signal handlers' exceptions out of numba's and llvmlite's
Python code (the compiler, the cache loader, LLVM objects' destructors).
"""

from __future__ import annotations

import _thread
import hashlib
import importlib.abc
import importlib.machinery
import os
import sys
import tempfile
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType, ModuleType
from typing import Any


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


_CACHING = "numba.core.caching"


def _key_number(key: object) -> int:
    """A number for a cache entry's data file, the same in every process for the same key."""
    return int(hashlib.sha256(repr(key).encode()).hexdigest()[:15], 16)


def _save(self: Any, key: object, data: object) -> None:
    """``IndexDataCacheFile.save`` that cannot mismatch a key and its data file (see above)."""
    data_name = self._data_name(_key_number(key))
    self._save_data(data_name, data)  # first: an index entry never names a missing file
    overloads = self._load_index()  # re-read just before writing: drop as little as possible
    if overloads.get(key) != data_name:
        overloads[key] = data_name
        self._save_index(overloads)


def _patch(caching: ModuleType) -> None:
    caching.IndexDataCacheFile.save = _save


class _PatchOnImport(importlib.abc.MetaPathFinder):
    """Patches numba's cache index when numba imports it (``import rfseek`` stays numba-free)."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname != _CACHING:
            return None
        sys.meta_path.remove(self)
        spec = importlib.machinery.PathFinder.find_spec(fullname, path)
        loader = spec.loader if spec is not None else None
        if spec is None or not isinstance(loader, importlib.abc.Loader):
            return spec
        exec_module = loader.exec_module

        def exec_and_patch(module: ModuleType) -> None:
            exec_module(module)
            _patch(module)

        loader.exec_module = exec_and_patch  # type: ignore[method-assign]
        return spec


def guard_concurrent_writers() -> None:
    """Make numba's on-disk cache safe for processes that fill one folder at once."""
    caching = sys.modules.get(_CACHING)
    if caching is not None:
        _patch(caching)
    elif not any(isinstance(f, _PatchOnImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _PatchOnImport())


COMPILER_MODULES = ("numba", "llvmlite")
REDELIVER_S = 0.02  # a signal that landed in the compiler comes back this much later [s]


def in_compiler(frame: FrameType | None) -> bool:
    """Whether ``frame`` or a caller of it runs numba's or llvmlite's Python code."""
    while frame is not None:
        name = frame.f_globals.get("__name__", "")
        if name.split(".", 1)[0] in COMPILER_MODULES:
            return True
        frame = frame.f_back
    return False


def raise_outside_compiler(
    signum: int, frame: FrameType | None, exception: Callable[[], BaseException]
) -> None:
    """Raise ``exception()`` from a signal handler, unless the signal landed in the compiler.

    An exception raised inside numba's compiler or cache loader, or in an LLVM object's
    destructor (seen: ``Exception ignored in: ObjectRef.__del__ … Terminated``: the SIGTERM
    was swallowed and the run went on), can leave LLVM objects half built or half disposed,
    or vanish. There the signal is delivered again ``REDELIVER_S`` later (``interrupt_main``
    calls the same handler in the main thread), until it lands outside.
    """
    if not in_compiler(frame):
        raise exception()
    timer = threading.Timer(REDELIVER_S, _thread.interrupt_main, args=(signum,))
    timer.daemon = True
    timer.start()
