"""One parameter schema: the CLI's options are the schema's fields, with its bounds (issue 11)."""

from __future__ import annotations

import contextlib
import hashlib
from pathlib import Path
from typing import Any

import pytest
import typer.main
from hypothesis import given, settings
from hypothesis import strategies as st

from rfseek.cli import _options
from rfseek.cli._app import app
from rfseek.errors import ConfigError
from rfseek.experiments.config import (
    NavigatorConfig,
    RunConfig,
    build_cells,
    loads_config,
    validate_config,
    validate_run,
)
from rfseek.params import MAX_SEED

from ._main_runner import assert_one_line_error, run_main

BASE = ["--map", "toy", "--episodes", "2", "--t-max-s", "60"]


def _flags(command: str) -> dict[str, object]:
    group = typer.main.get_command(app)
    cmd = group.commands[command]  # type: ignore[attr-defined]
    return {opt: p.default for p in cmd.params for opt in p.opts}


def _leaves(model: type, prefix: str = "") -> list[str]:
    out = []
    for name, info in model.model_fields.items():
        base, _, _ = _options._plain(info.annotation)
        if isinstance(base, type) and hasattr(base, "model_fields"):
            out += _leaves(base, f"{prefix}{name}.")
        else:
            out.append(f"{prefix}{name}")
    return out


def test_schema_every_run_config_field_is_a_run_option() -> None:
    flags = _flags("run")
    expected = [p for p in _leaves(RunConfig) if p not in _options._NOT_OPTIONS]
    assert len(expected) >= 30
    for path in expected:
        opt = _options._BY_PATH[path]
        assert opt.flag in flags, path
        if not opt.xy:
            assert flags[opt.flag] == opt.default, path


def test_schema_run_and_fly_share_their_episode_options() -> None:
    run, fly = set(_flags("run")), set(_flags("fly"))
    schema = {opt.flag for opt in _options.EPISODE_OPTIONS}
    assert schema - {"--episodes"} <= fly and schema <= run
    assert "--episodes" not in fly


def test_schema_defaults_build_the_paper_preset_spec() -> None:
    spec = RunConfig.model_validate({}).build_spec()
    assert spec.channel.sample_rate_hz == 100.0 and spec.channel.fading.n_sinusoids == 32
    assert spec.agent_label == "q-varying" and spec.t_max_s == 3600.0


def test_schema_run_rows_are_unchanged_by_the_generated_options(tmp_path: Path) -> None:
    # sha256 of the same commands' CSV on main at 4ee5072, before the options were generated
    # (then spelled True/False with CRLF line ends), and of the cells' spelling since issue 14
    # (true/false, LF): the rows are the same, only the spelling changed.
    # The learner's values of that time are written out (the defaults have moved since:
    # calibration round 5), so the rows still compare with 4ee5072's.
    old = ("--epsilon", "0.1", "--gamma", "0.9")
    cases = {
        ("--episodes", "20", "--seed", "5", *old, "--alpha-worst", "0.1", "--alpha-best", "0.2"): (
            "bc0919851fe79466911105fd1ac1acfb",
            "e7e96bdc6ee135da874ae3c12f21aa82",
        ),
        ("--episodes", "10", "--alpha", "0.3", "--window-s", "0.5", *old): (
            "6a78a66422639dad74560f1736984431",
            "c5620bb6bdfa65384b12a07780bd8909",
        ),
    }
    for k, (args, (digest, digest_now)) in enumerate(cases.items()):
        out = tmp_path / f"r{k}.csv"
        outcome = run_main(["run", "--map", "toy", *args, "--out", str(out)])
        assert outcome.code == 0, outcome.text
        data = out.read_bytes()
        assert hashlib.sha256(data).hexdigest()[:32] == digest_now
        before = data.replace(b",true,", b",True,").replace(b",false,", b",False,")
        before = before.replace(b"\n", b"\r\n")
        assert hashlib.sha256(before).hexdigest()[:32] == digest


def test_schema_alpha_means_the_fixed_rate_on_the_cli_and_in_a_config() -> None:
    cli = validate_run({"navigator": {"name": "q-varying", "alpha": 0.3}}).build_spec().agent
    toml = """
        episodes = 1
        speeds_mps = [1.0]
        windows_s = [1.0]
        map.name = "toy"
        [[navigators]]
        name = "q-varying"
        alpha = 0.3
    """
    cell = build_cells(loads_config(toml))[0].spec.agent
    assert cli == cell
    assert cli.learning_rate == "fixed" and cli.alpha == 0.3  # type: ignore[union-attr]


def test_schema_alpha_with_a_varying_rate_is_refused_in_both_doors() -> None:
    with pytest.raises(ValueError, match="fixed learning rate"):
        NavigatorConfig.model_validate(
            {"name": "q-varying", "alpha": 0.3, "learning_rate": "varying"}
        )
    line = assert_one_line_error(
        run_main(["run", *BASE, "--alpha", "0.3", "--learning-rate", "varying"])
    )
    assert "learning_rate = 'fixed'" in line


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("--window-s", "1e-9"), ["--window-s", "shorter than one sample period", "0.01 s"]),
        (("--n-sinusoids", "10000000"), ["--n-sinusoids", "≤ 4096"]),
        (("--sample-rate-hz", "1e9"), ["--sample-rate-hz", "≤ 100000 [Hz]"]),
        (("--speed-mps", "1e300"), ["--speed-mps", "≤ 100 [m/s]"]),
        (("--t-max-s", "1e9"), ["--t-max-s", "≤ 1e+07 [s]"]),
        (("--episodes", "10000000000000"), ["--episodes", "≤ 10000000"]),
        (("--seed", "-1"), ["--seed", f"≤ {MAX_SEED}"]),
        (("--seed", str(MAX_SEED + 1)), ["--seed", f"≤ {MAX_SEED}"]),
        (("--window-s", "20", "--sample-rate-hz", "1e5"), ["--window-s", "more than 1000000"]),
    ],
)
def test_schema_run_refuses_the_issue_cases_up_front(
    tmp_path: Path, args: tuple[str, ...], words: list[str]
) -> None:
    out = tmp_path / "never.csv"
    line = assert_one_line_error(run_main(["run", *BASE, *args, "--out", str(out)]))
    for word in words:
        assert word in line
    assert not out.exists()


