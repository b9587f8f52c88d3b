"""``rfseek tune`` on the command line: help, a small tune, bad input in one line."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ._main_runner import assert_one_line_error, run_main

pytest.importorskip("optuna")

TOY = """\
name = "toy-tune"
episodes = 4
seed = 5
speeds_mps = [2.0]
windows_s = [0.5, 1.0]
[map]
name = "toy"
[episode]
t_max_s = 200.0
[tune]
navigator = "q-varying"
[tune.parameters.gamma]
low = 0.2
high = 0.99
"""


def test_tune_help_ends_with_an_example() -> None:
    outcome = run_main(["tune", "--help"])
    assert outcome.code == 0
    examples = [line.strip() for line in outcome.out.splitlines() if "Example:" in line]
    assert len(examples) == 1 and examples[0].startswith("Example: rfseek tune ")
    assert "--trials" in outcome.out and "--resume" in outcome.out


def test_tune_runs_prints_the_table_and_writes_best(tmp_path: Path) -> None:
    config = tmp_path / "t.toml"
    config.write_text(TOY)
    out = tmp_path / "out"
    outcome = run_main(["tune", str(config), "--trials", "3", "--out", str(out), "--workers", "1"])
    assert outcome.code == 0, outcome.text
    assert "3 trials (objective: lower is better)" in outcome.out
    assert "best: trial " in outcome.out
    assert {"tune.toml", "study.db", "trials", "trials.csv", "best.toml"} <= set(os.listdir(out))
    again = run_main(["tune", str(config), "--trials", "3", "--out", str(out)])
    assert "--resume" in assert_one_line_error(again)
    resumed = run_main(["tune", str(config), "--trials", "3", "--out", str(out), "--resume"])
    assert resumed.code == 0 and "0 trials run now" in resumed.out


def test_tune_confirm_prints_the_per_cell_tests(tmp_path: Path) -> None:
    config = tmp_path / "t.toml"
    config.write_text(TOY)
    out = tmp_path / "out"
    args = ["tune", str(config), "--trials", "2", "--out", str(out), "--confirm", "6"]
    outcome = run_main([*args, "--workers", "1"])
    assert outcome.code == 0, outcome.text
    text = " ".join(outcome.out.split())
    assert "confirmation: 6 episodes a cell, seed 6 (median [s]" in text
    assert "v [m/s]" in text and "tuned against default: " in text
    assert (out / "confirm.csv").is_file() and (out / "confirm" / "summary.csv").is_file()


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (TOY.replace("[tune.parameters.gamma]", "[tune.parameters.gama]"), "did you mean 'gamma'"),
        (TOY.replace("high = 0.99", "high = 2.0"), "gamma = 2.0: out of range"),
        (TOY.replace("[tune]", "[tuning]"), "navigator: missing"),
        ("not = [toml", "not valid TOML"),
    ],
)
def test_tune_bad_config_is_one_line_and_writes_nothing(
    tmp_path: Path, text: str, expected: str
) -> None:
    config = tmp_path / "t.toml"
    config.write_text(text)
    out = tmp_path / "out"
    line = assert_one_line_error(run_main(["tune", str(config), "--out", str(out)]))
    assert expected in line
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "expected"), [(["--trials", "0"], "--trials"), (["--workers", "0"], "--workers")]
)
def test_tune_bad_option_is_one_line_and_writes_nothing(
    tmp_path: Path, args: list[str], expected: str
) -> None:
    config = tmp_path / "t.toml"
    config.write_text(TOY)
    out = tmp_path / "out"
    line = assert_one_line_error(run_main(["tune", str(config), "--out", str(out), *args]))
    assert expected in line
    assert not out.exists()
