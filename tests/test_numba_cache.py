"""The numba cache folder follows the package source, so edits never load stale kernels."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from rfseek import _numba_cache


def test_source_digest_changes_with_any_source_file(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    before = _numba_cache.source_digest(tmp_path)
    assert _numba_cache.source_digest(tmp_path) == before
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    assert _numba_cache.source_digest(tmp_path) != before


def test_configure_respects_an_explicit_cache_dir(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    _numba_cache.configure()
    import os

    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "mine")


def test_configure_picks_a_digest_folder(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)  # restored after
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    _numba_cache.configure()
    import os

    folder = Path(os.environ["NUMBA_CACHE_DIR"])
    assert folder.parent == tmp_path / "rfseek" / "numba" and folder.is_dir()
    assert folder.name == _numba_cache.source_digest(Path(_numba_cache.__file__).parent)


def _cache_file(folder: Path) -> Any:
    """numba's index and data files of one kernel, as one process sees them."""
    from numba.core import caching

    return caching.IndexDataCacheFile(str(folder), "kernel.step-1.py311", source_stamp=(1.0, 10))


def test_numba_cache_is_guarded_once_rfseek_is_imported() -> None:
    from numba.core import caching

    assert caching.IndexDataCacheFile.save is _numba_cache._save


def test_numba_cache_two_writers_never_leave_one_signature_naming_the_others_code(
    tmp_path: Path,
) -> None:
    # Two processes compile different signatures of one kernel into a cold folder: B read the
    # index before A wrote it, and A's data file lands last (numba's own save gave both the
    # same file name ….1.nbc, so B's entry named A's machine code).
    a, b = _cache_file(tmp_path), _cache_file(tmp_path)
    stale = b._load_index()
    late: list[tuple[str, object]] = []
    a._save_data = lambda name, data: late.append((name, data))
    a.save("signature A", "code A")
    b._load_index = lambda: dict(stale)
    b.save("signature B", "code B")
    for name, data in late:
        type(a)._save_data(a, name, data)
    reader = _cache_file(tmp_path)
    assert reader.load("signature B") == "code B"
    assert reader.load("signature A") in (None, "code A")  # a lost entry: compiled again
    again = _cache_file(tmp_path)
    again.save("signature A", "code A")
    assert (again.load("signature A"), again.load("signature B")) == ("code A", "code B")


INSIDE_THE_COMPILER = """
def inside():
    os.kill(os.getpid(), signal.SIGTERM)
    deadline = time.monotonic() + 0.3
    while time.monotonic() < deadline:  # the signal is due here, many times over
        pass
    return "finished"
"""


def test_a_signal_landing_in_the_compiler_is_raised_once_outside_it() -> None:
    import os
    import signal
    import time

    from rfseek.errors import Terminated

    where: list[str] = []

    def handler(signum: int, frame: Any) -> None:
        where.append(frame.f_globals["__name__"])
        _numba_cache.raise_outside_compiler(signum, frame, Terminated)

    compiler: dict[str, Any] = {"__name__": "numba.core.pretend", "os": os, "time": time}
    compiler["signal"] = signal
    exec(INSIDE_THE_COMPILER, compiler)
    done: list[str] = []
    previous = signal.signal(signal.SIGTERM, handler)
    try:
        with pytest.raises(Terminated):
            done.append(compiler["inside"]())
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline:  # the signal comes back here, outside
                pass
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert done == ["finished"]  # the compiler's work was not cut
    assert where[0] == "numba.core.pretend" and where[-1] == __name__
