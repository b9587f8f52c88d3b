"""Each researcher workflow of issue 14, end to end, from a clean venv with only its extra.

The venv holds the wheel built from this checkout and nothing else but what that workflow's
install line names (``pip install 'rfseek[data]'``, ``rfseek`` plus ``examples/my_navigator``,
the CPU torch pin then ``'rfseek[sb3]'``, ``'rfseek[tune]'``); every step goes through the
installed ``rfseek`` console script or the venv's own Python, with no ``PYTHONPATH`` and a
scratch folder as the working directory. Each test first checks that the other extras'
modules are absent there, so a pass proves that the extra alone suffices (a dependency
missing from an extra, an import of an extra from the core or a data file left out of the
wheel fails here). The tests share one venv with the core wheel (``tests/_install_venv.py``):
each adds its install lines, and after it every distribution they added is uninstalled and
the core's versions put back, so each test sees what a fresh venv with its lines would hold.
"""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

import pytest

from ._install_venv import InstallVenv, ok, run

ROOT = Path(__file__).resolve().parents[1]
# The import names of every optional part of rfseek, by the install line that brings them.
OPTIONAL_MODULES = {
    "data": ("pandas", "pyarrow"),
    "tune": ("optuna",),
    "sb3": ("stable_baselines3", "torch"),
    "docs": ("mkdocs", "mkdocstrings"),
    "rt": ("sionna", "mitsuba", "drjit"),
    "dask": ("dask",),
    "my_navigator": ("my_navigator",),
}

# The install tests share one venv: one worker runs them all (pytest-xdist --dist loadgroup).
pytestmark = pytest.mark.xdist_group("install")
_run, _ok = run, ok


def _torch_pin() -> str:
    """The CPU torch build the Makefile installs before the sb3 extra (``TORCH ?= ...``)."""
    found = re.search(r"^TORCH\s*\?=\s*(\S+)\s*$", (ROOT / "Makefile").read_text(), re.M)
    assert found, "Makefile: no `TORCH ?= torch==X.Y.Z` line"
    return found.group(1)


def _assert_only(env: Path, cwd: Path, *present: str) -> None:
    """In ``env`` rfseek is the venv's, ``present``'s modules import and all others are absent."""
    wanted = [m for name in present for m in OPTIONAL_MODULES[name]]
    others = [m for name, ms in OPTIONAL_MODULES.items() if name not in present for m in ms]
    probe = (
        "import importlib.util as u, json, rfseek\n"
        f"print(json.dumps({{'file': rfseek.__file__, 'found': [m for m in {others!r} if"
        f" u.find_spec(m)], 'missing': [m for m in {wanted!r} if not u.find_spec(m)]}}))\n"
    )
    seen = json.loads(_ok(_run(env / "bin" / "python", "-c", probe, cwd=cwd)))
    assert Path(seen["file"]).is_relative_to(env), seen["file"]  # not this checkout's src/
    assert seen["found"] == [] and seen["missing"] == [], seen


# ---------------------------------------------------------------------------------------------
# 1. Results as tables: pip install 'rfseek[data]'
# ---------------------------------------------------------------------------------------------

LOAD_AND_READ_BACK = """\
import json, sys
import pandas as pd
import rfseek
episodes = rfseek.load(sys.argv[1])
summary = rfseek.load_summary(sys.argv[1])
parquet = pd.read_parquet(sys.argv[2])
pd.testing.assert_frame_equal(parquet, episodes)
print(json.dumps({
    "rows": len(episodes), "cells": int(episodes.cell_id.nunique()),
    "episodes": sorted(int(n) for n in episodes.groupby("cell_id").size().unique()),
    "columns": list(episodes.columns), "success": str(episodes.success.dtype),
    "summary_rows": len(summary), "summary_columns": list(summary.columns),
}))
"""


