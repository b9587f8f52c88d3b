"""Extras stay optional: ``pip install rfseek`` (core only) reproduces and runs the env.

A fresh virtual environment gets the package without extras (no pandas, pyarrow, optuna,
stable-baselines3, torch, mkdocs, sionna); there ``rfseek reproduce`` and the Gymnasium
environment work, and every door that needs an extra says which one in a single line
(issue 14: "Extras stay optional").
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from ._install_venv import StagedVenv

ROOT = Path(__file__).resolve().parents[1]
EXTRA_MODULES = ("pandas", "pyarrow", "optuna", "stable_baselines3", "torch", "mkdocs")


# The install tests share one venv (tests/_install_venv.py): one worker builds it, once
# (pytest-xdist --dist loadgroup, the Makefile's).
pytestmark = pytest.mark.xdist_group("install")


@pytest.fixture(scope="module")
def core_venv(staged_venv: StagedVenv) -> Iterator[Path]:
    """A venv with rfseek installed from this checkout's wheel, no extras."""
    with staged_venv.only() as where:
        yield where


def _run(core_venv: Path, *argv: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return subprocess.run(list(argv), capture_output=True, text=True, cwd=cwd, env=env, timeout=900)


@pytest.mark.slow
def test_core_install_has_no_extras_and_reproduces(core_venv: Path, tmp_path: Path) -> None:
    python = str(core_venv / "bin" / "python")
    probe = f"import importlib.util as u; print([m for m in {EXTRA_MODULES!r} if u.find_spec(m)])"
    found = _run(core_venv, python, "-c", probe, cwd=tmp_path)
    assert found.returncode == 0 and found.stdout.strip() == "[]", found.stdout + found.stderr
    out = tmp_path / "rq"
    rfseek = str(core_venv / "bin" / "rfseek")
    done = _run(
        core_venv, rfseek, "reproduce", "--preset", "quick", "--episodes", "2", "--out",
        str(out), cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    assert (out / "summary.csv").is_file() and (out / "report.md").is_file()
    assert (out / "figures" / "fig4a_q-varying.png").is_file()
    env_check = (
        "import gymnasium as gym, rfseek.envs\n"
        "env = gym.make('RfSeek-v0', plan='toy')\n"
        "obs, info = env.reset(seed=0)\n"
        "obs, r, term, trunc, info = env.step(0)\n"
        "print('ok', 'is_success' in info)\n"
    )
    stepped = _run(core_venv, python, "-c", env_check, cwd=tmp_path)
    assert stepped.returncode == 0 and stepped.stdout.split() == ["ok", "True"], stepped.stderr


@pytest.mark.slow
@pytest.mark.parametrize(
    ("argv", "extra"),
    [
        (["export", "{rows}", "--out", "{tmp}/x.parquet"], "rfseek[data]"),
        (["train", "--map", "toy", "--timesteps", "10", "--out", "{tmp}/p.zip"], "rfseek[sb3]"),
        (["tune", str(ROOT / "configs" / "tune-calibration.toml"), "--out", "{tmp}/t"],
         "rfseek[tune]"),
    ],
)  # fmt: skip
def test_core_install_doors_of_extras_name_them(
    core_venv: Path, tmp_path: Path, argv: list[str], extra: str
) -> None:
    rfseek = str(core_venv / "bin" / "rfseek")
    rows = tmp_path / "r.csv"
    ran = _run(core_venv, rfseek, "run", "--map", "toy", "--episodes", "2", "--out", str(rows),
               cwd=tmp_path)  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    before = sorted(p.name for p in tmp_path.iterdir())
    args = [a.format(rows=rows, tmp=tmp_path) for a in argv]
    done = _run(core_venv, rfseek, *args, cwd=tmp_path)
    assert done.returncode == 2, done.stdout + done.stderr
    errors = [line for line in done.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and extra in errors[0], done.stderr
    assert "Traceback" not in done.stderr and not done.stdout.strip(), done.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


@pytest.mark.slow
def test_core_install_a_trained_policy_without_sb3_names_the_extra(
    core_venv: Path, tmp_path: Path
) -> None:
    pytest.importorskip("stable_baselines3")
    from .cli._main_runner import run_main

    policy = tmp_path / "p.zip"  # trained here (the test's venv has the sb3 extra)
    trained = run_main(["train", "--algo", "dqn", "--map", "toy", "--timesteps", "100",
                        "--out", str(policy)])  # fmt: skip
    assert trained.code == 0, trained.text
    out = tmp_path / "s.csv"
    done = _run(core_venv, str(core_venv / "bin" / "rfseek"), "run", "--map", "toy", "--agent",
                f"sb3:{policy}", "--out", str(out), cwd=tmp_path)  # fmt: skip
    assert done.returncode == 2, done.stdout + done.stderr
    errors = [line for line in done.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "rfseek[sb3]" in errors[0], done.stderr
    assert not out.exists()
