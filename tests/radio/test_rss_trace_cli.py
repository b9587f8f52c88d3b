"""``rfseek rss-trace``: files written, CSV layout, and clear errors for bad options."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner, Result

from rfseek.cli import _app
from rfseek.cli.rss_trace import CSV_COLUMNS
from rfseek.errors import ConfigError

runner = CliRunner()
COLUMNS = "speed_mps,time_s,x_m,y_m,distance_m,pathloss_db,fading_db,rss_dbm"


def invoke(*args: str) -> Result:
    return runner.invoke(_app.app, ["rss-trace", *args])


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open() as f:
        header = next(csv.reader(f))
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def test_rss_trace_cli_writes_png_pdf_and_csv(tmp_path: Path) -> None:
    out, table = tmp_path / "fig" / "trace.png", tmp_path / "trace.csv"
    result = invoke("--out", str(out), "--pdf", "--csv", str(table), "--duration-s", "5")
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.with_suffix(".pdf").read_bytes()[:5] == b"%PDF-"
    header, rows = read_csv(table)
    assert ",".join(header) == COLUMNS == ",".join(CSV_COLUMNS)
    assert rows.shape == (3 * 500, 8)  # three speeds × 5 s × 100 Hz
    np.testing.assert_array_equal(np.unique(rows[:, 0]), [1.0, 2.0, 4.0])
    output = result.output
    for word in ("v [m/s]", "samples", "min fading [dB]", "deepest fade"):
        assert word in output


def test_rss_trace_cli_csv_rows_follow_the_documented_geometry(tmp_path: Path) -> None:
    table = tmp_path / "t.csv"
    result = invoke(
        "--speed-mps", "1.5", "--speed-mps", "3", "--duration-s", "2", "--sample-rate-hz", "50",
        "--out", str(tmp_path / "t.png"), "--csv", str(table),
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    _, rows = read_csv(table)
    assert rows.shape == (2 * 100, 8)
    speed, t, x, y, d, pl, fading, rss = rows.T
    for v in (1.5, 3.0):
        sel = speed == v
        np.testing.assert_allclose(t[sel], np.arange(100) / 50.0, atol=1e-9)
        np.testing.assert_allclose(x[sel], -100.0 + v * t[sel], atol=1e-7)  # start 100 m west
    np.testing.assert_array_equal(y, 0.0)
    np.testing.assert_allclose(d, np.abs(x), atol=1e-7)  # the source is at the origin
    np.testing.assert_allclose(pl, 128.1 + 37.6 * np.log10(d / 1000.0), atol=1e-6)
    np.testing.assert_allclose(rss, 0.0 - pl + fading, atol=1e-6)
    assert fading.min() < -15.0  # fades of tens of dB in 2 × 2 s


def test_rss_trace_cli_is_reproducible_and_seeds_each_speed(tmp_path: Path) -> None:
    paths = [tmp_path / f"{i}.csv" for i in range(3)]
    for path, seed in zip(paths, ("7", "7", "8"), strict=True):
        r = invoke(
            "--seed",
            seed,
            "--duration-s",
            "1",
            "--out",
            str(tmp_path / "f.png"),
            "--csv",
            str(path),
            "--force",  # the same PNG is drawn each time
        )
        assert r.exit_code == 0
    a, b, c = (read_csv(p)[1] for p in paths)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[:, 6], c[:, 6])
    # Each speed has its own realisation: the first sample (the same spot) differs between them.
    first = a[a[:, 1] == 0.0]
    assert len(set(first[:, 6])) == 3


@pytest.mark.parametrize(
    ("generator", "domain"), [("iid", "spatial"), ("sos", "temporal"), ("iid", "temporal")]
)
def test_rss_trace_cli_accepts_generator_domain_and_sinusoids(
    tmp_path: Path, generator: str, domain: str
) -> None:
    table = tmp_path / "t.csv"
    result = invoke(
        "--generator", generator, "--domain", domain, "--n-sinusoids", "24", "--speeds-mps", "2",
        "--duration-s", "1", "--out", str(tmp_path / "t.png"), "--csv", str(table),
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert read_csv(table)[1].shape == (100, 8)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--sample-rate-hz", "0"), "--sample-rate-hz"),
        (("--sample-rate-hz", "nan"), "--sample-rate-hz"),
        (("--duration-s", "-1"), "--duration-s"),
        (("--speeds-mps", "1,-2"), "speed"),
        (("--speeds-mps", "1,fast"), "--speeds-mps"),
        (("--speed-mps", "nan"), "speed"),
        (("--speeds-mps", "1", "--speed-mps", "2"), "not both"),
        (("--n-sinusoids", "4"), "n_sinusoids"),
        (("--start-distance-m", "0"), "--start-distance-m"),
        (("--seed", "-1"), "--seed"),
    ],
)
def test_rss_trace_cli_rejects_bad_options_with_a_clear_error(
    tmp_path: Path, args: tuple[str, ...], message: str
) -> None:
    out = tmp_path / "never.png"
    result = invoke(*args, "--out", str(out))
    assert isinstance(result.exception, ConfigError)
    assert message in str(result.exception)
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "choices"),
    [
        (("--generator", "jakes"), ("sos", "iid")),
        (("--domain", "frequency"), ("spatial", "temporal")),
    ],
)
def test_rss_trace_cli_refuses_a_name_outside_the_choices_naming_them(
    tmp_path: Path, args: tuple[str, ...], choices: tuple[str, ...]
) -> None:
    # Typed choices since issue 14: the parser refuses (exit 2), listing every choice.
    out = tmp_path / "never.png"
    result = invoke(*args, "--out", str(out))
    assert result.exit_code == 2
    assert args[0] in result.output and all(f"'{c}'" in result.output for c in choices)
    assert not out.exists()


def test_rss_trace_cli_entry_point_turns_config_errors_into_one_line_and_exit_2(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    from rfseek import cli

    argv = ["rfseek", "rss-trace", "--sample-rate-hz", "0", "--out", str(tmp_path / "x.png")]
    monkeypatch.setattr("sys.argv", argv)
    with pytest.raises(SystemExit) as exc:
        cli.main()
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "--sample-rate-hz (channel.sample_rate_hz) = 0.0: out of range" in err
    assert "0 < x ≤ 100000 [Hz]" in err
    assert "Traceback" not in err


def test_rss_trace_cli_default_trace_shows_deep_fades(tmp_path: Path) -> None:
    table = tmp_path / "t.csv"
    result = invoke("--out", str(tmp_path / "t.png"), "--csv", str(table))
    assert result.exit_code == 0
    _, rows = read_csv(table)
    assert rows.shape == (3 * 2000, 8)
    for v in (1.0, 2.0, 4.0):
        fading = rows[rows[:, 0] == v, 6]
        assert fading.min() < -25.0  # the paper's Fig. 2: fades of tens of dB (here −36 … −29)
        assert math.isclose(np.mean(fading), -2.5, abs_tol=0.6)
