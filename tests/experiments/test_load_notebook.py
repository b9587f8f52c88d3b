"""The tutorial notebook ``examples/quickstart.ipynb`` runs from top to bottom (nbclient).

A comparison on the toy floor, ``rfseek.load`` into pandas, a matplotlib figure: the test
executes every cell in a fresh kernel (this interpreter, no network) and checks what the
tutorial promises, so a change that breaks the tutorial fails the suite.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "quickstart.ipynb"


def _outputs(nb: nbformat.NotebookNode) -> list[dict[str, object]]:
    return [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]


def _kernel(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """A kernel spec of this very interpreter (never another Python found on the machine)."""
    folder = tmp_path / "jupyter" / "kernels" / "rfseek-test"
    folder.mkdir(parents=True)
    spec = {
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "rfseek test",
        "language": "python",
    }
    (folder / "kernel.json").write_text(json.dumps(spec))
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in sys.path if p))  # this rfseek
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's inline figures
    return "rfseek-test"


def test_load_notebook_quickstart_runs_and_draws_its_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")  # stored clean
    client = NotebookClient(
        nb, timeout=120, kernel_name=_kernel(tmp_path, monkeypatch),
        resources={"metadata": {"path": str(tmp_path)}},
    )  # fmt: skip
    client.execute()
    outputs = _outputs(nb)
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(str(o.get("text", "")) for o in outputs)
    # 4 navigators × 2 speeds × 8 episodes (load()'s columns: tests/experiments/test_load.py)
    assert "64 episodes, " in text and " columns" in text
    assert "episodes.parquet holds 64 rows" in text
    assert any("image/png" in o.get("data", {}) for o in outputs)  # type: ignore[operator]
