"""A trained policy as a navigator on the command line: ``--agent sb3:policy.zip``.

``rfseek train`` writes the policy (its own tests cover training); here the file is named on
``run``, ``fly`` and ``compare`` as any other navigator, resolved by ``agents/plugins.py``'s
scheme table, and flies the same episodes through every door.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from ._main_runner import assert_one_line_error, run_main

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

WORLD = ["--map", "toy", "--t-max-s", "60"]


@pytest.fixture(scope="module")
def policy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny DQN on the toy map, trained through the command itself."""
    path = tmp_path_factory.mktemp("sb3-cli") / "dqn-toy.zip"
    trained = run_main(
        ["train", "--algo", "dqn", *WORLD, "--timesteps", "300", "--seed", "3", "--out", str(path)]
    )
    assert trained.code == 0, trained.text
    return path


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_sb3_agent_cli_run_and_fly_take_the_policy(policy: Path, tmp_path: Path) -> None:
    spec = f"sb3:{policy}"
    rows = tmp_path / "rows.csv"
    ran = run_main(["run", "--agent", spec, *WORLD, "--episodes", "3", "--out", str(rows)])
    assert ran.code == 0, ran.text
    first = _rows(rows)
    assert [r["episode"] for r in first] == ["0", "1", "2"]
    again = tmp_path / "again.csv"
    assert (
        run_main(["run", "--agent", spec, *WORLD, "--episodes", "3", "--out", str(again)]).code == 0
    )
    assert _rows(again) == first  # the policy flies deterministically, seed for seed
    png = tmp_path / "flight.png"
    log = tmp_path / "epochs.csv"
    flown = run_main(["fly", "--agent", spec, *WORLD, "--out", str(png), "--log", str(log)])
    assert flown.code == 0, flown.text
    assert png.stat().st_size > 0 and len(_rows(log)) >= 1


def test_sb3_agent_cli_compare_puts_it_in_the_table(policy: Path, tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    ran = run_main(
        [
            "compare", "--out", str(out), "--maps", "toy", "--speeds-mps", "1",
            "--windows-s", "1", "--episodes", "3", "--t-max-s", "60", "--workers", "1",
            "--agents", f"sb3:{policy},gradient",
        ]
    )  # fmt: skip
    assert ran.code == 0, ran.text
    assert "gradient" in ran.out and "dqn-toy.zip" in ran.out


def test_sb3_agent_cli_missing_policy_file_is_one_line(tmp_path: Path) -> None:
    rows = tmp_path / "rows.csv"
    ran = run_main(["run", "--agent", f"sb3:{tmp_path / 'nope.zip'}", *WORLD, "--out", str(rows)])
    assert "nope.zip" in assert_one_line_error(ran)
    assert not rows.exists()
