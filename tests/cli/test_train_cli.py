"""``rfseek train``: a policy file with its world, refusals in one line, nothing written."""

from __future__ import annotations

import importlib.util
import json
import zipfile
from pathlib import Path
from typing import Any

import pytest

from tests.cli._main_runner import assert_one_line_error, run_main

TRAIN = ["train", "--map", "toy", "--t-max-s", "60", "--n-envs", "2"]


def test_train_help_lists_choices_and_ends_with_an_example() -> None:
    outcome = run_main(["train", "--help"])
    assert outcome.code == 0
    assert "<ppo|dqn>" in outcome.out and "<discrete|box>" in outcome.out
    examples = [line.strip() for line in outcome.out.splitlines() if "Example:" in line]
    assert len(examples) == 1 and examples[0].startswith("Example: rfseek train ")


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--timesteps", "0"], "--timesteps"),
        (["--timesteps", "10", "--n-envs", "0"], "--n-envs"),
        (["--timesteps", "10", "--speed-mps", "-1"], "--speed-mps"),
        (["--timesteps", "10", "--seed", str(2**32)], "--seed"),
        (["--timesteps", "10", "--map", "no-such-map"], "no-such-map"),
    ],
)
def test_train_refuses_bad_values_in_one_line(
    tmp_path: Path, extra: list[str], needle: str
) -> None:
    out = tmp_path / "policy.zip"
    line = assert_one_line_error(run_main([*TRAIN, *extra, "--out", str(out)]))
    assert needle in line
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_train_refuses_an_out_that_is_not_a_zip(tmp_path: Path) -> None:
    line = assert_one_line_error(
        run_main([*TRAIN, "--timesteps", "10", "--out", str(tmp_path / "policy.pt")])
    )
    assert ".zip" in line
    assert list(tmp_path.iterdir()) == []


def test_train_without_sb3_names_the_extra(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    real = importlib.util.find_spec

    def without_torch(name: str, *args: Any) -> Any:
        return None if name == "torch" else real(name, *args)

    monkeypatch.setattr(importlib.util, "find_spec", without_torch)
    out = tmp_path / "policy.zip"
    line = assert_one_line_error(run_main([*TRAIN, "--timesteps", "10", "--out", str(out)]))
    assert "rfseek[sb3]" in line and "torch" in line
    assert list(tmp_path.iterdir()) == []


def test_train_writes_a_policy_with_its_world_and_refuses_to_overwrite(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("torch")
    out = tmp_path / "dqn-toy.zip"
    args = [*TRAIN, "--algo", "dqn", "--timesteps", "200", "--seed", "4", "--out", str(out)]
    outcome = run_main(args)
    assert outcome.code == 0, outcome.text
    assert "DQN trained 200 steps on toy" in outcome.out and f"wrote {out}" in outcome.out
    with zipfile.ZipFile(out) as archive:
        names = archive.namelist()
        meta = json.loads(archive.read("rfseek-policy.json"))
    assert "policy.pth" in names  # SB3's own entries are kept
    assert (meta["algo"], meta["observation"], meta["seed"], meta["n_envs"]) == (
        "dqn", "discrete", 4, 2,
    )  # fmt: skip
    assert meta["world"]["map"]["name"] == "toy"
    assert meta["world"]["episode"]["t_max_s"] == 60.0
    assert meta["view"]["t_max_s"] == 60.0 and meta["view"]["speed_mps"] == 1.0
    assert meta["training"]["wall_s"] > 0
    before = out.read_bytes()
    line = assert_one_line_error(run_main(args))
    assert "--force" in line and out.read_bytes() == before
    outcome = run_main([*args, "--force"])
    assert outcome.code == 0, outcome.text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dqn-toy.zip"]  # no temporaries
