"""Booleans are written one way everywhere: ``true``/``false``, the cell files' spelling."""

from __future__ import annotations

import csv
from pathlib import Path

from ._main_runner import run_main

SWEEP = """\
name = "bools"
episodes = 3
seed = 0
speeds_mps = [2.0]
windows_s = [1.0]
[map]
name = "toy"
[episode]
t_max_s = 60.0
[[navigators]]
name = "gradient"
"""


def _ok(argv: list[str]) -> None:
    outcome = run_main(argv)
    assert outcome.code == 0, (argv, outcome.text)


def test_export_booleans_every_csv_the_package_writes_spells_them_true_false(
    tmp_path: Path,
) -> None:
    (tmp_path / "sweep.toml").write_text(SWEEP)
    t = str(tmp_path)
    _ok(["run", "--map", "toy", "--episodes", "4", "--t-max-s", "40", "--out", f"{t}/run.csv"])
    _ok(["sweep", f"{t}/sweep.toml", "--out", f"{t}/sweep"])
    _ok(["compare", "--out", f"{t}/cmp", "--maps", "toy", "--agents", "gradient", "--speeds-mps",
         "2", "--windows-s", "1", "--episodes", "2", "--t-max-s", "40"])  # fmt: skip
    _ok(["study", "robustness", "--out", f"{t}/study", "--agents", "gradient", "--sources",
         "mid-aisle", "--walls", "none", "--sigmas-db", "0", "--episodes", "1", "--t-max-s",
         "20"])  # fmt: skip
    _ok(["fly", "--map", "toy", "--t-max-s", "30", "--out", f"{t}/f.png", "--log", f"{t}/f.csv"])
    _ok(["rss-trace", "--duration-s", "1", "--out", f"{t}/r.png", "--csv", f"{t}/rss.csv"])
    _ok(["map", "show", "office-rooms-120x75", "--radio", "--pathloss", "cost231-multiwall",
         "--out", f"{t}/m.png", "--csv", f"{t}/field.csv"])  # fmt: skip
    _ok(["export", f"{t}/sweep", "--out", f"{t}/export.csv"])
    _ok(["export", f"{t}/run.csv", "--out", f"{t}/export-run.csv"])

    files = sorted(tmp_path.rglob("*.csv"))
    assert len(files) >= 12
    spelled: dict[str, set[str]] = {}  # file → the boolean words in it
    for path in files:
        with path.open(newline="", encoding="utf-8") as fh:
            for row in csv.reader(fh):
                for field in row:
                    assert field not in ("True", "False", "TRUE", "FALSE"), (path, row)
                    if field in ("true", "false"):
                        spelled.setdefault(path.name, set()).add(field)
    # The files with a yes/no column carry it in the one spelling (both words where both occur).
    for name in ("run.csv", "gradient_v2.0_w1.0.csv", "field.csv", "export.csv",
                 "export-run.csv"):  # fmt: skip
        assert spelled.get(name), name
    assert spelled["field.csv"] == {"true", "false"}  # LOS and NLOS cells of the rooms floor
