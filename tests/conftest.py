"""Suite-wide: the clean-venv install tests first, and the venv they share.

The install tests (``test_core_install.py``, ``test_extras_install.py``) run rfseek from a
virtual environment built from the wheel (minutes, most of it one core); collected last, as
their file names put them, they ran as a serial tail after every other test had finished.
First in the order, pytest-xdist hands them out at the start, so they run beside the rest of
the suite. They share one venv (``tests/_install_venv.py``), so they are one xdist group:
one worker builds it, once.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import ExitStack
from pathlib import Path

import pytest

from ._install_venv import InstallVenv, StagedVenv, ok, run

_FIRST = ("test_extras_install.py", "test_core_install.py")
ROOT = Path(__file__).resolve().parents[1]


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Move the install tests to the front, keeping every other test's relative order."""
    items.sort(key=lambda item: item.path.name not in _FIRST)


@pytest.fixture(scope="session")
def rfseek_wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel ``pip install ROOT`` would build, built once (what a user gets from PyPI)."""
    where = tmp_path_factory.mktemp("wheel")
    ok(run(sys.executable, "-m", "pip", "wheel", "--quiet", "--disable-pip-version-check",
           "--no-deps", "-w", where, ROOT, cwd=where))  # fmt: skip
    (wheel,) = where.glob("rfseek-*.whl")
    return wheel


@pytest.fixture(scope="session")
def staged_venv(
    tmp_path_factory: pytest.TempPathFactory, rfseek_wheel: Path
) -> Iterator[StagedVenv]:
    """One venv with the core wheel, lent to each install test with its extras added."""
    yield StagedVenv(tmp_path_factory.mktemp("install-venv") / "venv", rfseek_wheel)


@pytest.fixture
def install_venv(staged_venv: StagedVenv) -> Iterator[InstallVenv]:
    """``install_venv(*installs)``: the shared venv with ``installs`` added, for this test."""
    with ExitStack() as lent:
        yield lambda *installs: lent.enter_context(staged_venv.only(*installs))
