"""The numba cache folder follows the package source, so edits never load stale kernels."""

from __future__ import annotations

from pathlib import Path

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