@pytest.mark.slow
def test_extras_data_reproduce_load_and_export_parquet(
    install_venv: InstallVenv, rfseek_wheel: Path, tmp_path: Path
) -> None:
    env = install_venv((f"{rfseek_wheel}[data]",))
    work = tmp_path / "work"
    work.mkdir()
    _assert_only(env, work, "data")
    rfseek = env / "bin" / "rfseek"
    _ok(_run(rfseek, "reproduce", "--preset", "quick", "--episodes", "2", "--out", "R", cwd=work))
    stored_cells = len((work / "R" / "summary.csv").read_text().splitlines()) - 1
    assert stored_cells > 1
    before = sorted((p.relative_to(work), p.stat().st_mtime_ns) for p in work.rglob("*"))
    exported = _ok(_run(rfseek, "export", "R", "--format", "parquet", "--out", "F.parquet",
                   cwd=work))  # fmt: skip
    assert (work / "F.parquet").is_file() and "F.parquet" in exported
    after = sorted((p.relative_to(work), p.stat().st_mtime_ns) for p in work.rglob("*"))
    assert [x for x in after if x[0] != Path("F.parquet")] == before  # load and export only read
    script = work / "read.py"
    script.write_text(LOAD_AND_READ_BACK)
    frame = json.loads(_ok(_run(env / "bin" / "python", script, "R", "F.parquet", cwd=work)))
    assert frame["cells"] == stored_cells and frame["episodes"] == [2]
    assert frame["rows"] == 2 * stored_cells
    parameters = {"navigator", "map", "speed_mps", "window_s", "seed", "pathloss", "t_max_s"}
    record = {"episode", "time_s", "success", "oracle_time_s", "time_ratio", "censored"}
    assert parameters | record <= set(frame["columns"]), frame["columns"]
    assert frame["success"] == "bool"
    assert frame["summary_rows"] == stored_cells
    assert parameters | {"success_rate", "censored_median_ratio"} <= set(frame["summary_columns"])


