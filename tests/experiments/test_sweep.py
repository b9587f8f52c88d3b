"""Sweeps: reproducible cell by cell, whatever the workers, backend, cell set or interruptions."""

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

import rfseek.experiments
from rfseek.cli._app import app
from rfseek.errors import ConfigError
from rfseek.experiments import run_sweep

from .conftest import tiny_config, tiny_dict

runner = CliRunner()


def _tables(root: Path) -> dict[str, bytes]:
    files = [*sorted((root / "cells").glob("*.csv")), root / "summary.csv", root / "config.toml"]
    return {str(p.relative_to(root)): p.read_bytes() for p in files}


def test_sweep_rows_ignore_worker_count_and_the_other_cells(tmp_path: Path) -> None:
    config = tiny_config()
    run_sweep(config, tmp_path / "one", workers=1)
    run_sweep(config, tmp_path / "two", workers=2)
    assert _tables(tmp_path / "one") == _tables(tmp_path / "two")
    part = tiny_config(speeds_mps=[2.0], navigators=[{"name": "q-varying"}])
    run_sweep(part, tmp_path / "part")
    for path in (tmp_path / "part" / "cells").glob("*.csv"):
        assert path.read_bytes() == (tmp_path / "one" / "cells" / path.name).read_bytes()


class _StopAtCell:
    """A monitor that presses Ctrl-C when the ``k``-th cell starts."""

    def __init__(self, k: int) -> None:
        self.k, self.started = k, 0

    def start(self, total_episodes: int, done_episodes: int) -> None:
        self.total = total_episodes

    def cell(self, cell_id: str) -> None:
        self.started += 1
        if self.started == self.k:
            raise KeyboardInterrupt

    def advance(self, episodes: int) -> None:
        pass


def test_sweep_ctrl_c_keeps_finished_cells_and_resumes_to_the_same_tables(tmp_path: Path) -> None:
    config = tiny_config()
    run_sweep(config, tmp_path / "ref")
    out = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(config, out, monitor=_StopAtCell(4))
    assert len(list((out / "cells").glob("*.csv"))) == 3
    assert (out / "summary.csv").read_text().count("\n") == 1 + 3
    outcome = run_sweep(config, out, resume=True)
    assert len(outcome.ran) == 5 and len(outcome.skipped) == 3
    assert _tables(out) == _tables(tmp_path / "ref")


def test_sweep_command_reports_ctrl_c_with_the_resume_command(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupted(*args: Any, **kwargs: Any) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(rfseek.experiments, "run_sweep", interrupted)
    cfg = tmp_path / "c.toml"
    cfg.write_text(tomli_w.dumps(tiny_dict()))
    result = runner.invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "o")])
    assert result.exit_code == 130
    assert "interrupted" in result.output and "--resume" in result.output


