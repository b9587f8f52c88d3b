"""``rfseek sweep`` on a store: SIGTERM like Ctrl-C, the lock, damaged cells, changed inputs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from typer.testing import CliRunner

from rfseek.cli._app import app
from rfseek.errors import ConfigError
from rfseek.experiments import SweepStore, load_config
from rfseek.experiments.store import StoreLockedError
from rfseek.world import builtin_map, export_text

runner = CliRunner()


def _config(tmp_path: Path, **changes: Any) -> Path:
    data: dict[str, Any] = {
        "name": "tiny", "episodes": 2, "seed": 11, "speeds_mps": [1.0], "windows_s": [0.5, 1.0],
        "map": {"name": "toy"}, "episode": {"t_max_s": 200.0},
        "navigators": [{"name": "q-varying"}],
    }  # fmt: skip
    data.update(changes)
    path = tmp_path / "tiny.toml"
    path.write_text(tomli_w.dumps(data))
    return path


def test_store_cli_second_writer_is_refused_naming_the_holder(tmp_path: Path) -> None:
    cfg = _config(tmp_path)
    out = tmp_path / "o"
    assert runner.invoke(app, ["sweep", str(cfg), "--out", str(out)]).exit_code == 0
    with SweepStore.open(out, load_config(cfg), resume=True):
        result = runner.invoke(app, ["sweep", str(cfg), "--out", str(out), "--resume"])
    assert isinstance(result.exception, StoreLockedError), result.output
    msg = str(result.exception)
    assert str(out) in msg and f"pid {os.getpid()}" in msg and "\n" not in msg


def test_store_cli_warns_about_a_damaged_cell_and_runs_it_again(tmp_path: Path) -> None:
    cfg = _config(tmp_path)
    out = tmp_path / "o"
    assert runner.invoke(app, ["sweep", str(cfg), "--out", str(out)]).exit_code == 0
    cell = out / "cells" / "q-varying_v1.0_w0.5.csv"
    good = cell.read_bytes()
    cell.write_bytes(good.replace(b",true,", b",maybe,", 1))
    result = runner.invoke(app, ["sweep", str(cfg), "--out", str(out), "--resume"])
    assert result.exit_code == 0, result.output
    assert "warning: damaged cell file" in result.output and "maybe" in result.output
    assert "1 cells run, 1 already stored" in result.output
    assert cell.read_bytes() == good


def test_store_cli_resume_refuses_an_edited_map_file(tmp_path: Path) -> None:
    grid = tmp_path / "floor.txt"
    grid.write_text(export_text(builtin_map("toy")))
    cfg = _config(tmp_path, map={"name": str(grid)})
    out = tmp_path / "o"
    assert runner.invoke(app, ["sweep", str(cfg), "--out", str(out)]).exit_code == 0
    (out / "cells" / "q-varying_v1.0_w1.0.csv").unlink()  # as if killed before this cell
    grid.write_text("; edited by a colleague\n" + grid.read_text())  # same plan, new bytes
    result = runner.invoke(app, ["sweep", str(cfg), "--out", str(out), "--resume"])
    assert isinstance(result.exception, ConfigError), result.output
    assert f"map {grid.resolve()}" in str(result.exception)
    assert "changed" in str(result.exception)
    assert not (out / "cells" / "q-varying_v1.0_w1.0.csv").exists()


DRIVER = (
    "import sys; from rfseek.cli import main; "
    "sys.argv = ['rfseek', 'sweep', sys.argv[1], '--out', sys.argv[2], '--workers', '1']; main()"
)


@pytest.mark.slow
def test_store_cli_sigterm_keeps_cells_prints_the_resume_and_exits_143(tmp_path: Path) -> None:
    cfg = _config(
        tmp_path, name="slow", episodes=200, speeds_mps=[1.0, 2.0], windows_s=[0.5, 1.0],
        channel={"p_tx_dbm": -100.0}, episode={"t_max_s": 400.0},
        navigators=[{"name": "q-varying"}, {"name": "q-fixed", "label": "qf", "alpha": 1.0}],
    )  # fmt: skip
    out = tmp_path / "o"
    proc = subprocess.Popen(
        [sys.executable, "-c", DRIVER, str(cfg), str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        # 300 s: a cold numba cache on a busy machine took over 120 s to the first cell
        deadline = time.monotonic() + 300.0
        while not (out / "cells").is_dir() or not list((out / "cells").glob("*.csv")):
            assert proc.poll() is None and time.monotonic() < deadline, "no cell stored"
            time.sleep(0.01)
        proc.send_signal(signal.SIGTERM)
        output, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    kept = len(list((out / "cells").glob("*.csv")))
    if kept == 8:  # pragma: no cover - the sweep finished before the signal landed
        pytest.skip("the sweep finished before SIGTERM arrived")
    assert proc.returncode == 143, output
    assert f"terminated: {kept} finished cells kept" in output and "--resume" in output
    assert "Traceback" not in output
    assert not (out / ".rfseek.lock.holder").exists()