# ---------------------------------------------------------------------------------------------
# 2. Your own navigator: pip install rfseek, then pip install examples/my_navigator
# ---------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_extras_none_own_navigator_runs_compares_and_flies(
    install_venv: InstallVenv, rfseek_wheel: Path, tmp_path: Path
) -> None:
    env = install_venv((rfseek_wheel,), (ROOT / "examples" / "my_navigator",))
    work = tmp_path / "work"
    work.mkdir()
    _assert_only(env, work, "my_navigator")
    rfseek = env / "bin" / "rfseek"
    for command in ("run", "compare"):  # installed navigators are listed in --help
        assert "best-of-k" in " ".join(_ok(_run(rfseek, command, "--help", cwd=work)).split())
    toy = ("--map", "toy", "--episodes", "3", "--seed", "4")
    _ok(_run(rfseek, "run", *toy, "--agent", "best-of-k", "--out", "by-name.csv", cwd=work))
    _ok(_run(rfseek, "run", *toy, "--agent", "my_navigator.agent:make", "--out", "by-factory.csv",
             cwd=work))  # fmt: skip
    rows = (work / "by-name.csv").read_text().splitlines()
    assert len(rows) == 4 and rows[1].split(",")[0] == "0"
    assert (work / "by-factory.csv").read_text().splitlines() == rows  # the same navigator
    _ok(_run(rfseek, "compare", "--out", "C", "--maps", "toy", "--agents",
             "best-of-k,my_navigator.agent:make,gradient", "--episodes", "2", "--speeds-mps", "1",
             "--windows-s", "1", "--workers", "1", cwd=work))  # fmt: skip
    table = [line.split(",") for line in (work / "C" / "compare.csv").read_text().splitlines()]
    agent = table[0].index("agent")
    assert [row[agent] for row in table[1:]] == [
        "best-of-k", "my_navigator.agent:make", "gradient"
    ]  # fmt: skip
    flown = _ok(_run(rfseek, "fly", "--map", "toy", "--agent", "best-of-k", "--out", "f.png",
                     cwd=work))  # fmt: skip
    assert "best-of-k on toy" in flown
    assert (work / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------------------------------
# 3. Trained policies: pip install torch==X (CPU), then pip install 'rfseek[sb3]'
# ---------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_extras_sb3_train_then_run_compare_and_fly_the_policy(
    install_venv: InstallVenv, rfseek_wheel: Path, tmp_path: Path
) -> None:
    env = install_venv((_torch_pin(),), (f"{rfseek_wheel}[sb3]",))
    work = tmp_path / "work"
    work.mkdir()
    _assert_only(env, work, "sb3")
    rfseek = env / "bin" / "rfseek"
    trained = _ok(_run(rfseek, "train", "--algo", "ppo", "--map", "toy", "--timesteps", "256",
                       "--out", "P.zip", cwd=work))  # fmt: skip
    assert "PPO trained" in " ".join(trained.split()) and (work / "P.zip").is_file()
    _ok(_run(rfseek, "run", "--agent", "sb3:P.zip", "--map", "toy", "--episodes", "2", "--out",
             "s.csv", cwd=work))  # fmt: skip
    rows = [line.split(",") for line in (work / "s.csv").read_text().splitlines()]
    assert len(rows) == 3
    _ok(_run(rfseek, "compare", "--out", "C", "--maps", "toy", "--agents", "sb3:P.zip,gradient",
             "--episodes", "2", "--speeds-mps", "1", "--windows-s", "1", "--workers", "1",
             cwd=work))  # fmt: skip
    table = [line.split(",") for line in (work / "C" / "compare.csv").read_text().splitlines()]
    agent, flown_m = table[0].index("agent"), table[0].index("mean_metres_flown")
    assert [row[agent] for row in table[1:]] == ["sb3:P.zip", "gradient"]
    metres = rows[0].index("metres_flown")  # the same episodes as `run` (root seed 0)
    run_mean_m = sum(float(row[metres]) for row in rows[1:]) / 2
    assert float(table[1][flown_m]) == pytest.approx(run_mean_m)
    _ok(_run(rfseek, "fly", "--map", "toy", "--agent", "sb3:P.zip", "--out", "f.png", cwd=work))
    assert (work / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------------------------------
# 4. Tuning: pip install 'rfseek[tune]'
# ---------------------------------------------------------------------------------------------

TINY_TUNE = """\
name = "toy-tune"
episodes = 2
seed = 5
speeds_mps = [2.0]
windows_s = [1.0]
[map]
name = "toy"
[episode]
t_max_s = 200.0
[tune]
navigator = "q-varying"
[tune.parameters.gamma]
low = 0.3
high = 0.99
"""


def _trial_files(out: Path) -> list[tuple[str, int, bytes]]:
    """Every stored cell of every trial: (path, mtime [ns], content)."""
    return sorted(
        (str(p.relative_to(out)), p.stat().st_mtime_ns, p.read_bytes())
        for p in (out / "trials").glob("trial-*/cells/*")
    )


@pytest.mark.slow
def test_extras_tune_writes_best_and_resumes_without_redoing_trials(
    install_venv: InstallVenv, rfseek_wheel: Path, tmp_path: Path
) -> None:
    env = install_venv((f"{rfseek_wheel}[tune]",))
    work = tmp_path / "work"
    work.mkdir()
    _assert_only(env, work, "tune")
    rfseek = env / "bin" / "rfseek"
    (work / "t.toml").write_text(TINY_TUNE)
    tune = (rfseek, "tune", "t.toml", "--out", "T", "--workers", "1")
    first = " ".join(_ok(_run(*tune, "--trials", "2", cwd=work)).split())
    assert "2 trials run now" in first and "wrote T/best.toml" in first
    best = tomllib.loads((work / "T" / "best.toml").read_text())
    assert [n["label"] for n in best["navigators"]] == ["default", "tuned"]
    assert 0.3 <= best["navigators"][1]["gamma"] <= 0.99
    stored = _trial_files(work / "T")
    assert len({Path(name).parts[1] for name, _, _ in stored}) == 2
    again = " ".join(_ok(_run(*tune, "--trials", "2", "--resume", cwd=work)).split())
    assert "0 trials run now" in again
    assert _trial_files(work / "T") == stored  # nothing re-run, nothing rewritten
    more = " ".join(_ok(_run(*tune, "--trials", "3", "--resume", cwd=work)).split())
    assert "1 trials run now" in more and "3 trials (objective" in more
    grown = _trial_files(work / "T")
    kept = [f for f in grown if f[0].startswith(("trials/trial-0000/", "trials/trial-0001/"))]
    assert kept == stored
    assert len({Path(name).parts[1] for name, _, _ in grown}) == 3
    _ok(_run(rfseek, "sweep", "T/best.toml", "--out", "S", "--workers", "1", cwd=work))
    assert len((work / "S" / "summary.csv").read_text().splitlines()) == 3  # default, tuned
