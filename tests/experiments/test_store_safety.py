"""The store knows what it stored: input digests, strict cell files, one writer, SIGTERM."""

from __future__ import annotations

import json
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rfseek.errors import ConfigError, OutputError
from rfseek.experiments import SweepConfig, SweepStore, build_cells, run_sweep
from rfseek.experiments.store import StoreLockedError, parse_cell_file
from rfseek.experiments.sweep import Terminated, sigterm_as_interrupt
from rfseek.world import builtin_map, export_text

from .conftest import tiny_config

CELL = "q-varying_v1.0_w0.5"


def _small(**changes: Any) -> SweepConfig:
    """Two cells of 3 episodes on the toy map: fast."""
    base: dict[str, Any] = {"episodes": 3, "speeds_mps": [1.0], "windows_s": [0.5, 1.0],
                               "navigators": [{"name": "q-varying"}]}  # fmt: skip
    base.update(changes)
    return tiny_config(**base)


def _tables(root: Path) -> dict[str, bytes]:
    files = [*sorted((root / "cells").glob("*.csv")), root / "summary.csv"]
    return {str(p.relative_to(root)): p.read_bytes() for p in files}


def test_store_records_the_digest_of_a_map_file_and_refuses_a_changed_one(
    tmp_path: Path,
) -> None:
    grid = tmp_path / "floor.txt"
    grid.write_text(export_text(builtin_map("toy")), encoding="utf-8")
    config = _small(map={"name": str(grid)})
    out = tmp_path / "s"
    run_sweep(config, out)
    inputs = json.loads((out / "manifest.json").read_text())["inputs"]
    assert [(i["role"], i["path"]) for i in inputs] == [("map", str(grid.resolve()))]
    assert len(inputs[0]["sha256"]) == 64
    run_sweep(config, out, resume=True)  # unchanged: resumes
    grid.write_text(grid.read_text().replace(";", "; edited\n;", 1), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        run_sweep(config, out, resume=True)
    assert f"map {grid.resolve()}" in str(info.value) and "changed" in str(info.value)


RANDOM_BYTES = np.random.default_rng(7).bytes(64)
DAMAGES: dict[str, tuple[Callable[[bytes], bytes], str]] = {
    "cut": (lambda b: b[: len(b) // 2 + 3], "cut mid-row"),
    "random-bytes": (lambda b: b[:40] + RANDOM_BYTES + b[40:], "not UTF-8"),
    "abc": (lambda b: b.replace(b"\n1,", b"\nabc,", 1), "'abc' is not an integer"),
    "maybe": (lambda b: b.replace(b",true,", b",maybe,", 1), "'maybe' is not true or false"),
}


@pytest.mark.parametrize("kind", sorted(DAMAGES))
def test_store_damaged_cell_is_named_not_counted_and_rerun(tmp_path: Path, kind: str) -> None:
    damage, named = DAMAGES[kind]
    config = _small()
    out = tmp_path / "s"
    run_sweep(config, out)
    before = _tables(out)
    path = out / "cells" / f"{CELL}.csv"
    path.write_bytes(damage(path.read_bytes()))
    assert path.read_bytes() != before[f"cells/{CELL}.csv"]
    with pytest.raises(ConfigError, match=str(path)):
        parse_cell_file(path, config.episodes)
    warned: list[str] = []
    with SweepStore.open(out, config, resume=True, on_warning=warned.append) as store:
        assert CELL not in store.completed()
    assert len(warned) == 1 and str(path) in warned[0] and named in warned[0]
    outcome = run_sweep(config, out, resume=True, on_warning=warned.append)
    assert outcome.ran == (CELL,)
    assert _tables(out) == before


def test_store_float_column_holding_abc_is_refused_naming_the_column(tmp_path: Path) -> None:
    config = _small()
    out = tmp_path / "s"
    run_sweep(config, out)
    path = out / "cells" / f"{CELL}.csv"
    lines = path.read_text().splitlines(keepends=True)
    fields = lines[1].split(",")
    fields[1] = "abc"  # time_s
    lines[1] = ",".join(fields)
    path.write_text("".join(lines))
    with pytest.raises(ConfigError, match=r"line 2, column time_s: 'abc' is not a number"):
        parse_cell_file(path, config.episodes)


def test_store_second_writer_is_refused_at_once_naming_folder_and_holder(tmp_path: Path) -> None:
    config = _small()
    out = tmp_path / "s"
    run_sweep(config, out)
    first = SweepStore.open(out, config, resume=True)
    try:
        with pytest.raises(StoreLockedError) as info:
            run_sweep(config, out, resume=True)
        msg = str(info.value)
        assert str(out) in msg and f"pid {os.getpid()}" in msg and "\n" not in msg
    finally:
        first.finish()
        first.close()
    runs = json.loads((out / "manifest.json").read_text())["runs"]
    assert len(runs) == 2 and all(r["ended_utc"] is not None for r in runs)
    run_sweep(config, out, resume=True)  # released: a later writer gets in


def test_store_refuses_a_non_empty_folder_that_is_not_a_sweep(tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "summary.csv").write_text("my own table\n")
    with pytest.raises(OutputError, match="not an rfseek sweep"):
        run_sweep(_small(), out)
    assert (out / "summary.csv").read_text() == "my own table\n"
    assert sorted(os.listdir(out)) == ["summary.csv"]


def test_sweep_sigterm_raises_terminated_and_restores_the_handler() -> None:
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Terminated) as info, sigterm_as_interrupt():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler interrupts the sleep
    assert isinstance(info.value, KeyboardInterrupt) and info.value.exit_code == 143
    assert signal.getsignal(signal.SIGTERM) == before


class _SignalsItself:
    """A monitor that sends its own process ``signals`` at the first episode, then goes on."""

    def __init__(self, *signals: int) -> None:
        self.signals = list(signals)
        self.reported: list[int] = []

    def start(self, total_episodes: int, done_episodes: int) -> None:
        pass

    def cell(self, cell_id: str) -> None:
        pass

    def advance(self, episodes: int) -> None:
        while self.signals:
            os.kill(os.getpid(), self.signals.pop(0))
        self.reported.append(episodes)  # an interrupt raised at once never gets here


@pytest.mark.parametrize(
    ("signum", "raised"), [(signal.SIGTERM, Terminated), (signal.SIGINT, KeyboardInterrupt)]
)
def test_sweep_signal_is_raised_after_the_episode_not_inside_it(
    tmp_path: Path, signum: int, raised: type[KeyboardInterrupt]
) -> None:
    handlers = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    monitor = _SignalsItself(signum)
    with pytest.raises(raised) as info:
        run_sweep(_small(), tmp_path / "o", workers=1, monitor=monitor)
    assert type(info.value) is raised
    assert monitor.reported == [1]  # the code the signal landed in ran to its end
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == handlers
    assert not list((tmp_path / "o" / "cells").glob("*.csv"))
    assert json.loads((tmp_path / "o" / "manifest.json").read_text())["runs"][-1]["interrupted"]


def test_sweep_second_signal_stops_at_once(tmp_path: Path) -> None:
    monitor = _SignalsItself(signal.SIGINT, signal.SIGTERM)
    with pytest.raises(Terminated):
        run_sweep(_small(), tmp_path / "o", workers=1, monitor=monitor)
    assert monitor.reported == []


def test_sweep_interrupt_keeps_cells_and_ends_the_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import rfseek.experiments.sweep as sweep_mod

    config = _small()
    out = tmp_path / "s"
    real = sweep_mod.run_cell
    calls = {"n": 0}

    def second_cell_terminated(*args: object, **kwargs: object) -> object:
        calls["n"] += 1
        if calls["n"] == 2:
            raise Terminated()
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(sweep_mod, "run_cell", second_cell_terminated)
    with pytest.raises(Terminated):
        run_sweep(config, out)
    assert len(list((out / "cells").glob("*.csv"))) == 1
    runs = json.loads((out / "manifest.json").read_text())["runs"]
    assert runs[-1]["ended_utc"] is not None and runs[-1]["interrupted"] is True
    monkeypatch.setattr(sweep_mod, "run_cell", real)
    outcome = run_sweep(config, out, resume=True)  # the lock was released
    assert len(outcome.ran) == 1 and len(outcome.skipped) == 1
    assert len(build_cells(config)) == 2
