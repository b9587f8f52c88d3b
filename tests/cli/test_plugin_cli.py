"""Your own navigator through the command line: run, fly, compare, sweep, help and refusals.

The example package ``examples/my_navigator`` is used both ways: as ``my_navigator.agent:make``
on the Python path, and installed (its entry point ``best-of-k``, from a temporary
``*.dist-info`` made from its pyproject.toml).
"""

from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from rfseek.agents import AGENTS
from rfseek.agents.plugins import refresh_plugins

from ..agents._plugin_helpers import EXAMPLE, EXAMPLE_SPEC, ROOT, install_example
from ._main_runner import assert_one_line_error, run_main

WORLD = ["--map", "toy", "--t-max-s", "120"]


@pytest.fixture(autouse=True)
def _forget_installed() -> object:
    refresh_plugins()
    yield
    refresh_plugins()


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("spec", [EXAMPLE_SPEC, "best-of-k"])
def test_plugin_cli_run_and_fly_take_the_navigator(
    spec: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if spec == EXAMPLE_SPEC:
        monkeypatch.syspath_prepend(str(EXAMPLE))  # PYTHONPATH=examples/my_navigator
    else:
        install_example(tmp_path, monkeypatch)  # pip install examples/my_navigator
    rows = tmp_path / "rows.csv"
    ran = run_main(["run", "--agent", spec, *WORLD, "--episodes", "3", "--out", str(rows)])
    assert ran.code == 0, ran.text
    assert [r["episode"] for r in _rows(rows)] == ["0", "1", "2"]
    assert spec in ran.out  # the summary's title names it
    png = tmp_path / "flight.png"
    log = tmp_path / "f.csv"
    flown = run_main(["fly", "--agent", spec, *WORLD, "--out", str(png), "--log", str(log)])
    assert flown.code == 0, flown.text
    assert png.stat().st_size > 0 and len(_rows(log)) >= 1
    assert "best-of-k on toy:" in flown.out  # the record's own label


def test_plugin_cli_compare_names_both_ways_and_workers_do_not_change_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    install_example(tmp_path, monkeypatch)
    args = ["--maps", "toy", "--agents", f"best-of-k,{EXAMPLE_SPEC},gradient", "--speeds-mps",
            "1", "--windows-s", "1", "--episodes", "3", "--t-max-s", "120"]  # fmt: skip
    tables = []
    for workers in ("1", "2"):  # 2: the Python cells side by side on spawned processes
        out = tmp_path / f"cmp{workers}"
        done = run_main(["compare", "--out", str(out), *args, "--workers", workers])
        assert done.code == 0, done.text
        rows = _rows(out / "compare.csv")
        for row in rows:
            row.pop("wall_s")
        tables.append(rows)
        cells = {p.name for p in (out / "maps" / "00-toy" / "cells").glob("*.csv")}
        assert {"best-of-k_v1.0_w1.0.csv", "my_navigator.agent-make_v1.0_w1.0.csv"} <= cells
    assert tables[0] == tables[1]  # same seed, same result on 1 and 2 workers
    assert [r["agent"] for r in tables[0]] == ["best-of-k", EXAMPLE_SPEC, "gradient"]
    md = (tmp_path / "cmp1" / "compare.md").read_text()
    assert f"| toy | {EXAMPLE_SPEC} | 1 | 1 |" in md and "| toy | best-of-k | 1 | 1 |" in md
    # One factory under two names, the same parameters and common random numbers: one result.
    strip = ("agent",)
    same = [{k: v for k, v in r.items() if k not in strip} for r in tables[0][:2]]
    assert same[0] == same[1]


def test_plugin_cli_sweep_stores_the_spec_and_resume_refuses_another(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    install_example(tmp_path, monkeypatch)
    text = textwrap.dedent(f"""\
        name = "mine"
        episodes = 2
        speeds_mps = [1.0]
        windows_s = [1.0]
        navigators = [{{ name = "{EXAMPLE_SPEC}", params = {{ k = 3 }} }}]

        [map]
        name = "toy"

        [episode]
        t_max_s = 120.0
        """)
    config = tmp_path / "mine.toml"
    config.write_text(text)
    out = tmp_path / "sweep"
    done = run_main(["sweep", str(config), "--out", str(out)])
    assert done.code == 0, done.text
    assert f'name = "{EXAMPLE_SPEC}"' in (out / "config.toml").read_text()
    (row,) = _rows(out / "summary.csv")
    assert (row["navigator"], row["agent"]) == ("my_navigator.agent-make", EXAMPLE_SPEC)
    assert "your own (docs/model.md §4.10)" in (out / "report.html").read_text()
    again = run_main(["sweep", str(config), "--out", str(out), "--resume"])
    assert again.code == 0, again.text
    assert "0 cells run, 1 already stored" in again.out
    other = tmp_path / "other.toml"  # the same factory by its installed name: another config
    other.write_text(text.replace(f'name = "{EXAMPLE_SPEC}"', 'name = "best-of-k", label = '
                                  '"my_navigator.agent-make"'))  # fmt: skip
    refused = run_main(["sweep", str(other), "--out", str(out), "--resume"])
    assert refused.code == 2, refused.text
    assert "best-of-k" in refused.err and "Traceback" not in refused.text


def test_plugin_cli_bad_navigators_are_one_line_and_write_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLE))
    rows = tmp_path / "rows.csv"
    line = assert_one_line_error(
        run_main(["run", "--agent", "no_such_pkg_rfseek:make", *WORLD, "--out", str(rows)])
    )
    assert "--agent" in line and "no module named 'no_such_pkg_rfseek'" in line
    line = assert_one_line_error(
        run_main(["fly", "--agent", "my_navigator.agent:mak", *WORLD, "--out", str(rows)])
    )
    assert "has no attribute 'mak'" in line and "make" in line
    cmp = tmp_path / "cmp"
    line = assert_one_line_error(
        run_main(["compare", "--out", str(cmp), "--maps", "toy", "--agents",
                  f"gradient,{EXAMPLE_SPEC},my_navigator:nope"])
    )  # fmt: skip
    assert "--agents" in line and "has no attribute 'nope'" in line
    line = assert_one_line_error(
        run_main(["study", "robustness", "--out", str(tmp_path / "st"), "--agents",
                  "sb3:runs/policy.zip"])
    )  # fmt: skip
    assert "path separator" in line
    config = tmp_path / "bad.toml"
    config.write_text(
        "episodes = 2\nspeeds_mps = [1.0]\nwindows_s = [1.0]\n"
        f'navigators = [{{ name = "{EXAMPLE_SPEC}", params = {{ kk = 3 }} }}]\n'
        '[map]\nname = "toy"\n'
    )
    line = assert_one_line_error(run_main(["sweep", str(config), "--out", str(tmp_path / "sw")]))
    assert "params.kk" in line and "did you mean 'k'?" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]  # nothing written


