"""The result store: layout, atomic cells, no silent overwrite, resume only with the same config."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from rfseek.engine import RESULT_COLUMNS
from rfseek.errors import ConfigError
from rfseek.experiments import SweepStore, build_cells, loads_config, read_summary, run_sweep
from rfseek.experiments.store import SUMMARY_COLUMNS, atomic_write_text

from .conftest import tiny_config


def _tables(root: Path) -> dict[str, bytes]:
    files = [*sorted((root / "cells").glob("*.csv")), root / "summary.csv", root / "config.toml"]
    return {str(p.relative_to(root)): p.read_bytes() for p in files}


def test_store_layout_manifest_and_tables(tmp_path: Path) -> None:
    config = tiny_config()
    out = tmp_path / "sweep"
    outcome = run_sweep(config, out, workers=2)
    assert len(outcome.ran) == config.n_cells == 8 and not outcome.skipped
    assert loads_config((out / "config.toml").read_bytes()) == config
    manifest = json.loads((out / "manifest.json").read_text())
    for key in ("rfseek", "git_commit", "root_seed", "python", "numpy", "numba", "machine"):
        assert key in manifest
    assert manifest["root_seed"] == 11 and manifest["finished_utc"] is not None
    assert manifest["started_utc"] <= manifest["finished_utc"]
    cells = sorted(p.stem for p in (out / "cells").glob("*.csv"))
    assert "q-varying_v1.0_w0.5" in cells and len(cells) == 8
    with (out / "cells" / "q-varying_v2.0_w1.0.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == RESULT_COLUMNS and [int(r["episode"]) for r in rows] == list(range(6))
    with (out / "summary.csv").open() as fh:
        summary = list(csv.DictReader(fh))
    assert tuple(summary[0]) == SUMMARY_COLUMNS
    assert [r["cell_id"] for r in summary] == [s.cell_id for s in outcome.summaries]
    first = read_summary(out)[0]
    assert first.navigator == "q-varying" and first.speed_mps == 1.0 and first.window_s == 0.5
    assert first.summary.n == 6 and 0.0 <= first.summary.success_rate <= 1.0
    assert not list(out.rglob("*.tmp"))


def test_store_refuses_a_folder_with_results_unless_resumed(tmp_path: Path) -> None:
    config = tiny_config(episodes=2)
    out = tmp_path / "s"
    run_sweep(config, out)
    before = _tables(out)
    with pytest.raises(ConfigError, match="--resume"):
        run_sweep(config, out)
    assert _tables(out) == before
    again = run_sweep(config, out, resume=True)
    assert again.ran == () and len(again.skipped) == 8
    assert _tables(out) == before
    (tmp_path / "empty").mkdir()
    run_sweep(config, tmp_path / "empty")  # an empty folder is fine


def test_store_resume_refuses_a_different_config_and_says_what_differs(tmp_path: Path) -> None:
    out = tmp_path / "s"
    run_sweep(tiny_config(episodes=2), out)
    other = tiny_config(episodes=3, episode={"t_max_s": 200.0})
    with pytest.raises(ConfigError) as info:
        run_sweep(other, out, resume=True)
    msg = str(info.value)
    assert "episodes: 2 → 3" in msg and "episode.t_max_s: 300.0 → 200.0" in msg
    assert "new --out folder" in msg and "config.toml" in msg
    assert len(list((out / "cells").glob("*.csv"))) == 8


def test_store_resume_reruns_only_missing_cells_byte_for_byte(tmp_path: Path) -> None:
    config = tiny_config()
    out = tmp_path / "s"
    run_sweep(config, out)
    before = _tables(out)
    (out / "cells" / "q-fixed-alpha1_v2.0_w0.5.csv").unlink()
    (out / "cells" / ".junk.csv.abc.tmp").write_text("half a table")
    outcome = run_sweep(config, out, resume=True, workers=1)
    assert outcome.ran == ("q-fixed-alpha1_v2.0_w0.5",)
    assert _tables(out) == before
    assert not list(out.rglob("*.tmp"))


def test_store_truncated_cell_is_named_not_counted_and_rerun(tmp_path: Path) -> None:
    config = tiny_config(episodes=3)
    out = tmp_path / "s"
    run_sweep(config, out)
    before = _tables(out)
    path = out / "cells" / "q-varying_v1.0_w0.5.csv"
    path.write_text("\n".join(path.read_text().splitlines()[:-1]) + "\n")
    warned: list[str] = []
    with SweepStore.open(out, config, resume=True, on_warning=warned.append) as store:
        assert "q-varying_v1.0_w0.5" not in store.completed()
        cell = next(c for c in build_cells(config) if c.cell_id == "q-varying_v1.0_w0.5")
        with pytest.raises(ConfigError, match="--resume"):
            store.read_cell(cell)
    assert len(warned) == 1 and str(path) in warned[0] and "holds 2 episodes" in warned[0]
    outcome = run_sweep(config, out, resume=True, on_warning=warned.append)
    assert outcome.ran == ("q-varying_v1.0_w0.5",)
    assert _tables(out) == before


def test_store_atomic_write_leaves_old_file_when_interrupted(tmp_path: Path) -> None:
    path = tmp_path / "f.txt"
    atomic_write_text(path, "old")

    with pytest.raises(TypeError):
        atomic_write_text(path, 42)  # type: ignore[arg-type]
    assert path.read_text() == "old" and not list(tmp_path.glob("*.tmp"))


def test_store_radius_rule_appends_the_state1_columns_and_reruns_older_cells(
    tmp_path: Path,
) -> None:
    from rfseek.engine import STATE1_COLUMN, STATE1_FIELDS
    from rfseek.experiments.store import RADIUS_SUMMARY_COLUMNS

    config = tiny_config(episodes=4, episode={"t_max_s": 300.0, "success": "radius"})
    out = tmp_path / "r"
    run_sweep(config, out)
    path = out / "cells" / "q-varying_v1.0_w0.5.csv"
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == (*RESULT_COLUMNS, STATE1_COLUMN)
    with (out / "summary.csv").open() as fh:
        header = next(csv.reader(fh))
    assert tuple(header) == RADIUS_SUMMARY_COLUMNS and tuple(header[-2:]) == STATE1_FIELDS
    got = read_summary(out)
    assert all(0.0 <= r.summary.state1_rate <= 1.0 for r in got)
    before = _tables(out)
    # A cell written before the s = 1 time was recorded: named, not counted, run again.
    text = path.read_text().splitlines()
    path.write_text("\n".join(line.rsplit(",", 1)[0] for line in text) + "\n")
    warned: list[str] = []
    with SweepStore.open(out, config, resume=True, on_warning=warned.append) as store:
        assert "q-varying_v1.0_w0.5" not in store.completed()
    assert len(warned) == 1 and "s = 1 time" in warned[0] and "run again on resume" in warned[0]
    assert run_sweep(config, out, resume=True, on_warning=warned.append).ran == (
        "q-varying_v1.0_w0.5",
    )
    assert _tables(out) == before


def test_store_state_rule_summary_has_no_state1_columns(tmp_path: Path) -> None:
    out = tmp_path / "s"
    run_sweep(tiny_config(episodes=2), out)
    with (out / "summary.csv").open() as fh:
        assert tuple(next(csv.reader(fh))) == SUMMARY_COLUMNS
    assert "state1_rate" not in SUMMARY_COLUMNS
    assert all(r.summary.state1_rate != r.summary.state1_rate for r in read_summary(out))  # NaN
