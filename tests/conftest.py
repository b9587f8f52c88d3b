"""Suite-wide collection order: the clean-venv install tests first.

Each of them builds a virtual environment from the wheel and runs rfseek there (one to three
minutes apiece, most of it one core); collected last, as their file names put them, they ran
as a serial tail after every other test had finished. First in the order, pytest-xdist hands
them out at the start, so they run beside the rest of the suite.
"""

from __future__ import annotations

import pytest

_FIRST = ("test_extras_install.py", "test_core_install.py")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Move the install tests to the front, keeping every other test's relative order."""
    items.sort(key=lambda item: item.path.name not in _FIRST)