def test_sweep_command_runs_a_config_file(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text(tomli_w.dumps(tiny_dict(episodes=2)))
    out = tmp_path / "o"
    result = runner.invoke(app, ["sweep", str(cfg), "--out", str(out), "--workers", "2"])
    assert result.exit_code == 0, result.output
    assert "8 cells run" in result.output and (out / "summary.csv").is_file()
    again = runner.invoke(app, ["sweep", str(cfg), "--out", str(out)])
    assert isinstance(again.exception, ConfigError) and "--resume" in str(again.exception)
    bad = runner.invoke(app, ["sweep", "papr", "--out", str(tmp_path / "x")])
    assert isinstance(bad.exception, ConfigError) and "paper" in str(bad.exception)
    assert not (tmp_path / "x").exists()


def _slow_dict(episodes: int) -> dict[str, Any]:
    """Cells that never succeed (P_tx = −100 dBm): each episode flies the full T_max."""
    return tiny_dict(
        name="slow",
        episodes=episodes,
        speeds_mps=[1.0, 2.0],
        windows_s=[0.5, 1.0],
        channel={"p_tx_dbm": -100.0},
        episode={"t_max_s": 400.0},
    )


DRIVER = (
    "import sys; from rfseek.cli import main; "
    "sys.argv = ['rfseek', 'sweep', sys.argv[1], '--out', sys.argv[2], '--workers', '1']; main()"
)


def _kill_mid_run(cfg: Path, out: Path, n_cells: int) -> bool:
    """Start a sweep, SIGKILL it once 1 ≤ cells < all are stored; False if it finished first."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-c", DRIVER, str(cfg), str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline:
            done = len(list((out / "cells").glob("*.csv"))) if (out / "cells").is_dir() else 0
            if 1 <= done < n_cells:
                os.kill(proc.pid, signal.SIGKILL)
                proc.wait()
                return True
            if proc.poll() is not None:
                return False
            time.sleep(0.005)
        raise AssertionError("the sweep neither stored a cell nor finished in 120 s")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.slow
def test_sweep_killed_mid_run_resumes_to_identical_tables(tmp_path: Path) -> None:
    episodes = 60
    for attempt in range(4):
        cfg = tmp_path / f"slow{attempt}.toml"
        cfg.write_text(tomli_w.dumps(_slow_dict(episodes)))
        out = tmp_path / f"killed{attempt}"
        if _kill_mid_run(cfg, out, n_cells=8):
            break
        episodes *= 4  # the machine was faster than the kill: make the cells longer
    else:
        pytest.fail("could not interrupt the sweep mid-run")
    kept = sorted(p.name for p in (out / "cells").glob("*.csv"))
    assert 1 <= len(kept) < 8
    result = runner.invoke(app, ["sweep", str(cfg), "--out", str(out), "--resume"])
    assert result.exit_code == 0, result.output
    assert f"{8 - len(kept)} cells run, {len(kept)} already stored" in result.output
    config = rfseek.experiments.load_config(cfg)
    run_sweep(config, tmp_path / "whole")
    assert _tables(out) == _tables(tmp_path / "whole")  # nothing lost, nothing doubled
    assert not list(out.rglob("*.tmp"))


@pytest.mark.slow
def test_sweep_dask_backend_matches_local_cell_for_cell(tmp_path: Path) -> None:
    distributed = pytest.importorskip("dask.distributed")
    config = tiny_config(episodes=4)
    run_sweep(config, tmp_path / "local")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
    ):
        outcome = run_sweep(
            config, tmp_path / "dask", backend="dask", address=cluster.scheduler_address
        )
    assert sorted(outcome.ran) == sorted(s.cell_id for s in outcome.summaries)
    assert _tables(tmp_path / "dask") == _tables(tmp_path / "local")


def test_sweep_dask_backend_explains_a_missing_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(ConfigError, match=r"pip install rfseek\[dask\]"):
        run_sweep(tiny_config(), tmp_path / "o", backend="dask")
    assert not (tmp_path / "o").exists()
    with pytest.raises(ConfigError, match="--backend dask"):
        run_sweep(tiny_config(), tmp_path / "o", address="tcp://127.0.0.1:1")


@pytest.mark.slow
def test_sweep_command_stops_on_sigint_and_prints_how_to_resume(tmp_path: Path) -> None:
    cfg = tmp_path / "slow.toml"
    cfg.write_text(tomli_w.dumps(_slow_dict(200)))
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
        proc.send_signal(signal.SIGINT)
        output, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    kept = len(list((out / "cells").glob("*.csv")))
    if kept == 8:  # pragma: no cover - the sweep finished before the signal landed
        pytest.skip("the sweep finished before SIGINT arrived")
    assert proc.returncode == 130, output
    assert f"interrupted: {kept} finished cells kept" in output and "--resume" in output
    outcome = run_sweep(rfseek.experiments.load_config(cfg), out, resume=True)
    assert len(outcome.skipped) == kept and len(outcome.summaries) == 8
