"""``rfseek.load`` / ``load_summary``: stored results as tidy DataFrames, strictly read-only."""

from __future__ import annotations

import math
import os
import shutil
import stat
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

import rfseek
from rfseek.engine import RESULT_COLUMNS, STATE1_COLUMN
from rfseek.errors import ConfigError
from rfseek.experiments import run_sweep
from rfseek.experiments.compare import CompareConfig, run_compare
from rfseek.experiments.load import LoadWarning, MissingExtraError, run_sidecar
from rfseek.experiments.robustness import StudyConfig, run_study
from rfseek.experiments.store import HOLDER_FILE, LOCK_FILE, parse_cell_file, read_summary

from .conftest import tiny_config

EPISODES = 4
NAVIGATORS = [
    {"name": "q-varying"},
    {"name": "q-fixed", "label": "q-fixed-alpha1", "alpha": 1.0},
    {"name": "texplore", "params": {"n_trees": 3}},
]


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One of each: a sweep (3 navigators × 2 speeds × 1 window), a comparison, a study, a run."""
    root = tmp_path_factory.mktemp("results")
    cfg = tiny_config(
        episodes=EPISODES, speeds_mps=[1.0, 2.0], windows_s=[1.0], navigators=NAVIGATORS,
        episode={"t_max_s": 120.0},
    )  # fmt: skip
    run_sweep(cfg, root / "sweep", workers=1)
    cmp = CompareConfig(
        maps=("toy",), navigators=("bayes", "gradient"), speeds_mps=(2.0,), windows_s=(1.0,),
        episodes=3, t_max_s=100.0,
    )  # fmt: skip
    run_compare(cmp, root / "cmp", workers=1)
    study = StudyConfig(
        sources=("mid-aisle",), walls=("none", "heavy"), sigmas_db=(0.0,), episodes=2,
        t_max_s=40.0,
    )  # fmt: skip
    run_study(study, ["gradient"], root / "study", workers=1)
    from rfseek.cli import main

    run = root / "run.csv"
    with pytest.raises(SystemExit) as done:
        main(["run", "--map", "toy", "--episodes", "5", "--t-max-s", "100", "--alpha", "0.4",
              "--success", "radius", "--out", str(run)])  # fmt: skip
    assert done.value.code == 0
    return {"sweep": root / "sweep", "cmp": root / "cmp", "study": root / "study", "run": run}


def _snapshot(root: Path) -> dict[str, tuple[bytes, int, int]]:
    """Every file and folder under ``root`` (itself included): bytes, mtime and mode."""
    top = root if root.is_dir() else root.parent
    out: dict[str, tuple[bytes, int, int]] = {}
    for p in [top, *sorted(top.rglob("*"))]:
        st = p.lstat()
        data = p.read_bytes() if p.is_file() else b""
        out[str(p.relative_to(top))] = (data, st.st_mtime_ns, st.st_mode)
    return out


def test_load_sweep_has_every_episode_with_its_cell_parameters(results: dict[str, Path]) -> None:
    frame = rfseek.load(results["sweep"])
    assert len(frame) == 3 * 2 * EPISODES
    assert list(frame.columns[:8]) == [
        "cell_id", "navigator", "agent", "map", "speed_mps", "window_s", "step_m", "seed",
    ]  # fmt: skip
    assert list(frame.columns[-10:]) == [*RESULT_COLUMNS, "censored"]
    assert set(frame["navigator"]) == {"q-varying", "q-fixed-alpha1", "texplore"}
    assert set(frame["agent"]) == {"q-varying", "q-fixed", "texplore"}
    assert set(frame["speed_mps"]) == {1.0, 2.0} and set(frame["map"]) == {"toy"}
    assert (frame["seed"] == 11).all() and (frame["t_max_s"] == 120.0).all()
    assert (frame["pathloss"] == "3gpp-36.814").all() and (frame["n_sinusoids"] == 32).all()
    assert (frame["success_rule"] == "state").all() and (frame["obstacle_rule"] == "redraw").all()
    fixed = frame[frame["navigator"] == "q-fixed-alpha1"]
    assert (fixed["nav_alpha"] == 1.0).all()
    assert frame.loc[frame["navigator"] == "q-varying", "nav_alpha"].isna().all()
    assert (frame.loc[frame["navigator"] == "texplore", "nav_n_trees"] == 3).all()
    # Each cell's rows are its stored file's, in order.
    cells = results["sweep"] / "cells"
    for cid, group in frame.groupby("cell_id", sort=False):
        stored = parse_cell_file(cells / f"{cid}.csv", EPISODES)
        for column in RESULT_COLUMNS:
            got, want = group[column].tolist(), [r[column] for r in stored]
            assert got == want or np.allclose(got, want, equal_nan=True, rtol=0, atol=0), column


def test_load_dtypes_and_censoring_are_explicit(results: dict[str, Path]) -> None:
    frame = rfseek.load(results["sweep"])
    assert frame["success"].dtype == bool and frame["censored"].dtype == bool
    assert frame["los_fading"].dtype == bool
    for column in ("episode", "epochs", "redraws", "seed", "n_sinusoids"):
        assert frame[column].dtype == np.int64, column
    for column in ("time_s", "metres_flown", "time_ratio", "oracle_time_s", "speed_mps",
                   "ref_loss_db", "shadowing_db"):  # fmt: skip
        assert frame[column].dtype == np.float64, column
    assert (frame["censored"] == ~frame["success"]).all()
    assert frame["censored"].any() and frame["success"].any()  # both kinds are in the data
    assert frame.loc[frame["censored"], "time_ratio"].isna().all()
    assert frame.loc[frame["success"], "time_ratio"].notna().all()
    assert frame["ref_loss_db"].isna().all()  # unset optional numbers are NaN


def test_load_summary_equals_the_stores_summary_csv(results: dict[str, Path]) -> None:
    summary = rfseek.load_summary(results["sweep"])
    stored = read_summary(results["sweep"])
    assert list(summary["cell_id"]) == [c.cell_id for c in stored]
    for row, cell in zip(summary.itertuples(index=False), stored, strict=True):
        for name, value in cell.summary.as_dict().items():
            got = getattr(row, name)
            assert got == value or (math.isnan(got) and math.isnan(value)), name
        assert row.censored_median_ratio == cell.summary.median_time_s / cell.summary.oracle_time_s
    assert summary["n"].dtype == np.int64 and (summary["n"] == EPISODES).all()


def test_load_compare_has_one_frame_for_every_map_store(results: dict[str, Path]) -> None:
    frame = rfseek.load(results["cmp"])
    assert len(frame) == 2 * 3
    assert set(frame["agent"]) == {"bayes", "gradient"} and set(frame["map"]) == {"toy"}
    assert (frame["t_max_s"] == 100.0).all()
    summary = rfseek.load_summary(results["cmp"])
    table = pd.read_csv(results["cmp"] / "compare.csv")
    assert list(summary["agent"]) == list(table["agent"])
    assert np.array_equal(summary["censored_median_ratio"], table["censored_median_ratio"])


def test_load_study_names_each_source_and_wall_loss(results: dict[str, Path]) -> None:
    frame = rfseek.load(results["study"])
    assert len(frame) == 2 * 2
    assert list(frame.columns[:2]) == ["source", "wall"]
    assert set(frame["source"]) == {"mid-aisle"} and set(frame["wall"]) == {"none", "heavy"}
    assert set(frame["pathloss"]) == {"cost231-multiwall"}
    heavy = frame[frame["wall"] == "heavy"]
    assert (heavy["wall_loss_heavy_db"] == 6.9).all() and (heavy["source_x_m"] == 60.25).all()
    assert (frame["success_rule"] == "radius").all()
    assert frame[STATE1_COLUMN].dtype == np.float64
    assert len(rfseek.load_summary(results["study"])) == 2


def test_load_run_output_takes_its_parameters_from_the_sidecar(results: dict[str, Path]) -> None:
    frame = rfseek.load(results["run"])
    assert len(frame) == 5 and list(frame["episode"]) == [0, 1, 2, 3, 4]
    assert (frame["navigator"] == "q-varying").all() and (frame["nav_alpha"] == 0.4).all()
    assert (frame["map"] == "toy").all() and (frame["success_rule"] == "radius").all()
    assert frame["cell_id"].iloc[0] == "q-varying_v1.0_w1.0"
    assert frame["success"].dtype == bool and STATE1_COLUMN in frame.columns
    summary = rfseek.load_summary(results["run"])
    assert len(summary) == 1 and summary["n"].iloc[0] == 5


def test_load_reads_a_run_csv_of_the_old_spelling_without_sidecar(tmp_path: Path) -> None:
    old = tmp_path / "old.csv"
    old.write_bytes(
        b"episode,time_s,success,epochs,metres_flown,redraws,final_distance_m,oracle_time_s,"
        b"time_ratio\r\n0,12.0,True,12,12.0,0,3.0,10.0,1.2\r\n1,30.0,False,30,30.0,2,9.0,10.0,"
        b"nan\r\n"
    )
    frame = rfseek.load(old)
    assert list(frame.columns) == [*RESULT_COLUMNS, "censored"]
    assert frame["success"].tolist() == [True, False]
    assert frame["censored"].tolist() == [False, True]
    assert run_sidecar(old) == tmp_path / "old.csv.json"


_CHANGES = ("os.rename", "os.replace", "os.remove", "os.unlink", "os.mkdir", "os.rmdir",
            "os.chmod", "os.utime", "os.truncate")  # fmt: skip


class _Writes:
    """An audit hook: every open for writing, rename, removal or mkdir under ``root``."""

    root: str = ""
    seen: list[str] = []  # noqa: RUF012 - the hook is process-wide; one list for it

    @classmethod
    def hook(cls, event: str, args: tuple[Any, ...]) -> None:
        if not cls.root:
            return
        if event == "open":
            path, mode, flags = args
            writes = (isinstance(mode, str) and any(c in mode for c in "wax+")) or (
                isinstance(flags, int) and flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT)
            )
            if writes and str(path).startswith(cls.root):
                cls.seen.append(f"open {path} {mode}")
        elif event in _CHANGES and any(
            str(a).startswith(cls.root) for a in args if isinstance(a, str | Path)
        ):
            cls.seen.append(f"{event} {args}")


sys.addaudithook(_Writes.hook)


@pytest.fixture
def no_writes_under() -> Iterator[list[str]]:
    _Writes.seen = []
    yield _Writes.seen
    _Writes.root = ""


@pytest.mark.parametrize("kind", ["sweep", "cmp", "study", "run"])
def test_load_never_writes_and_every_file_keeps_its_bytes_and_mtime(
    results: dict[str, Path], kind: str, no_writes_under: list[str]
) -> None:
    path = results[kind]
    before = _snapshot(path)
    _Writes.root = str(path if path.is_dir() else path.parent)
    rfseek.load(path)
    rfseek.load_summary(path)
    _Writes.root = ""
    assert no_writes_under == []
    assert _snapshot(path) == before
    if kind == "sweep":
        assert (path / "manifest.json").name in before and LOCK_FILE in before


def _writable(path: Path) -> None:
    for p in [path, *path.rglob("*")]:
        p.chmod(p.stat().st_mode | stat.S_IWUSR)


def test_load_works_on_a_read_only_copy(results: dict[str, Path], tmp_path: Path) -> None:
    copy = tmp_path / "ro"
    shutil.copytree(results["cmp"], copy)
    for p in [*copy.rglob("*"), copy]:
        p.chmod(p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    try:
        before = _snapshot(copy)
        pd.testing.assert_frame_equal(rfseek.load(copy), rfseek.load(results["cmp"]))
        pd.testing.assert_frame_equal(
            rfseek.load_summary(copy), rfseek.load_summary(results["cmp"])
        )
        assert _snapshot(copy) == before
    finally:
        _writable(copy)


def test_load_reads_a_store_while_another_process_holds_its_lock(
    results: dict[str, Path], tmp_path: Path
) -> None:
    store = tmp_path / "held"
    shutil.copytree(results["sweep"], store)
    script = textwrap.dedent(
        f"""
        import sys
        from pathlib import Path
        from rfseek.experiments.store import acquire_folder_lock
        lock = acquire_folder_lock(Path({str(store)!r}), "sweep")
        print("held", flush=True)
        sys.stdin.readline()
        """
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    holder = subprocess.Popen(
        [sys.executable, "-c", script], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        env=env,
    )  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        record = (store / HOLDER_FILE).read_bytes()
        before = _snapshot(store)
        frame = rfseek.load(store)
        assert len(frame) == 3 * 2 * EPISODES
        assert _snapshot(store) == before and (store / HOLDER_FILE).read_bytes() == record
    finally:
        assert holder.stdin is not None
        holder.stdin.write("\n")
        holder.stdin.close()
        holder.wait(timeout=60)


def test_load_skips_a_damaged_cell_naming_it(results: dict[str, Path], tmp_path: Path) -> None:
    store = tmp_path / "damaged"
    shutil.copytree(results["sweep"], store)
    cell = store / "cells" / "q-varying_v1.0_w1.0.csv"
    cell.write_bytes(cell.read_bytes()[:-20])  # cut mid-row
    with pytest.warns(LoadWarning, match="q-varying_v1.0_w1.0.csv"):
        frame = rfseek.load(store)
    assert len(frame) == (3 * 2 - 1) * EPISODES
    assert "q-varying_v1.0_w1.0" not in set(frame["cell_id"])


def test_load_of_a_partial_sweep_gives_its_stored_cells(
    results: dict[str, Path], tmp_path: Path
) -> None:
    store = tmp_path / "partial"
    shutil.copytree(results["sweep"], store)
    (store / "cells" / "texplore_v2.0_w1.0.csv").unlink()
    assert len(rfseek.load(store)) == (3 * 2 - 1) * EPISODES
    assert len(rfseek.load_summary(store)) == 3 * 2 - 1


@pytest.mark.parametrize("what", ["missing", "folder", "csv"])
def test_load_refuses_what_is_not_an_rfseek_result_in_one_line(tmp_path: Path, what: str) -> None:
    path = tmp_path / "x"
    if what == "folder":
        path.mkdir()
        (path / "notes.txt").write_text("hello\n")
    elif what == "csv":
        path = tmp_path / "x.csv"
        path.write_text("a,b\n1,2\n")
    with pytest.raises(ConfigError) as err:
        rfseek.load(path)
    assert "\n" not in str(err.value) and str(path) in str(err.value)


@pytest.mark.parametrize("module", ["pandas", "pyarrow"])
def test_load_without_the_data_extra_names_it(
    results: dict[str, Path], monkeypatch: pytest.MonkeyPatch, module: str
) -> None:
    from rfseek.experiments.load import require_pyarrow

    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    with pytest.raises(MissingExtraError) as err:
        if module == "pandas":
            rfseek.load(results["sweep"])
        else:
            require_pyarrow()
    assert "pip install 'rfseek[data]'" in str(err.value) and "\n" not in str(err.value)
    assert isinstance(err.value, ImportError) and err.value.exit_code == 2
