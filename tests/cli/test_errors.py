"""Every error is one line with its exit code; hostile values never give a traceback (issue 11)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rfseek.cli.run
from rfseek.cli import _options
from rfseek.errors import RunError, Terminated

from ._main_runner import Outcome, assert_one_line_error, run_main

BASE = ["--map", "toy", "--episodes", "1", "--t-max-s", "30"]
HOSTILE = [
    "nan", "inf", "-inf", "-1", "-1e308", "1e308", "0", "", " ", "abc", "1,2,3", "\x00",
    "99999999999999999999999", "-0", "1e-320", "../../etc/passwd", "True",
]  # fmt: skip


def _assert_clean(outcome: Outcome) -> None:
    """Done (0) or refused as usage (2): never a traceback, never a runtime failure."""
    assert "Traceback" not in outcome.text, outcome.text
    assert outcome.code in (0, 2), outcome.text
    if outcome.code == 2:
        lines = [line for line in outcome.err.splitlines() if line.strip()]
        ours = len(lines) == 1 and lines[0].startswith("error: ")
        clicks = any(line.startswith("Error: ") for line in lines)  # click's usage error
        assert ours or clicks, outcome.err


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    opt=st.sampled_from(_options.EPISODE_OPTIONS),
    value=st.one_of(st.sampled_from(HOSTILE), st.floats().map(repr), st.integers().map(str)),
)
def test_errors_run_with_hostile_schema_values_never_traces(
    tmp_path_factory: pytest.TempPathFactory, opt: _options.SchemaOption, value: str
) -> None:
    out = tmp_path_factory.mktemp("hostile") / "r.csv"
    _assert_clean(run_main(["run", *BASE, opt.flag, value, "--out", str(out)]))


def test_errors_unexpected_exception_is_one_line_with_exit_1(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def boom(*args: object, **kwargs: object) -> None:
        raise ZeroDivisionError("float division by zero\nsecond line")

    monkeypatch.setattr(rfseek.cli.run, "run_batch", boom)
    line = assert_one_line_error(run_main(["run", *BASE]), code=1)
    assert "ZeroDivisionError: float division by zero second line" in line
    assert "RFSEEK_DEBUG=1" in line


def test_errors_memory_error_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    def full(*args: object, **kwargs: object) -> None:
        raise MemoryError

    monkeypatch.setattr(rfseek.cli.run, "run_batch", full)
    line = assert_one_line_error(run_main(["run", *BASE]), code=1)
    assert "out of memory" in line and "--episodes" in line


def test_errors_run_error_exits_1(monkeypatch: pytest.MonkeyPatch) -> None:
    def fails(*args: object, **kwargs: object) -> None:
        raise RunError("the disk is full; free space and rerun")

    monkeypatch.setattr(rfseek.cli.run, "run_batch", fails)
    assert "disk is full" in assert_one_line_error(run_main(["run", *BASE]), code=1)


@pytest.mark.parametrize("how", ["env", "flag"])
def test_errors_debug_shows_the_traceback(monkeypatch: pytest.MonkeyPatch, how: str) -> None:
    argv = ["run", *BASE, "--seed", "-1"]
    if how == "env":
        monkeypatch.setenv("RFSEEK_DEBUG", "1")
    else:
        argv = ["--debug", *argv]
    outcome = run_main(argv)
    assert outcome.code == 2
    assert "Traceback" in outcome.err and "error: --seed" in outcome.err


@pytest.mark.parametrize(("exc", "code", "word"), [
    (KeyboardInterrupt, 130, "interrupted"), (Terminated, 143, "terminated"),
])  # fmt: skip
def test_errors_interrupts_exit_130_and_143(
    monkeypatch: pytest.MonkeyPatch, exc: type[BaseException], code: int, word: str
) -> None:
    def stop(*args: object, **kwargs: object) -> None:
        raise exc

    monkeypatch.setattr(rfseek.cli.run, "run_batch", stop)
    assert word in assert_one_line_error(run_main(["run", *BASE]), code=code)


def test_errors_an_error_raised_while_unwinding_from_sigterm_exits_143(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # SIGTERM landing inside the thread pool's Condition.wait can surface as another error
    # while the stack unwinds (seen: "RuntimeError: release unlocked lock" under load).
    def stop(*args: object, **kwargs: object) -> None:
        rfseek.cli._SIGNALS_SEEN.append(signal.SIGTERM)
        raise RuntimeError("release unlocked lock")

    monkeypatch.setattr(rfseek.cli.run, "run_batch", stop)
    line = assert_one_line_error(run_main(["run", *BASE]), code=143)
    assert "terminated (SIGTERM)" in line and "RuntimeError" not in line


def test_errors_usage_errors_stay_exit_2() -> None:
    outcome = run_main(["run", "--no-such-option"])
    assert outcome.code == 2 and "No such option" in outcome.err
    assert run_main(["run", "--seed", "abc"]).code == 2
    assert run_main(["no-such-command"]).code == 2
    assert run_main(["run", "--help"]).code == 0


def test_errors_sigterm_on_a_real_process_exits_143(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    # 'ready' is printed when main() installs its SIGTERM handler (not before: on a loaded
    # machine the default handler would still be in place and kill the process at once).
    script = (
        "import signal, sys\n"
        "_install = signal.signal\n"
        "def _announce(sig, handler):\n"
        "    old = _install(sig, handler)\n"
        "    if sig == signal.SIGTERM:\n"
        "        print('ready', file=sys.stderr, flush=True)\n"
        "    return old\n"
        "signal.signal = _announce\n"
        "from rfseek.cli import main\n"
        "main()\n"
    )
    argv = [sys.executable, "-c", script, "run", "--map", "toy", "--episodes", "1000000",
            "--out", str(tmp_path / "r.csv")]  # fmt: skip
    proc = subprocess.Popen(argv, env=env, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    while (line := proc.stderr.readline()) and line.strip() != "ready":
        pass
    assert line.strip() == "ready"
    time.sleep(0.5)  # main() has installed its handler; now in the map, compile or the batch
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "terminated (SIGTERM)" in err
    assert not (tmp_path / "r.csv").exists()


# Every command with the and other hostile values (slow: fly draws, compare runs).
EVERY_COMMAND = [
    ["run", "--seed", "-1"],
    ["run", "--episodes", "10000000000000"],
    ["run", "--map", ""],
    ["run", "--map", "no-such-map"],
    ["run", "--start", "a,b", "--map", "toy"],
    ["run", "--agent", ""],
    ["run", "--workers", "0", "--map", "toy"],
    ["fly", "--seed", "-1"],
    ["fly", "--window-s", "1e-9", "--map", "toy"],
    ["fly", "--animate", "x.avi", "--map", "toy"],
    ["fly", "--speed-mps", "nan"],
    ["bench", "--episodes", "0"],
    ["bench", "--speed-mps", "inf"],
    ["compare", "--out", "{tmp}/c", "--seed", "-1"],
    ["compare", "--out", "{tmp}/c", "--episodes", "0"],
    ["compare", "--out", "{tmp}/c", "--windows-s", "nan"],
    ["compare", "--out", "{tmp}/c", "--agents", ""],
    ["compare", "--out", "{tmp}/c", "--workers", "0"],
    ["rss-trace", "--sample-rate-hz", "1e9"],
    ["rss-trace", "--n-sinusoids", "10000000"],
    ["rss-trace", "--seed", "-1"],
    ["rss-trace", "--speeds-mps", "1e300"],
    ["rss-trace", "--duration-s", "inf"],
    ["sweep", "{tmp}/nope.toml", "--out", "{tmp}/s"],
    ["sweep", "", "--out", "{tmp}/s"],
    ["sweep", "{tmp}/bad.toml", "--out", "{tmp}/s"],
    ["sweep", "quick", "--out", "{tmp}/s", "--backend", "nope"],
    ["config", "show", "nope"],
    ["config", "show", "{tmp}/bad.toml"],
    ["reproduce", "--out", "{tmp}/r", "--preset", "nope"],
    ["reproduce", "--out", "{tmp}/r", "--episodes", "-1"],
    ["plot", "{tmp}/nope"],
    ["map", "show", "no-such-map", "--out", "{tmp}/m.png"],
    ["map", "export", "", "--out", "{tmp}/m.txt"],
    ["map", "list", "--goal-radius-m", "nan"],
]


@pytest.mark.slow
@pytest.mark.parametrize("argv", EVERY_COMMAND, ids=lambda a: " ".join(a)[:60])
def test_errors_every_command_refuses_hostile_values_in_one_line(
    tmp_path: Path, argv: list[str]
) -> None:
    (tmp_path / "bad.toml").write_bytes(b"episodes = 'many'\n\xff")
    args = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    os.chdir(tmp_path)  # outputs a command might write land here
    outcome = run_main(args)
    assert "Traceback" not in outcome.text, outcome.text
    assert outcome.code == 2, outcome.text