def test_plugin_cli_help_lists_the_installed_navigators(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    site = install_example(tmp_path, monkeypatch)
    paths = [str(site), str(EXAMPLE), str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in paths if p), "COLUMNS": "400"}
    for command, extra in (("run", ""), ("compare", "package.module:factory")):
        shown = subprocess.run(
            [sys.executable, "-c", "from rfseek.cli import main; main()", command, "--help"],
            env=env, capture_output=True, text=True, timeout=300, check=False,
        )  # fmt: skip
        assert shown.returncode == 0, shown.stderr
        text = re.sub(r"-\s+", "-", " ".join(shown.stdout.split()))  # rich wraps at "-"
        last_builtin = list(AGENTS)[-1]  # the installed ones come after the built-ins
        assert re.search(rf"{re.escape(last_builtin)}, best-of-k\b", text), text
        assert extra in text


DOC = ROOT / "docs" / "model.md"


def test_plugin_docs_model_example_runs_as_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """docs/model.md §4.10's example, saved as the file it names, flies through ``rfseek run``."""
    text = DOC.read_text(encoding="utf-8")
    section = text[text.index("### 4.10 Your own navigator") :]
    section = section[: section.index("\n## ")]
    code = re.search(r"```python\n(.*?)```", section, re.DOTALL)
    command = re.search(r"^\s*\$ PYTHONPATH=\. (rfseek run .*)$", section, re.MULTILINE)
    assert code is not None and command is not None
    filename = re.search(r"`(\w+)\.py`", section)
    assert filename is not None
    (tmp_path / f"{filename.group(1)}.py").write_text(code.group(1))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    argv = command.group(1).split()[1:]
    done = run_main(argv)
    assert done.code == 0, done.text
    assert "success rate" in done.out