@pytest.mark.parametrize("command", ["run", "fly", "compare"])
def test_schema_seed_minus_one_is_one_line_on_run_fly_compare(tmp_path: Path, command: str) -> None:
    out = tmp_path / ("out" if command == "compare" else "out.png")
    line = assert_one_line_error(run_main([command, "--seed", "-1", "--out", str(out)]))
    assert "--seed" in line and f"0 ≤ x ≤ {MAX_SEED}" in line
    assert not out.exists()


def test_schema_the_largest_seed_is_accepted() -> None:
    assert validate_run({"seed": MAX_SEED}).seed == MAX_SEED


def test_schema_compare_takes_the_sweep_bounds(tmp_path: Path) -> None:
    line = assert_one_line_error(
        run_main(["compare", "--out", str(tmp_path / "c"), "--speeds-mps", "1e300"])
    )
    assert "--speeds-mps" in line and "≤ 100 [m/s]" in line
    line = assert_one_line_error(
        run_main(["compare", "--out", str(tmp_path / "c"), "--t-max-s", "1e9"])
    )
    assert "--t-max-s" in line and "1e+07" in line
    assert not (tmp_path / "c").exists()


def test_schema_episodes_beyond_memory_are_refused_with_the_estimate(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import rfseek.params

    monkeypatch.setattr(rfseek.params, "memory_budget_bytes", lambda: 1 << 20)
    line = assert_one_line_error(run_main(["run", *BASE, "--episodes", "100000"]))
    assert "--episodes = 100000" in line and "GiB of results" in line and "at most 512" in line


def test_schema_fly_refuses_a_trace_beyond_memory(monkeypatch: pytest.MonkeyPatch) -> None:
    import rfseek.cli.fly

    monkeypatch.setattr(rfseek.cli.fly, "memory_budget_bytes", lambda: 1 << 20)
    line = assert_one_line_error(run_main(["fly", "--map", "toy", "--t-max-s", "1e6"]))
    assert "GiB for the flight's trace" in line


def test_schema_sweep_config_refuses_a_window_shorter_than_a_sample() -> None:
    toml = (
        "episodes = 1\nspeeds_mps = [1.0]\nwindows_s = [0.001]\n[[navigators]]\nname = 'q-fixed'\n"
    )
    with pytest.raises(ConfigError, match=r"windows_s\[0\] = 0.001: shorter than one sample"):
        loads_config(toml)


@pytest.mark.parametrize(
    ("field", "value"),
    [("speed_mps", 1e300), ("t_max_s", 1e9), ("window_s", 1e-9), ("success_radius_m", 1e9)],
)
def test_schema_every_door_has_the_same_bound(field: str, value: float) -> None:
    from rfseek.engine import EpisodeSpec
    from rfseek.envs import RfSeekEnv
    from rfseek.world import load_map

    data = {field: value} if field in ("speed_mps", "window_s") else {"episode": {field: value}}
    with pytest.raises(ConfigError):
        validate_run(data)  # the CLI's and the Python API's RunConfig
    with pytest.raises(ConfigError):
        RfSeekEnv(plan="toy", **{field: value})  # the Gymnasium env
    with pytest.raises(ConfigError):
        EpisodeSpec(plan=load_map("toy"), **{field: value})  # the engine's record
    sweep: dict[str, Any] = {"episodes": 1, "speeds_mps": [1.0], "windows_s": [1.0],
                             "navigators": [{"name": "q-fixed"}]}  # fmt: skip
    if field in ("speed_mps", "window_s"):
        sweep[f"{field.split('_')[0]}s_{field.split('_')[1]}"] = [value]
    else:
        sweep["episode"] = {field: value}
    with pytest.raises(ConfigError):
        validate_config(sweep)  # a TOML config


_TOML_LEAVES = [p for p in _leaves(RunConfig) if p not in ("speed_mps", "window_s", "episodes")]


@settings(max_examples=80, deadline=None)
@given(
    path=st.sampled_from(_TOML_LEAVES),
    value=st.one_of(
        st.sampled_from([float("nan"), float("inf"), -1, -1e308, 1e308, "", "x", True, None]),
        st.integers(),
        st.floats(),
        st.text(max_size=5),
        st.lists(st.floats(), max_size=3),
    ),
)
def test_schema_hostile_config_values_are_config_errors(path: str, value: object) -> None:
    data: dict[str, object] = {
        "episodes": 1, "speeds_mps": [1.0], "windows_s": [1.0],
        "navigators": [{"name": "q-fixed"}], "map": {"name": "toy"},
    }  # fmt: skip
    *parents, leaf = path.replace("navigator.", "navigators.").split(".")
    node: Any = data
    for part in parents:
        node = node["navigators"][0] if part == "navigators" else node.setdefault(part, {})
    node[leaf] = value
    with contextlib.suppress(ConfigError):  # refused with a message: fine; anything else: a bug
        build_cells(validate_config(data))
